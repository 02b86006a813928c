"""Planar pin-jointed bar (truss) element: its declaration and pure compiled kernels.

Coordinates of one element: ``e = [r_A, r_B]``, the positions of its two nodes; linear
interpolation, so the axis is the chord ``d = r_B - r_A`` and the Green-Lagrange strain
``eps = (d.d / L^2 - 1) / 2`` is constant along the element. It carries axial force only,
``N = EA eps``, and has no slope: where a bar ends at a beam node it shares the position only.
Strain energy ``U = EA L eps^2 / 2``; mass consistent (``rhoA L / 6 [[2, 1], [1, 2]]`` per
direction) or lumped (``rhoA L / 2`` at each node).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.elements.base import CHUNK, ElementType, SectionSample, batch_energies, batch_forces, coordinates
from ancf.elements.nodes import POINT_2D

# Batch work array (elements.base): E (4 rows), A (4), F (4), then L, EA, RA (rho A) and MC, the
# mass coupling: 1 for the consistent mass, 0 for the lumped one (off-diagonal MC, diagonal 3 - MC,
# times rhoA L / 6).
ROW_E, ROW_A, ROW_F, ROW_L, ROW_EA, ROW_RA, ROW_MC = 0, 4, 8, 12, 13, 14, 15
BATCH_ROWS = 16
_E, _A, _F, _L, _EA, _RA, _MC = (r * CHUNK for r in (ROW_E, ROW_A, ROW_F, ROW_L, ROW_EA, ROW_RA, ROW_MC))
PACKED = 10
# packed upper triangle of the symmetric 4 x 4 element matrix, row by row
_UPPER = np.array([[0, 1, 2, 3], [1, 4, 5, 6], [2, 5, 7, 8], [3, 6, 8, 9]], dtype=np.int64)


class BarParameters(NamedTuple):
    """What the bar kernels need per element (arrays over the group's elements)."""

    L: np.ndarray
    EA: np.ndarray
    rho_A: np.ndarray
    mass_coupling: np.ndarray  # 1: consistent mass, 0: lumped


@njit(cache=True, inline="always")
def _load_parameters(p, start, nb, w):
    for j in range(nb):
        w[_L + j] = p.L[start + j]
        w[_EA + j] = p.EA[start + j]
        w[_RA + j] = p.rho_A[start + j]
        w[_MC + j] = p.mass_coupling[start + j]


@batch_forces.register(BarParameters)
def _batch_forces(parameters, start, nb, w, K, with_tangent, with_inertia):
    """Elastic (and inertia) forces and tangents of elements start .. start + nb - 1 (elements.base)."""
    _load_parameters(parameters, start, nb, w)
    _forces(nb, w, K, with_tangent, with_inertia)


@njit(cache=True, error_model="numpy")
def _forces(nb, w, K, with_tangent, with_inertia):
    """f_B = -f_A = EA eps d / L; with D = EA / L^3 d d^T + EA eps / L I, the tangent is
    [[D, -D], [-D, D]]; inertia M_e a_e."""
    C = CHUNK
    for j in range(nb):
        L = w[_L + j]
        d0 = w[_E + 2 * C + j] - w[_E + j]
        d1 = w[_E + 3 * C + j] - w[_E + C + j]
        eps = 0.5 * ((d0 * d0 + d1 * d1) / (L * L) - 1.0)
        f = w[_EA + j] * eps / L
        w[_F + j] = -f * d0
        w[_F + C + j] = -f * d1
        w[_F + 2 * C + j] = f * d0
        w[_F + 3 * C + j] = f * d1
        if with_tangent:
            s = w[_EA + j] / (L * L * L)
            D00, D01, D11 = s * d0 * d0 + f, s * d0 * d1, s * d1 * d1 + f
            K[_UPPER[0, 0], j], K[_UPPER[0, 1], j], K[_UPPER[1, 1], j] = D00, D01, D11
            K[_UPPER[2, 2], j], K[_UPPER[2, 3], j], K[_UPPER[3, 3], j] = D00, D01, D11
            K[_UPPER[0, 2], j], K[_UPPER[0, 3], j] = -D00, -D01
            K[_UPPER[1, 2], j], K[_UPPER[1, 3], j] = -D01, -D11
    if with_inertia:
        for j in range(nb):
            m = w[_RA + j] * w[_L + j] / 6.0
            off = m * w[_MC + j]
            diag = 3.0 * m - off
            for c in range(2):
                aa, ab = w[_A + c * C + j], w[_A + (2 + c) * C + j]
                w[_F + c * C + j] += diag * aa + off * ab
                w[_F + (2 + c) * C + j] += off * aa + diag * ab


@batch_energies.register(BarParameters)
def _batch_energies(parameters, start, nb, w):
    """Kinetic and strain energy of elements start .. start + nb - 1 (elements.base)."""
    _load_parameters(parameters, start, nb, w)
    return _energies(nb, w)


@njit(cache=True, error_model="numpy")
def _energies(nb, w):
    """Kinetic energy 1/2 a^T M_e a (rows A) and strain energy EA L eps^2 / 2 (rows E), summed."""
    C = CHUNK
    kinetic = strain = 0.0
    for j in range(nb):
        L = w[_L + j]
        d0 = w[_E + 2 * C + j] - w[_E + j]
        d1 = w[_E + 3 * C + j] - w[_E + C + j]
        eps = 0.5 * ((d0 * d0 + d1 * d1) / (L * L) - 1.0)
        strain += 0.5 * w[_EA + j] * L * eps * eps
        m = w[_RA + j] * L / 6.0
        off = m * w[_MC + j]
        for c in range(2):
            va, vb = w[_A + c * C + j], w[_A + (2 + c) * C + j]
            kinetic += 0.5 * ((3.0 * m - off) * (va * va + vb * vb) + 2.0 * off * va * vb)
    return kinetic, strain


def parameters(lengths, properties: dict, integration_name: str = "") -> BarParameters:
    """The kernels' parameters of elements with these lengths and member properties (the bar
    integrates exactly: the integration option of beams does not apply)."""
    return BarParameters(
        np.ascontiguousarray(lengths, dtype=float),
        np.ascontiguousarray(properties["EA"], dtype=float),
        np.ascontiguousarray(properties["rho_A"], dtype=float),
        np.where(np.asarray(properties["lumped_mass"], dtype=bool), 0.0, 1.0),
    )


def mass_matrices(parameters: BarParameters) -> np.ndarray:
    """Mass matrices (n, 4, 4), consistent or lumped as the parameters say."""
    m = parameters.rho_A * parameters.L / 6.0
    off = m * parameters.mass_coupling
    pattern = np.array([[1.0, 0.0], [0.0, 1.0]])
    blocks = np.stack([np.stack([3 * m - off, off], 1), np.stack([off, 3 * m - off], 1)], 1)  # (n, 2, 2)
    return np.einsum("eab,cd->eacbd", blocks, pattern).reshape(-1, 4, 4)


def load_vectors(parameters: BarParameters, force_per_length) -> np.ndarray:
    """Generalized forces (n, 4) of constant forces per undeformed length w (n, 2): w L / 2 at each node."""
    half = 0.5 * parameters.L[:, None] * np.asarray(force_per_length, dtype=float).reshape(-1, 2)
    return np.concatenate([half, half], axis=1)


def section_values(e, L, xi) -> SectionSample:
    """Strain, curvature (0), position and unit axis tangent at xi (p,) of elements of lengths L (p,)
    with coordinates e (..., p, 4): one state or many (leading axes)."""
    e, L, xi = np.asarray(e, dtype=float), np.asarray(L, dtype=float), np.asarray(xi, dtype=float)
    d = e[..., 2:] - e[..., :2]
    n = (d[..., 0] ** 2 + d[..., 1] ** 2) / L**2
    return SectionSample(
        strain=0.5 * (n - 1.0),
        curvature=np.zeros_like(n),
        position=e[..., :2] + xi[:, None] * d,
        tangent=d / np.linalg.norm(d, axis=-1)[..., None],
    )


def sample_points(integration_name: str = "") -> np.ndarray:
    """The element ends (the strain is constant along a bar)."""
    return np.array([0.0, 1.0])


BAR2D = ElementType(
    name="bar2d",
    node_type=POINT_2D,
    nodes=2,
    properties=("EA", "rho_A", "lumped_mass"),
    integrations=(),
    batch_rows=BATCH_ROWS,
    parameters=parameters,
    mass_matrices=mass_matrices,
    load_vectors=load_vectors,
    section_values=section_values,
    sample_points=sample_points,
)
_COORDINATES = BAR2D.coordinates  # a compile-time constant of the kernels


@coordinates.register(BarParameters)
def _coordinates(parameters):
    return _COORDINATES
