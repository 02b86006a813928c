"""Pin-jointed bar (truss) element, in the plane and in space: its declarations and pure compiled kernels.

Coordinates of one element: ``e = [r_A, r_B]``, the positions of its two nodes (d components each);
linear interpolation, so the axis is the chord ``d = r_B - r_A`` and the Green-Lagrange strain
``eps = (d.d / L^2 - 1) / 2`` is constant along the element. It carries axial force only,
``N = EA eps``, and has no slope: where a bar ends at a beam node it shares the position only.
Strain energy ``U = EA L eps^2 / 2``; mass consistent (``rhoA L / 6 [[2, 1], [1, 2]]`` per
direction) or lumped (``rhoA L / 2`` at each node). One set of kernels serves both dimensions: the
registered kernel of each parameters class passes its dimension D.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.elements.base import CHUNK, ElementType, SectionSample, batch_energies, batch_forces, coordinates
from ancf.elements.nodes import POINT_2D, POINT_3D


def batch_rows(D: int) -> int:
    """Rows of the batch work array (elements.base): E (2D rows), A (2D), F (2D), then L, EA, RA
    (rho A) and MC, the mass coupling: 1 for the consistent mass, 0 for the lumped one
    (off-diagonal MC, diagonal 3 - MC, times rhoA L / 6)."""
    return 6 * D + 4


@njit(cache=True, inline="always")
def _rows(D):
    """The offsets in the work array of E, A, F, L, EA, RA and MC."""
    C = CHUNK
    return 0, 2 * D * C, 4 * D * C, 6 * D * C, (6 * D + 1) * C, (6 * D + 2) * C, (6 * D + 3) * C


@njit(cache=True, inline="always")
def _upper(i, j, n):
    """The index of entry (i, j), i <= j, in the packed upper triangle of a symmetric n x n matrix, row by row."""
    return i * n - i * (i - 1) // 2 + (j - i)


class BarParameters(NamedTuple):
    """What the planar bar kernels need per element (arrays over the group's elements)."""

    L: np.ndarray
    EA: np.ndarray
    rho_A: np.ndarray
    mass_coupling: np.ndarray  # 1: consistent mass, 0: lumped


class SpaceBarParameters(NamedTuple):
    """What the bar kernels need per element in space (the fields of BarParameters)."""

    L: np.ndarray
    EA: np.ndarray
    rho_A: np.ndarray
    mass_coupling: np.ndarray


@njit(cache=True, inline="always")
def _load_parameters(p, start, nb, w, D):
    _, _, _, L, EA, RA, MC = _rows(D)
    for j in range(nb):
        w[L + j] = p.L[start + j]
        w[EA + j] = p.EA[start + j]
        w[RA + j] = p.rho_A[start + j]
        w[MC + j] = p.mass_coupling[start + j]


@batch_forces.register(BarParameters)
def _batch_forces(parameters, start, nb, w, K, with_tangent, with_inertia):
    """Elastic (and inertia) forces and tangents of elements start .. start + nb - 1 (elements.base)."""
    _load_parameters(parameters, start, nb, w, 2)
    _forces(nb, w, K, with_tangent, with_inertia, 2)


@batch_forces.register(SpaceBarParameters)
def _space_batch_forces(parameters, start, nb, w, K, with_tangent, with_inertia):
    """As _batch_forces, in space."""
    _load_parameters(parameters, start, nb, w, 3)
    _forces(nb, w, K, with_tangent, with_inertia, 3)


@njit(cache=True, inline="always")
def _chord(w, E, j, c, D):
    """Component c of the chord d = r_B - r_A of element j."""
    return w[E + (D + c) * CHUNK + j] - w[E + c * CHUNK + j]


@njit(cache=True, inline="always")
def _strain(w, E, L, j, D):
    """The Green-Lagrange strain (d.d / L^2 - 1) / 2 of element j."""
    square = 0.0
    for c in range(D):
        dc = _chord(w, E, j, c, D)
        square += dc * dc
    return 0.5 * (square / (L * L) - 1.0)


@njit(cache=True, error_model="numpy")
def _forces(nb, w, K, with_tangent, with_inertia, D):
    """f_B = -f_A = EA eps d / L; with D = EA / L^3 d d^T + EA eps / L I, the tangent is
    [[D, -D], [-D, D]]; inertia M_e a_e."""
    C = CHUNK
    E, A, F, L_, EA, RA, MC = _rows(D)
    n = 2 * D
    for j in range(nb):
        L = w[L_ + j]
        f = w[EA + j] * _strain(w, E, L, j, D) / L
        for c in range(D):
            dc = _chord(w, E, j, c, D)
            w[F + c * C + j] = -f * dc
            w[F + (D + c) * C + j] = f * dc
        if with_tangent:
            s = w[EA + j] / (L * L * L)
            for a in range(D):
                for b in range(a, D):
                    v = s * _chord(w, E, j, a, D) * _chord(w, E, j, b, D)
                    if a == b:
                        v += f
                    K[_upper(a, b, n), j] = v
                    K[_upper(D + a, D + b, n), j] = v
                    K[_upper(a, D + b, n), j] = -v
                    K[_upper(b, D + a, n), j] = -v
    if with_inertia:
        for j in range(nb):
            m = w[RA + j] * w[L_ + j] / 6.0
            off = m * w[MC + j]
            diag = 3.0 * m - off
            for c in range(D):
                aa, ab = w[A + c * C + j], w[A + (D + c) * C + j]
                w[F + c * C + j] += diag * aa + off * ab
                w[F + (D + c) * C + j] += off * aa + diag * ab


@batch_energies.register(BarParameters)
def _batch_energies(parameters, start, nb, w):
    """Kinetic and strain energy of elements start .. start + nb - 1 (elements.base)."""
    _load_parameters(parameters, start, nb, w, 2)
    return _energies(nb, w, 2)


@batch_energies.register(SpaceBarParameters)
def _space_batch_energies(parameters, start, nb, w):
    """As _batch_energies, in space."""
    _load_parameters(parameters, start, nb, w, 3)
    return _energies(nb, w, 3)


@njit(cache=True, error_model="numpy")
def _energies(nb, w, D):
    """Kinetic energy 1/2 a^T M_e a (rows A) and strain energy EA L eps^2 / 2 (rows E), summed."""
    C = CHUNK
    E, A, _, L_, EA, RA, MC = _rows(D)
    kinetic = strain = 0.0
    for j in range(nb):
        L = w[L_ + j]
        eps = _strain(w, E, L, j, D)
        strain += 0.5 * w[EA + j] * L * eps * eps
        m = w[RA + j] * L / 6.0
        off = m * w[MC + j]
        for c in range(D):
            va, vb = w[A + c * C + j], w[A + (D + c) * C + j]
            kinetic += 0.5 * ((3.0 * m - off) * (va * va + vb * vb) + 2.0 * off * va * vb)
    return kinetic, strain


def _parameters(cls):
    def parameters(lengths, properties: dict, integration_name: str = ""):
        """The kernels' parameters of elements with these lengths and member properties (the bar
        integrates exactly: the integration option of beams does not apply)."""
        return cls(
            np.ascontiguousarray(lengths, dtype=float),
            np.ascontiguousarray(properties["EA"], dtype=float),
            np.ascontiguousarray(properties["rho_A"], dtype=float),
            np.where(np.asarray(properties["lumped_mass"], dtype=bool), 0.0, 1.0),
        )

    return parameters


def mass_matrices(parameters) -> np.ndarray:
    """Mass matrices (n, 2D, 2D), consistent or lumped as the parameters say."""
    D = _DIMENSION[type(parameters)]
    m = parameters.rho_A * parameters.L / 6.0
    off = m * parameters.mass_coupling
    blocks = np.stack([np.stack([3 * m - off, off], 1), np.stack([off, 3 * m - off], 1)], 1)  # (n, 2, 2)
    return np.einsum("eab,cd->eacbd", blocks, np.eye(D)).reshape(-1, 2 * D, 2 * D)


def load_vectors(parameters, force_per_length) -> np.ndarray:
    """Generalized forces (n, 2D) of constant forces per undeformed length w (n, D): w L / 2 at each node."""
    D = _DIMENSION[type(parameters)]
    half = 0.5 * parameters.L[:, None] * np.asarray(force_per_length, dtype=float).reshape(-1, D)
    return np.concatenate([half, half], axis=1)


def section_values(e, L, xi) -> SectionSample:
    """Strain, curvature (0), position and unit axis tangent at xi (p,) of elements of lengths L (p,)
    with coordinates e (..., p, 2D): one state or many (leading axes)."""
    e, L, xi = np.asarray(e, dtype=float), np.asarray(L, dtype=float), np.asarray(xi, dtype=float)
    D = e.shape[-1] // 2
    d = e[..., D:] - e[..., :D]
    square = d[..., 0] ** 2
    for c in range(1, D):
        square = square + d[..., c] ** 2
    n = square / L**2
    return SectionSample(
        strain=0.5 * (n - 1.0),
        curvature=np.zeros_like(n) if D == 2 else np.zeros(n.shape + (3,)),
        position=e[..., :D] + xi[:, None] * d,
        tangent=d / np.linalg.norm(d, axis=-1)[..., None],
    )


def sample_points(integration_name: str = "") -> np.ndarray:
    """The element ends (the strain is constant along a bar)."""
    return np.array([0.0, 1.0])


def section_moment(curvature, properties) -> np.ndarray:
    """No moment: a bar has no bending stiffness (its curvature is zero)."""
    return np.zeros_like(curvature)


_DIMENSION = {BarParameters: 2, SpaceBarParameters: 3}


def _declaration(name: str, node_type, cls) -> ElementType:
    return ElementType(
        name=name,
        node_type=node_type,
        nodes=2,
        properties=("EA", "rho_A", "lumped_mass"),
        integrations=(),
        batch_rows=batch_rows(node_type.dimension),
        parameters=_parameters(cls),
        mass_matrices=mass_matrices,
        load_vectors=load_vectors,
        section_values=section_values,
        sample_points=sample_points,
        section_moment=section_moment,
    )


BAR2D = _declaration("bar2d", POINT_2D, BarParameters)
BAR3D = _declaration("bar3d", POINT_3D, SpaceBarParameters)
_COORDINATES_2D, _COORDINATES_3D = BAR2D.coordinates, BAR3D.coordinates  # compile-time constants of the kernels


@coordinates.register(BarParameters)
def _coordinates(parameters):
    return _COORDINATES_2D


@coordinates.register(SpaceBarParameters)
def _space_coordinates(parameters):
    return _COORDINATES_3D
