"""ANCF gradient-deficient beam ("cable") element in space: its declaration and pure compiled kernels.

Coordinates of one element, in this order: ``e = [r_A, r'_A, r_B, r'_B]``, the position and the
slope ``r' = dr/ds`` of its two nodes, each a 3-vector; ``r(s) = sum_n S_n(s) e_n`` with the cubic
Hermite functions of the planar element (ancf.elements.hermite) applied to each component.
Strain energy ``U = 1/2 int (EA eps^2 + EI |kappa|^2) ds`` with the Green-Lagrange axial strain
``eps = (r'.r' - 1)/2`` and the curvature vector ``kappa = (r' x r'') / |r'|^2``, whose length is
the rotation rate of the tangent per unit undeformed length, so that bending does not change with
stretch and the axial force is ``EA eps``. With ``a = r'``, ``b = r''``:
``|kappa|^2 = f(a, b) = |a x b|^2 / (a.a)^2 = (b.b)/(a.a) - (a.b)^2/(a.a)^2``, whose gradient and
Hessian in (a, b) the kernels evaluate in closed form (docs/theory.md).

What it cannot carry: a moment about its own axis (there is no coordinate of the section's twist),
and two bending stiffnesses (there is no section orientation: EI is the same about every axis).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.elements import hermite
from ancf.elements.base import CHUNK, ElementType, SectionSample, batch_energies, batch_forces, coordinates
from ancf.elements.cable2d import INTEGRATIONS, cable_parameters, sample_points
from ancf.elements.hermite import MASS, basis, coefficients
from ancf.elements.nodes import POINT_SLOPE_3D

# Packed upper triangle of a symmetric 12 x 12 element matrix: entry (i, j), i <= j, at UPPER[i, j]
# (and UPPER[j, i]) of a 78-vector; UPPER_PAIRS[u] is the (i, j) of entry u.
UPPER = np.zeros((12, 12), dtype=np.int64)
for _i in range(12):
    for _j in range(_i, 12):
        UPPER[_i, _j] = UPPER[_j, _i] = _i * 12 - _i * (_i - 1) // 2 + (_j - _i)
PACKED = 78
UPPER_PAIRS = np.array([(i, j) for i in range(12) for j in range(i, 12)], dtype=np.int64)
# the 3 x 3 symmetric blocks' entries in the H rows: (0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)
SYM = np.array([[0, 1, 2], [1, 3, 4], [2, 4, 5]], dtype=np.int64)

# The batch work array (elements.base): E (12 rows: the element coordinates, row 3 n + c for node
# slot n = r_A, r'_A, r_B, r'_B and component c), A (12: their accelerations or velocities), F (12:
# the force), then L, EA, EI, RA (rho A) and scratch: G (12, a gradient), W, H (21: the point's
# weighted Hessian in (a, b): aa (6), ab (9, row-major), bb (6)), P (5: powers of 1/L).
ROW_E, ROW_A, ROW_F, ROW_L, ROW_EA, ROW_EI, ROW_RA = 0, 12, 24, 36, 37, 38, 39
_G, _W, _H, _P = 40 * CHUNK, 52 * CHUNK, 53 * CHUNK, 74 * CHUNK  # scratch rows (offsets)
BATCH_ROWS = 79
_E, _A, _L, _EA, _EI, _RA, _F = (r * CHUNK for r in (ROW_E, ROW_A, ROW_L, ROW_EA, ROW_EI, ROW_RA, ROW_F))
_AB, _BB = 6, 15  # first H rows of the ab and bb blocks


@njit(cache=True, inline="always")
def _component(w, j, s0, s1, s2, s3, c):
    """Component c of sum_n s_n e_(3n + c) for element j: r' or r'' from the shape derivatives s."""
    C = CHUNK
    return (
        s0 * w[_E + c * C + j]
        + s1 * w[_E + (3 + c) * C + j]
        + s2 * w[_E + (6 + c) * C + j]
        + s3 * w[_E + (9 + c) * C + j]
    )


@njit(cache=True, inline="always")
def _derivatives_at(w, j, c, d, il):
    """r' = (a0, a1, a2) and r'' = (b0, b1, b2) of element j at a point with coefficients c, d; il = 1/L."""
    s0, s2 = c[0] * il, c[2] * il
    t0, t1, t2, t3 = d[0] * il * il, d[1] * il, d[2] * il * il, d[3] * il
    a0 = _component(w, j, s0, c[1], s2, c[3], 0)
    a1 = _component(w, j, s0, c[1], s2, c[3], 1)
    a2 = _component(w, j, s0, c[1], s2, c[3], 2)
    b0 = _component(w, j, t0, t1, t2, t3, 0)
    b1 = _component(w, j, t0, t1, t2, t3, 1)
    b2 = _component(w, j, t0, t1, t2, t3, 2)
    return a0, a1, a2, b0, b1, b2


