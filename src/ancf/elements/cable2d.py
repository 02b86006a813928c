"""Planar ANCF gradient-deficient beam ("cable") element: metadata and pure compiled kernels.

Coordinates of one element, in this order (PHYSICS.md section 1):
``e = [r_A, r'_A, r_B, r'_B]``, each a 2-vector, 8 in all. ``r(s) = sum_n S_n(s) e_n``
with the cubic Hermite functions ``S_n``. Strain energy
``U = 1/2 int (EA eps^2 + EI kappa^2) ds`` with Green-Lagrange ``eps = (r'.r' - 1)/2`` and
the rotation-rate curvature ``kappa = (r' x r'') / |r'|^2``, which makes bending independent of
stretch so that the axial force is ``EA eps``.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from ancf.quadrature import Rule, gauss, lobatto3

COORDINATES_PER_NODE = 4
COORDINATES_PER_ELEMENT = 8


@dataclass(frozen=True)
class Integration:
    """Quadrature of the axial and the bending term of the strain energy."""

    name: str
    axial: Rule
    bending: Rule


def integration(name: str) -> Integration:
    """The named integration variant.

    ``"lobatto"`` (the default): 3-point Lobatto for the axial term, 2-point Gauss for bending.
    Sampling the axial strain at the nodes avoids the membrane locking that pollutes the nodal
    strain of the cubic element (PHYSICS.md section 1), and both rules are still exact for the
    linearized element, so it has no spurious zero-energy modes.
    ``"gauss"``: 5-point Gauss for the axial term (exact for the nonlinear axial energy of a
    straight element), 3-point Gauss for bending.
    """
    if name == "lobatto":
        return Integration("lobatto", lobatto3(), gauss(2))
    if name == "gauss":
        return Integration("gauss", gauss(5), gauss(3))
    raise ValueError(f"unknown integration {name!r}; choose 'lobatto' or 'gauss'")


INTEGRATIONS = ("lobatto", "gauss")


@njit(cache=True, inline="always")
def shape_functions(xi, L, S):
    """Write the Hermite functions S_1..S_4 at xi = s/L into S (4,)."""
    xi2 = xi * xi
    xi3 = xi2 * xi
    S[0] = 1.0 - 3.0 * xi2 + 2.0 * xi3
    S[1] = L * (xi - 2.0 * xi2 + xi3)
    S[2] = 3.0 * xi2 - 2.0 * xi3
    S[3] = L * (xi3 - xi2)


@njit(cache=True, inline="always")
def _derivatives_into(xi, inv_L, s):
    """dS/ds into s[0, :4] and d2S/ds2 into s[1, :4] (indexing, not views; no divisions)."""
    xi2 = xi * xi
    s[0, 0] = (-6.0 * xi + 6.0 * xi2) * inv_L
    s[0, 1] = 1.0 - 4.0 * xi + 3.0 * xi2
    s[0, 2] = (6.0 * xi - 6.0 * xi2) * inv_L
    s[0, 3] = 3.0 * xi2 - 2.0 * xi
    s[1, 0] = (-6.0 + 12.0 * xi) * inv_L * inv_L
    s[1, 1] = (-4.0 + 6.0 * xi) * inv_L
    s[1, 2] = (6.0 - 12.0 * xi) * inv_L * inv_L
    s[1, 3] = (6.0 * xi - 2.0) * inv_L


@njit(cache=True, inline="always")
def _r_derivatives(e, s):
    """r' = (a0, a1) and r'' = (b0, b1) of element coordinates e, from the shape derivatives in s."""
    a0 = s[0, 0] * e[0] + s[0, 1] * e[2] + s[0, 2] * e[4] + s[0, 3] * e[6]
    a1 = s[0, 0] * e[1] + s[0, 1] * e[3] + s[0, 2] * e[5] + s[0, 3] * e[7]
    b0 = s[1, 0] * e[0] + s[1, 1] * e[2] + s[1, 2] * e[4] + s[1, 3] * e[6]
    b1 = s[1, 0] * e[1] + s[1, 1] * e[3] + s[1, 2] * e[5] + s[1, 3] * e[7]
    return a0, a1, b0, b1


