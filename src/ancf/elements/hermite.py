"""The cubic Hermite basis of the gradient-deficient beams: r(s) = sum_n S_n(s) e_n over an element of
length L, in xi = s / L in [0, 1], with e = [r_A, r'_A, r_B, r'_B] (one value per component).

`basis` gives the functions and their arc-length derivatives for Python; `coefficients` the same
derivatives, without their powers of 1/L, for the compiled kernels; `MASS` and `LOAD` the
element integrals of the consistent mass matrix and load vector, and `mass_matrices` and
`load_vectors` those of elements whose nodes carry a position and a slope of d components.
"""

import numpy as np
from numba import njit

from ancf.quadrature import gauss


def basis(xi, L) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """S, dS/ds and d2S/ds2 (each (..., 4)) at xi (...) of elements of lengths L (... or a number)."""
    xi = np.asarray(xi, dtype=float)
    return _functions(xi, xi * xi, xi * xi * xi, np.asarray(L, dtype=float))


def _functions(xi, x2, x3, L) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The basis from xi and its square x2 and cube x3 (the element integrals take them from
    np.power, which rounds the cube differently from xi * xi * xi)."""
    S = np.stack([1 - 3 * x2 + 2 * x3, L * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, L * (x3 - x2)], -1)
    dS = np.stack([(6 * x2 - 6 * xi) / L, 1 - 4 * xi + 3 * x2, (6 * xi - 6 * x2) / L, 3 * x2 - 2 * xi], -1)
    ddS = np.stack([(12 * xi - 6) / L**2, (6 * xi - 4) / L, (6 - 12 * xi) / L**2, (6 * xi - 2) / L], axis=-1)
    return S, dS, ddS


@njit(cache=True, inline="always")
def coefficients(xi):
    """dS_n/ds and d2S_n/ds2 at xi without their powers of 1/L, as 4-tuples c and d:
    dS_n/ds = c_n / L^(1 - n % 2) and d2S_n/ds2 = d_n / L^(2 - n % 2)."""
    c0, c1, c3 = 6.0 * xi * xi - 6.0 * xi, 1.0 - 4.0 * xi + 3.0 * xi * xi, 3.0 * xi * xi - 2.0 * xi
    d0, d1, d3 = 12.0 * xi - 6.0, 6.0 * xi - 4.0, 6.0 * xi - 2.0
    return (c0, c1, -c0, c3), (d0, d1, -d0, d3)


def _integrals() -> tuple[np.ndarray, np.ndarray]:
    """int S_i S_j dxi (4, 4) and int S_i dxi (4,), with S_2, S_4 taken per unit length, exactly
    (Gauss rules of degrees 7 and 3 for the polynomials of degrees 6 and 3)."""
    mass, load = np.zeros((4, 4)), np.zeros(4)
    for xi, w in zip(gauss(4).points, gauss(4).weights):
        S = _functions(xi, xi**2, xi**3, 1.0)[0]
        mass += w * np.outer(S, S)
    for xi, w in zip(gauss(2).points, gauss(2).weights):
        load += w * _functions(xi, xi**2, xi**3, 1.0)[0]
    return mass, load


MASS, LOAD = _integrals()
"""M_e = rho A L (D MASS D) per component and f_e = L (D LOAD) w, with D = diag(1, L, 1, L)."""


def mass_matrices(L: np.ndarray, rho_A: np.ndarray, dimension: int) -> np.ndarray:
    """Consistent mass matrices int rhoA S^T S ds (n, 4 d, 4 d) of elements of lengths L, integrated exactly."""
    D = np.stack([np.ones_like(L), L, np.ones_like(L), L], axis=1)  # S2, S4 carry a factor L
    m = (rho_A * L)[:, None, None] * MASS * D[:, :, None] * D[:, None, :]
    c = 4 * dimension
    return np.einsum("enm,cd->encmd", m, np.eye(dimension)).reshape(-1, c, c)


def load_vectors(L: np.ndarray, force_per_length, dimension: int) -> np.ndarray:
    """Generalized forces int S^T w ds (n, 4 d) of constant forces per undeformed length w (n, d)."""
    w = np.asarray(force_per_length, dtype=float).reshape(-1, dimension)
    s = L[:, None] * LOAD * np.stack([np.ones_like(L), L, np.ones_like(L), L], axis=1)
    return (s[:, :, None] * w[:, None, :]).reshape(-1, 4 * dimension)