@njit(cache=True, inline="always")
def _add(w, row, j, v):
    w[row * CHUNK + j] += v


@njit(cache=True, error_model="numpy")
def elastic_forces(nb, w, K, ax_xi, ax_w, bd_xi, bd_w, with_tangent):
    """Elastic forces dU/de of elements 0 .. nb - 1 (nb <= CHUNK) of the batch array w into its rows F
    and, if with_tangent, the packed upper triangles (UPPER) of their tangents d2U/de2 into K[:, :nb].
    Loops over elements are innermost, for SIMD; nothing is allocated."""
    C = CHUNK
    for j in range(nb):  # powers of 1/L
        il = 1.0 / w[_L + j]
        w[_P + j] = 1.0
        w[_P + C + j] = il
        w[_P + 2 * C + j] = il * il
        w[_P + 3 * C + j] = il * il * il
        w[_P + 4 * C + j] = il * il * il * il
    for j in range(nb):
        for r in range(12):
            w[_F + r * C + j] = 0.0
    if with_tangent:
        K[:, :nb] = 0.0
    rows = w[: BATCH_ROWS * C].reshape(BATCH_ROWS, C)
    G, W, H, P = rows[_G // C : _G // C + 12], rows[_W // C], rows[_H // C : _H // C + 21], rows[_P // C : _P // C + 5]

    # axial term: eps = (a.a - 1)/2 with a = r' = sum_n s_n e_n, deps/de_(3n+c) = s_n a_c
    for p in range(ax_xi.shape[0]):
        c, _ = coefficients(ax_xi[p])
        wp = ax_w[p]
        for j in range(nb):
            il = w[_P + C + j]
            s = (c[0] * il, c[1], c[2] * il, c[3])
            a0 = _component(w, j, s[0], s[1], s[2], s[3], 0)
            a1 = _component(w, j, s[0], s[1], s[2], s[3], 1)
            a2 = _component(w, j, s[0], s[1], s[2], s[3], 2)
            eps = 0.5 * (a0 * a0 + a1 * a1 + a2 * a2 - 1.0)
            wt = wp * w[_L + j] * w[_EA + j]
            W[j] = wt
            H[0, j] = wt * eps
            for n in range(4):
                g0, g1, g2 = s[n] * a0, s[n] * a1, s[n] * a2
                G[3 * n, j] = g0
                G[3 * n + 1, j] = g1
                G[3 * n + 2, j] = g2
                _add(w, ROW_F + 3 * n, j, wt * eps * g0)
                _add(w, ROW_F + 3 * n + 1, j, wt * eps * g1)
                _add(w, ROW_F + 3 * n + 2, j, wt * eps * g2)
        if with_tangent:
            _add_outer(G, W, K, nb)
            # eps times d2eps/de2 = s s^T (x) I3
            for n in range(4):
                for m in range(n, 4):
                    cc = c[n] * c[m]
                    Lp = P[(n + 1) % 2 + (m + 1) % 2]
                    for x in range(3):
                        k = K[UPPER[3 * n + x, 3 * m + x]]
                        for j in range(nb):
                            k[j] += H[0, j] * cc * Lp[j]

    # bending term: U = k/2 f(a, b), f = |a x b|^2 / n^2, n = a.a, with a = r', b = r''
    for p in range(bd_xi.shape[0]):
        c, d = coefficients(bd_xi[p])
        wp = bd_w[p]
        for j in range(nb):
            il, il2 = w[_P + C + j], w[_P + 2 * C + j]
            s = (c[0] * il, c[1], c[2] * il, c[3])
            t = (d[0] * il2, d[1] * il, d[2] * il2, d[3] * il)
            a0, a1, a2, b0, b1, b2 = _derivatives_at(w, j, c, d, il)
            x0, x1, x2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0  # a x b
            nn = a0 * a0 + a1 * a1 + a2 * a2
            mm = b0 * b0 + b1 * b1 + b2 * b2
            pp = a0 * b0 + a1 * b1 + a2 * b2
            cc = x0 * x0 + x1 * x1 + x2 * x2
            inv = 1.0 / nn
            inv2 = inv * inv
            inv3 = inv2 * inv
            half = 0.5 * wp * w[_L + j] * w[_EI + j]
            # f_a = 2 (b x c) / n^2 - 4 |c|^2 a / n^3, f_b = 2 (c x a) / n^2
            fa0 = 2.0 * (b1 * x2 - b2 * x1) * inv2 - 4.0 * cc * a0 * inv3
            fa1 = 2.0 * (b2 * x0 - b0 * x2) * inv2 - 4.0 * cc * a1 * inv3
            fa2 = 2.0 * (b0 * x1 - b1 * x0) * inv2 - 4.0 * cc * a2 * inv3
            fb0 = 2.0 * (x1 * a2 - x2 * a1) * inv2
            fb1 = 2.0 * (x2 * a0 - x0 * a2) * inv2
            fb2 = 2.0 * (x0 * a1 - x1 * a0) * inv2
            for n in range(4):
                _add(w, ROW_F + 3 * n, j, half * (s[n] * fa0 + t[n] * fb0))
                _add(w, ROW_F + 3 * n + 1, j, half * (s[n] * fa1 + t[n] * fb1))
                _add(w, ROW_F + 3 * n + 2, j, half * (s[n] * fa2 + t[n] * fb2))
            # the Hessian of f, times k/2 (also without the tangent: a branch would stop the loop
            # from vectorizing)
            alpha = -mm * inv2 + 2.0 * pp * pp * inv3
            caa = 8.0 * mm * inv3 - 24.0 * pp * pp * inv3 * inv
            cab = 8.0 * pp * inv3
            cbb = -2.0 * inv2
            beta = -2.0 * pp * inv2
            a = (a0, a1, a2)
            b = (b0, b1, b2)
            for x in range(3):
                for y in range(x, 3):
                    v = caa * a[x] * a[y] + cab * (a[x] * b[y] + b[x] * a[y]) + cbb * b[x] * b[y]
                    H[SYM[x, y], j] = half * (v + (2.0 * alpha if x == y else 0.0))
                    H[_BB + SYM[x, y], j] = half * (cbb * a[x] * a[y] + (2.0 * inv if x == y else 0.0))
                for y in range(3):
                    v = cab * a[x] * a[y] - 4.0 * inv2 * a[x] * b[y] + cbb * b[x] * a[y]
                    H[_AB + 3 * x + y, j] = half * (v + (beta if x == y else 0.0))
        if with_tangent:
            for n in range(4):
                for m in range(n, 4):
                    e = (n + 1) % 2 + (m + 1) % 2  # s_n s_m carries 1/L^e, s t and t s 1/L^(e+1), t t 1/L^(e+2)
                    ss, st, ts, tt = c[n] * c[m], c[n] * d[m], d[n] * c[m], d[n] * d[m]
                    P0, P1, P2 = P[e], P[e + 1], P[e + 2]
                    for x in range(3):
                        for y in range(x if m == n else 0, 3):
                            k = K[UPPER[3 * n + x, 3 * m + y]]
                            haa, hbb = H[SYM[x, y]], H[_BB + SYM[x, y]]
                            hab, hba = H[_AB + 3 * x + y], H[_AB + 3 * y + x]
                            for j in range(nb):
                                k[j] += ss * P0[j] * haa[j] + (st * hab[j] + ts * hba[j]) * P1[j] + tt * P2[j] * hbb[j]


@njit(cache=True, inline="always")
def _add_outer(G, W, K, nb):
    """K += W G G^T on the packed upper triangle, element by element."""
    for u in range(PACKED):
        gi, gj, k = G[UPPER_PAIRS[u, 0]], G[UPPER_PAIRS[u, 1]], K[u]
        for j in range(nb):
            k[j] += W[j] * gi[j] * gj[j]


@njit(cache=True, error_model="numpy")
def inertia_forces(nb, w):
    """Add the inertia forces M_e a_e of elements 0 .. nb - 1 (a_e: rows A of w) to their rows F.

    M_e = rhoA L (D MASS D) (x) I3 with D = diag(1, L, 1, L)."""
    C = CHUNK
    for n in range(4):
        for c in range(3):
            for j in range(nb):
                L = w[_L + j]
                v = 0.0
                for m in range(4):
                    v += MASS[n, m] * (L if m % 2 else 1.0) * w[_A + (3 * m + c) * C + j]
                w[_F + (3 * n + c) * C + j] += w[_RA + j] * L * (L if n % 2 else 1.0) * v


@njit(cache=True, error_model="numpy")
def element_energies(nb, w, ax_xi, ax_w, bd_xi, bd_w):
    """Sums over elements 0 .. nb - 1 of w of the kinetic energy 1/2 v^T M_e v (velocities in rows A)
    and the strain energy 1/2 int (EA eps^2 + EI |kappa|^2) ds (coordinates in rows E)."""
    C = CHUNK
    strain = 0.0
    for p in range(ax_xi.shape[0]):
        c, d = coefficients(ax_xi[p])
        for j in range(nb):
            a0, a1, a2, _, _, _ = _derivatives_at(w, j, c, d, 1.0 / w[_L + j])
            eps = 0.5 * (a0 * a0 + a1 * a1 + a2 * a2 - 1.0)
            strain += 0.5 * ax_w[p] * w[_L + j] * w[_EA + j] * eps * eps
    for p in range(bd_xi.shape[0]):
        c, d = coefficients(bd_xi[p])
        for j in range(nb):
            a0, a1, a2, b0, b1, b2 = _derivatives_at(w, j, c, d, 1.0 / w[_L + j])
            x0, x1, x2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
            nn = a0 * a0 + a1 * a1 + a2 * a2
            strain += 0.5 * bd_w[p] * w[_L + j] * w[_EI + j] * (x0 * x0 + x1 * x1 + x2 * x2) / (nn * nn)
    kinetic = 0.0
    for n in range(4):
        for m in range(4):
            for j in range(nb):
                L = w[_L + j]
                scale = 0.5 * w[_RA + j] * L * MASS[n, m] * (L if n % 2 else 1.0) * (L if m % 2 else 1.0)
                vv = 0.0
                for x in range(3):
                    vv += w[_A + (3 * n + x) * C + j] * w[_A + (3 * m + x) * C + j]
                kinetic += scale * vv
    return kinetic, strain


class Cable3DParameters(NamedTuple):
    """What the kernels need per element (arrays over the group's elements) and the rules."""

    L: np.ndarray
    EA: np.ndarray
    EI: np.ndarray
    rho_A: np.ndarray
    axial_points: np.ndarray
    axial_weights: np.ndarray
    bending_points: np.ndarray
    bending_weights: np.ndarray


@njit(cache=True, inline="always")
def _load_parameters(p, start, nb, w):
    for j in range(nb):
        w[_L + j] = p.L[start + j]
        w[_EA + j] = p.EA[start + j]
        w[_EI + j] = p.EI[start + j]
        w[_RA + j] = p.rho_A[start + j]


@batch_forces.register(Cable3DParameters)
def _batch_forces(parameters, start, nb, w, K, with_tangent, with_inertia):
    """Elastic (and inertia) forces and tangents of elements start .. start + nb - 1 (elements.base)."""
    p = parameters
    _load_parameters(p, start, nb, w)
    elastic_forces(nb, w, K, p.axial_points, p.axial_weights, p.bending_points, p.bending_weights, with_tangent)
    if with_inertia:
        inertia_forces(nb, w)


@batch_energies.register(Cable3DParameters)
def _batch_energies(parameters, start, nb, w):
    """Kinetic and strain energy of elements start .. start + nb - 1 (elements.base)."""
    p = parameters
    _load_parameters(p, start, nb, w)
    return element_energies(nb, w, p.axial_points, p.axial_weights, p.bending_points, p.bending_weights)


def parameters(lengths, properties: dict, integration_name: str) -> Cable3DParameters:
    """The kernels' parameters of elements with these lengths and member properties."""
    return cable_parameters(Cable3DParameters, lengths, properties, integration_name)


def mass_matrices(parameters: Cable3DParameters) -> np.ndarray:
    """Consistent mass matrices (n, 12, 12) of the elements, integrated exactly (hermite.mass_matrices)."""
    return hermite.mass_matrices(parameters.L, parameters.rho_A, 3)


def load_vectors(parameters: Cable3DParameters, force_per_length) -> np.ndarray:
    """Generalized forces (n, 12) of constant forces per undeformed length w (n, 3) (hermite.load_vectors)."""
    return hermite.load_vectors(parameters.L, force_per_length, 3)


def section_values(e, L, xi) -> SectionSample:
    """Strain, curvature vector (..., p, 3), position and unit axis tangent at xi (p,) of elements of
    lengths L (p,) with coordinates e (..., p, 12): one state or many (leading axes)."""
    e = np.asarray(e, dtype=float)
    S, dS, ddS = basis(xi, L)
    nodal = e.reshape(e.shape[:-1] + (4, 3))
    r, a, b = (np.einsum("pn,...pnc->...pc", f, nodal) for f in (S, dS, ddS))
    n = np.einsum("...c,...c->...", a, a)
    return SectionSample(
        strain=0.5 * (n - 1.0),
        curvature=np.cross(a, b) / n[..., None],
        position=r,
        tangent=a / np.sqrt(n)[..., None],
    )


def section_moment(curvature, properties) -> np.ndarray:
    """The moment vector EI kappa at points of curvature vector kappa (..., p, 3), EI (p,) of each point."""
    return properties["EI"][:, None] * curvature


CABLE3D = ElementType(
    name="cable3d",
    node_type=POINT_SLOPE_3D,
    nodes=2,
    properties=("EA", "EI", "rho_A"),
    integrations=INTEGRATIONS,
    batch_rows=BATCH_ROWS,
    parameters=parameters,
    mass_matrices=mass_matrices,
    load_vectors=load_vectors,
    section_values=section_values,
    sample_points=sample_points,
    section_moment=section_moment,
)

_COORDINATES = CABLE3D.coordinates  # a compile-time constant of the kernels


@coordinates.register(Cable3DParameters)
def _coordinates(parameters):
    return _COORDINATES