@njit(cache=True)
def strain_curvature(e, L, xi, out):
    """Write [eps, kappa, |r'|] at xi = s/L of an element with coordinates e into out (3,)."""
    s = np.empty((2, 4))
    _derivatives_into(xi, 1.0 / L, s)
    a0, a1, b0, b1 = _r_derivatives(e, s)
    n = a0 * a0 + a1 * a1
    out[0] = 0.5 * (n - 1.0)
    out[1] = (a0 * b1 - a1 * b0) / n
    out[2] = np.sqrt(n)


@njit(cache=True)
def elastic_energy(e, L, EA, EI, ax_xi, ax_w, bd_xi, bd_w, scratch):
    """Strain energy of one element; scratch is a (2, 4) or larger work array."""
    inv_L = 1.0 / L
    U = 0.0
    for p in range(ax_xi.shape[0]):
        _derivatives_into(ax_xi[p], inv_L, scratch)
        a0, a1, _, _ = _r_derivatives(e, scratch)
        eps = 0.5 * (a0 * a0 + a1 * a1 - 1.0)
        U += 0.5 * ax_w[p] * L * EA * eps * eps
    for p in range(bd_xi.shape[0]):
        _derivatives_into(bd_xi[p], inv_L, scratch)
        a0, a1, b0, b1 = _r_derivatives(e, scratch)
        kappa = (a0 * b1 - a1 * b0) / (a0 * a0 + a1 * a1)
        U += 0.5 * bd_w[p] * L * EI * kappa * kappa
    return U


@njit(cache=True, inline="always")
def elastic_force(e, L, EA, EI, ax_xi, ax_w, bd_xi, bd_w, f, k, with_tangent, s):
    """Write the elastic force dU/de into f (8,) and, if with_tangent, d2U/de2 into k (8, 8).

    s is a (4, 8) work array (rows: dS/ds, d2S/ds2, the gradient g); nothing is allocated.
    """
    inv_L = 1.0 / L
    for i in range(8):
        f[i] = 0.0
    if with_tangent:
        for i in range(8):
            for j in range(8):
                k[i, j] = 0.0

    # axial term: eps = (a.a - 1)/2 with a = r', deps/de_(2n+c) = d1[n] a[c]
    for p in range(ax_xi.shape[0]):
        _derivatives_into(ax_xi[p], inv_L, s)
        a0, a1, _, _ = _r_derivatives(e, s)
        eps = 0.5 * (a0 * a0 + a1 * a1 - 1.0)
        wt = ax_w[p] * L * EA
        for n in range(4):
            s[2, 2 * n] = s[0, n] * a0
            s[2, 2 * n + 1] = s[0, n] * a1
        for i in range(8):
            f[i] += wt * eps * s[2, i]
        if with_tangent:  # upper triangle only; mirrored at the end
            for i in range(8):
                wg = wt * s[2, i]
                for j in range(i, 8):
                    k[i, j] += wg * s[2, j]
            for n in range(4):
                we = wt * eps * s[0, n]
                for m in range(n, 4):
                    v = we * s[0, m]
                    k[2 * n, 2 * m] += v
                    k[2 * n + 1, 2 * m + 1] += v

    # bending term: kappa = c / nn with c = a x b (b = r''), nn = a.a
    for p in range(bd_xi.shape[0]):
        _derivatives_into(bd_xi[p], inv_L, s)
        a0, a1, b0, b1 = _r_derivatives(e, s)
        nn = a0 * a0 + a1 * a1
        c = a0 * b1 - a1 * b0
        inv = 1.0 / nn
        inv2 = inv * inv
        kappa = c * inv
        # dkappa/da = J b / nn - 2 c a / nn^2, J = [[0, 1], [-1, 0]]; dkappa/db = -J a / nn
        ka0 = b1 * inv - 2.0 * c * a0 * inv2
        ka1 = -b0 * inv - 2.0 * c * a1 * inv2
        kb0 = -a1 * inv
        kb1 = a0 * inv
        wt = bd_w[p] * L * EI
        for n in range(4):
            s[2, 2 * n] = s[0, n] * ka0 + s[1, n] * kb0
            s[2, 2 * n + 1] = s[0, n] * ka1 + s[1, n] * kb1
        for i in range(8):
            f[i] += wt * kappa * s[2, i]
        if with_tangent:
            for i in range(8):
                wg = wt * s[2, i]
                for j in range(i, 8):
                    k[i, j] += wg * s[2, j]
            # second derivatives of kappa(a, b); d2kappa/db2 = 0
            jb0 = b1
            jb1 = -b0
            inv3 = inv2 * inv
            kaa00 = -4.0 * jb0 * a0 * inv2 - 2.0 * c * inv2 + 8.0 * c * a0 * a0 * inv3
            kaa11 = -4.0 * jb1 * a1 * inv2 - 2.0 * c * inv2 + 8.0 * c * a1 * a1 * inv3
            kaa01 = -2.0 * (jb0 * a1 + a0 * jb1) * inv2 + 8.0 * c * a0 * a1 * inv3
            # d2kappa/(da_c db_d) = J_cd / nn - 2 a_c (a^T J)_d / nn^2, a^T J = (-a1, a0)
            kab00 = 2.0 * a0 * a1 * inv2
            kab01 = inv - 2.0 * a0 * a0 * inv2
            kab10 = -inv + 2.0 * a1 * a1 * inv2
            kab11 = -2.0 * a1 * a0 * inv2
            wk = wt * kappa
            for n in range(4):
                d1n = s[0, n]
                d2n = s[1, n]
                for m in range(n, 4):
                    p11 = d1n * s[0, m]
                    p12 = d1n * s[1, m]
                    p21 = d2n * s[0, m]
                    k[2 * n, 2 * m] += wk * (p11 * kaa00 + (p12 + p21) * kab00)
                    k[2 * n, 2 * m + 1] += wk * (p11 * kaa01 + p12 * kab01 + p21 * kab10)
                    k[2 * n + 1, 2 * m] += wk * (p11 * kaa01 + p12 * kab10 + p21 * kab01)
                    k[2 * n + 1, 2 * m + 1] += wk * (p11 * kaa11 + (p12 + p21) * kab11)
    if with_tangent:
        for i in range(1, 8):
            for j in range(i):
                k[i, j] = k[j, i]


_MASS_XI = np.zeros((4, 4))  # int S_i S_j dxi with S2, S4 taken per unit length: M = rhoA L D m D, D = diag(1, L, 1, L)
_rule = gauss(4)
for _xi, _w in zip(_rule.points, _rule.weights):
    _S = np.empty(4)
    shape_functions(_xi, 1.0, _S)
    _MASS_XI += _w * np.outer(_S, _S)


def mass_matrix(L: float, rho_A: float) -> np.ndarray:
    """Consistent mass matrix int rhoA S^T S ds (8, 8), integrated exactly (degree 6)."""
    D = np.array([1.0, L, 1.0, L])
    return rho_A * L * np.kron(_MASS_XI * np.outer(D, D), np.eye(2))


def load_vector(L: float, force_per_length) -> np.ndarray:
    """Generalized force int S^T w ds (8,) of a constant force per undeformed length w."""
    rule = gauss(2)
    S = np.empty(4)
    s = np.zeros(4)
    for xi, w in zip(rule.points, rule.weights):
        shape_functions(xi, L, S)
        s += w * L * S
    return np.kron(s, np.asarray(force_per_length, dtype=float))
