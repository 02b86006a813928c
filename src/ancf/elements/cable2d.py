"""Planar ANCF gradient-deficient beam ("cable") element: its declaration and pure compiled kernels.

Coordinates of one element, in this order: ``e = [r_A, r'_A, r_B, r'_B]``, the position and
the slope ``r' = dr/ds`` of its two nodes, each a 2-vector. ``r(s) = sum_n S_n(s) e_n`` with the
cubic Hermite functions ``S_n``. Strain energy ``U = 1/2 int (EA eps^2 + EI kappa^2) ds`` with
the Green-Lagrange axial strain ``eps = (r'.r' - 1)/2`` and the rotation-rate curvature
``kappa = (r' x r'') / |r'|^2``, which makes bending independent of stretch, so that the axial
force is ``EA eps`` (docs/theory.md).
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.elements import hermite
from ancf.elements.base import CHUNK, ElementType, SectionSample, batch_energies, batch_forces, coordinates
from ancf.elements.hermite import MASS, basis, coefficients
from ancf.elements.nodes import POINT_SLOPE_2D
from ancf.quadrature import Rule, gauss, lobatto3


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
    strain of the cubic element, and both rules are still exact for the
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


# Packed upper triangle of a symmetric 8 x 8 element matrix: entry (i, j), i <= j, at UPPER[i, j]
# (and UPPER[j, i]) of a 36-vector; UPPER_PAIRS[u] is the (i, j) of entry u.
UPPER = np.zeros((8, 8), dtype=np.int64)
for _i in range(8):
    for _j in range(_i, 8):
        UPPER[_i, _j] = UPPER[_j, _i] = _i * 8 - _i * (_i - 1) // 2 + (_j - _i)
PACKED = 36
UPPER_PAIRS = np.array([(i, j) for i in range(8) for j in range(i, 8)], dtype=np.int64)

# The batched kernels work on up to CHUNK elements at once in one flat work array of BATCH_ROWS
# rows of CHUNK values (elements.base): E (8 rows: the element coordinates), A (8 rows: their
# accelerations or velocities), F (8 rows: the force), then L, EA, EI, RA (rho A) and scratch.
# All offsets in the work array are compile-time constants, so the compiler can see that its rows
# do not overlap and run the loops over elements in SIMD registers.
ROW_E, ROW_A, ROW_F, ROW_L, ROW_EA, ROW_EI, ROW_RA = 0, 8, 16, 24, 25, 26, 27
_G, _W, _H, _P = 28 * CHUNK, 36 * CHUNK, 37 * CHUNK, 43 * CHUNK  # scratch rows (offsets)
BATCH_ROWS = 47
_E, _A, _L, _EA, _EI, _RA, _F = (r * CHUNK for r in (ROW_E, ROW_A, ROW_L, ROW_EA, ROW_EI, ROW_RA, ROW_F))


@njit(cache=True, inline="always")
def _gradient(w, n, j, sn, tn, x0, x1, y0, y1, f):
    """Rows 2n, 2n + 1 of the gradient G: sn (x0, x1) + tn (y0, y1), and F += f G there."""
    g0 = sn * x0 + tn * y0
    g1 = sn * x1 + tn * y1
    w[_G + 2 * n * CHUNK + j] = g0
    w[_G + (2 * n + 1) * CHUNK + j] = g1
    w[_F + 2 * n * CHUNK + j] += f * g0
    w[_F + (2 * n + 1) * CHUNK + j] += f * g1


@njit(cache=True, inline="always")
def _slope(w, j, s0, s1, s2, s3, c):
    """Component c of sum_n s_n e_(2n + c) for element j: r' or r'' from the shape derivatives s."""
    C = CHUNK
    return (
        s0 * w[_E + c * C + j]
        + s1 * w[_E + (2 + c) * C + j]
        + s2 * w[_E + (4 + c) * C + j]
        + s3 * w[_E + (6 + c) * C + j]
    )


@njit(cache=True, inline="always")
def _r_derivatives_at(w, j, c, d, il):
    """r' = (a0, a1) and r'' = (b0, b1) of element j of w at a point with coefficients c, d; il = 1/L."""
    s0, s2 = c[0] * il, c[2] * il
    t0, t1, t2, t3 = d[0] * il * il, d[1] * il, d[2] * il * il, d[3] * il
    a0, a1 = _slope(w, j, s0, c[1], s2, c[3], 0), _slope(w, j, s0, c[1], s2, c[3], 1)
    return a0, a1, _slope(w, j, t0, t1, t2, t3, 0), _slope(w, j, t0, t1, t2, t3, 1)


@njit(cache=True, error_model="numpy")
def elastic_forces(nb, w, K, ax_xi, ax_w, bd_xi, bd_w, with_tangent):
    """Elastic forces dU/de of elements 0 .. nb - 1 (nb <= CHUNK) of the batch array w into its
    rows F and, if with_tangent, the packed upper triangles (UPPER) of their tangents d2U/de2
    into K[:, :nb]. Loops over elements are innermost, for SIMD; nothing is allocated.

    The loops that compute values per element index w at constant offsets; the loops that add to
    K pick rows at run time and use row views (an index that is not provably >= 0 costs a
    wraparound test per element).
    """
    C = CHUNK
    for j in range(nb):  # powers of 1/L
        il = 1.0 / w[_L + j]
        w[_P + j] = 1.0
        w[_P + C + j] = il
        w[_P + 2 * C + j] = il * il
        w[_P + 3 * C + j] = il * il * il
    for j in range(nb):
        for r in range(8):
            w[_F + r * C + j] = 0.0
    if with_tangent:
        K[:, :nb] = 0.0
    rows = w[: BATCH_ROWS * C].reshape(BATCH_ROWS, C)
    G, W, H, P = rows[_G // C : _G // C + 8], rows[_W // C], rows[_H // C : _H // C + 6], rows[_P // C : _P // C + 4]

    # axial term: eps = (a.a - 1)/2 with a = r' = sum_n s0_n e_n, deps/de_(2n+c) = s0_n a_c
    for p in range(ax_xi.shape[0]):
        c, _ = coefficients(ax_xi[p])
        wp = ax_w[p]
        for j in range(nb):
            il = w[_P + C + j]
            s0, s2 = c[0] * il, c[2] * il
            a0 = _slope(w, j, s0, c[1], s2, c[3], 0)
            a1 = _slope(w, j, s0, c[1], s2, c[3], 1)
            eps = 0.5 * (a0 * a0 + a1 * a1 - 1.0)
            wt = wp * w[_L + j] * w[_EA + j]
            w[_W + j] = wt
            w[_H + j] = wt * eps
            _gradient(w, 0, j, s0, 0.0, a0, a1, 0.0, 0.0, wt * eps)
            _gradient(w, 1, j, c[1], 0.0, a0, a1, 0.0, 0.0, wt * eps)
            _gradient(w, 2, j, s2, 0.0, a0, a1, 0.0, 0.0, wt * eps)
            _gradient(w, 3, j, c[3], 0.0, a0, a1, 0.0, 0.0, wt * eps)
        if with_tangent:
            _add_outer(G, W, K, nb)
            # eps times d2eps/de2 = s0 s0^T (x) I2
            for n in range(4):
                for m in range(n, 4):
                    cc = c[n] * c[m]
                    Lp, kx, ky = P[(n + 1) % 2 + (m + 1) % 2], K[UPPER[2 * n, 2 * m]], K[UPPER[2 * n + 1, 2 * m + 1]]
                    for j in range(nb):
                        v = H[0, j] * cc * Lp[j]
                        kx[j] += v
                        ky[j] += v

    # bending term: kappa = c / nn with c = a x b (a = r', b = r'' = sum_n s1_n e_n), nn = a.a
    for p in range(bd_xi.shape[0]):
        c, d = coefficients(bd_xi[p])
        wp = bd_w[p]
        for j in range(nb):
            il, il2 = w[_P + C + j], w[_P + 2 * C + j]
            s0, s2 = c[0] * il, c[2] * il
            t0, t1, t2, t3 = d[0] * il2, d[1] * il, d[2] * il2, d[3] * il
            a0 = _slope(w, j, s0, c[1], s2, c[3], 0)
            a1 = _slope(w, j, s0, c[1], s2, c[3], 1)
            b0 = _slope(w, j, t0, t1, t2, t3, 0)
            b1 = _slope(w, j, t0, t1, t2, t3, 1)
            inv = 1.0 / (a0 * a0 + a1 * a1)
            kappa = (a0 * b1 - a1 * b0) * inv
            # dkappa/da = J b / nn - 2 c a / nn^2, J = [[0, 1], [-1, 0]]; dkappa/db = -J a / nn
            ka0 = (b1 - 2.0 * kappa * a0) * inv
            ka1 = (-b0 - 2.0 * kappa * a1) * inv
            kb0 = -a1 * inv
            kb1 = a0 * inv
            wt = wp * w[_L + j] * w[_EI + j]
            w[_W + j] = wt
            _gradient(w, 0, j, s0, t0, ka0, ka1, kb0, kb1, wt * kappa)
            _gradient(w, 1, j, c[1], t1, ka0, ka1, kb0, kb1, wt * kappa)
            _gradient(w, 2, j, s2, t2, ka0, ka1, kb0, kb1, wt * kappa)
            _gradient(w, 3, j, c[3], t3, ka0, ka1, kb0, kb1, wt * kappa)
            # kappa wt times the second derivatives of kappa(a, b) (d2kappa/db2 = 0):
            # d2kappa/da2 and d2kappa/(da_c db_d) = J_cd / nn - 2 a_c (a^T J)_d / nn^2
            # (also without the tangent: a branch here stops the loop from vectorizing, 2x slower)
            wk = wt * kappa
            inv2 = inv * inv
            w[_H + j] = wk * (-4.0 * b1 * a0 * inv2 - 2.0 * kappa * inv + 8.0 * kappa * a0 * a0 * inv2)
            w[_H + C + j] = wk * (-2.0 * (b1 * a1 - a0 * b0) * inv2 + 8.0 * kappa * a0 * a1 * inv2)
            w[_H + 2 * C + j] = wk * (4.0 * b0 * a1 * inv2 - 2.0 * kappa * inv + 8.0 * kappa * a1 * a1 * inv2)
            w[_H + 3 * C + j] = wk * 2.0 * a0 * a1 * inv2
            w[_H + 4 * C + j] = wk * (inv - 2.0 * a0 * a0 * inv2)
            w[_H + 5 * C + j] = wk * (-inv + 2.0 * a1 * a1 * inv2)
        if with_tangent:
            _add_outer(G, W, K, nb)
            for n in range(4):
                for m in range(n, 4):
                    # s0_n s0_m carries 1/L^e, s0_n s1_m and s1_n s0_m 1/L^(e + 1)
                    e = (n + 1) % 2 + (m + 1) % 2
                    cc, cd, dc = c[n] * c[m], c[n] * d[m], d[n] * c[m]
                    Le, Le1 = P[e], P[e + 1]
                    k00, k01 = K[UPPER[2 * n, 2 * m]], K[UPPER[2 * n, 2 * m + 1]]
                    k10, k11 = K[UPPER[2 * n + 1, 2 * m]], K[UPPER[2 * n + 1, 2 * m + 1]]
                    h0, h1, h2, h3, h4, h5 = H[0], H[1], H[2], H[3], H[4], H[5]
                    for j in range(nb):
                        p11, p12, p21 = cc * Le[j], cd * Le1[j], dc * Le1[j]
                        k00[j] += p11 * h0[j] + (p12 + p21) * h3[j]
                        k11[j] += p11 * h2[j] - (p12 + p21) * h3[j]
                        k01[j] += p11 * h1[j] + p12 * h4[j] + p21 * h5[j]
                    if m != n:  # (2n + 1, 2n) is the same entry as (2n, 2n + 1)
                        for j in range(nb):
                            k10[j] += cc * Le[j] * h1[j] + cd * Le1[j] * h5[j] + dc * Le1[j] * h4[j]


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

    M_e = rhoA L (D m D) (x) I2 with D = diag(1, L, 1, L) and m = int S_i S_j dxi (mass_matrix).
    """
    C = CHUNK
    for n in range(4):
        for c in range(2):
            for j in range(nb):
                L = w[_L + j]
                v = 0.0
                for m in range(4):
                    v += MASS[n, m] * (L if m % 2 else 1.0) * w[_A + (2 * m + c) * C + j]
                w[_F + (2 * n + c) * C + j] += w[_RA + j] * L * (L if n % 2 else 1.0) * v


@njit(cache=True, error_model="numpy")
def element_energies(nb, w, ax_xi, ax_w, bd_xi, bd_w):
    """Sums over elements 0 .. nb - 1 of w of the kinetic energy 1/2 v^T M_e v (velocities in
    rows A) and the strain energy 1/2 int (EA eps^2 + EI kappa^2) ds (coordinates in rows E)."""
    C = CHUNK
    strain = 0.0
    for p in range(ax_xi.shape[0]):
        c, d = coefficients(ax_xi[p])
        for j in range(nb):
            a0, a1, _, _ = _r_derivatives_at(w, j, c, d, 1.0 / w[_L + j])
            eps = 0.5 * (a0 * a0 + a1 * a1 - 1.0)
            strain += 0.5 * ax_w[p] * w[_L + j] * w[_EA + j] * eps * eps
    for p in range(bd_xi.shape[0]):
        c, d = coefficients(bd_xi[p])
        for j in range(nb):
            a0, a1, b0, b1 = _r_derivatives_at(w, j, c, d, 1.0 / w[_L + j])
            kappa = (a0 * b1 - a1 * b0) / (a0 * a0 + a1 * a1)
            strain += 0.5 * bd_w[p] * w[_L + j] * w[_EI + j] * kappa * kappa
    kinetic = 0.0
    for n in range(4):
        for m in range(4):
            for j in range(nb):
                L = w[_L + j]
                scale = 0.5 * w[_RA + j] * L * MASS[n, m] * (L if n % 2 else 1.0) * (L if m % 2 else 1.0)
                vv = (
                    w[_A + 2 * n * C + j] * w[_A + 2 * m * C + j]
                    + w[_A + (2 * n + 1) * C + j] * w[_A + (2 * m + 1) * C + j]
                )
                kinetic += scale * vv
    return kinetic, strain


class CableParameters(NamedTuple):
    """What the cable kernels need per element (arrays over the group's elements) and the rules."""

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


@batch_forces.register(CableParameters)
def _batch_forces(parameters, start, nb, w, K, with_tangent, with_inertia):
    """Elastic (and inertia) forces and tangents of elements start .. start + nb - 1 (elements.base)."""
    p = parameters
    _load_parameters(p, start, nb, w)
    elastic_forces(nb, w, K, p.axial_points, p.axial_weights, p.bending_points, p.bending_weights, with_tangent)
    if with_inertia:
        inertia_forces(nb, w)


@batch_energies.register(CableParameters)
def _batch_energies(parameters, start, nb, w):
    """Kinetic and strain energy of elements start .. start + nb - 1 (elements.base)."""
    p = parameters
    _load_parameters(p, start, nb, w)
    return element_energies(nb, w, p.axial_points, p.axial_weights, p.bending_points, p.bending_weights)


def parameters(lengths, properties: dict, integration_name: str) -> CableParameters:
    """The kernels' parameters of elements with these lengths and member properties."""
    return cable_parameters(CableParameters, lengths, properties, integration_name)


def cable_parameters(cls, lengths, properties: dict, integration_name: str):
    """The parameters of class cls (the planar cable's, or the cable in space's: the same fields)."""
    ig = integration(integration_name)
    return cls(
        np.ascontiguousarray(lengths, dtype=float),
        np.ascontiguousarray(properties["EA"], dtype=float),
        np.ascontiguousarray(properties["EI"], dtype=float),
        np.ascontiguousarray(properties["rho_A"], dtype=float),
        ig.axial.points,
        ig.axial.weights,
        ig.bending.points,
        ig.bending.weights,
    )


def mass_matrices(parameters: CableParameters) -> np.ndarray:
    """Consistent mass matrices (n, 8, 8) of the elements, integrated exactly (hermite.mass_matrices)."""
    return hermite.mass_matrices(parameters.L, parameters.rho_A, 2)


def load_vectors(parameters: CableParameters, force_per_length) -> np.ndarray:
    """Generalized forces (n, 8) of constant forces per undeformed length w (n, 2) (hermite.load_vectors)."""
    return hermite.load_vectors(parameters.L, force_per_length, 2)


def section_values(e, L, xi) -> SectionSample:
    """Strain, curvature, position and unit axis tangent at xi (p,) of elements of lengths L (p,)
    with coordinates e (..., p, 8): one state or many (leading axes)."""
    e = np.asarray(e, dtype=float)
    S, dS, ddS = basis(xi, L)
    nodal = e.reshape(e.shape[:-1] + (4, 2))
    r, a, b = (np.einsum("pn,...pnc->...pc", f, nodal) for f in (S, dS, ddS))
    n = a[..., 0] ** 2 + a[..., 1] ** 2
    return SectionSample(
        strain=0.5 * (n - 1.0),
        curvature=(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]) / n,
        position=r,
        tangent=a / np.sqrt(n)[..., None],
    )


def section_moment(curvature, properties) -> np.ndarray:
    """The bending moment EI kappa at points of curvature kappa (..., p), EI (p,) of each point."""
    return properties["EI"] * curvature


def sample_points(integration_name: str) -> np.ndarray:
    """Points of an element (xi in [0, 1]) where its axial strain is the one the axial rule sees:
    the element ends and the axial rule's points."""
    return np.unique(np.concatenate([[0.0, 1.0], integration(integration_name).axial.points]))


CABLE2D = ElementType(
    name="cable2d",
    node_type=POINT_SLOPE_2D,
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
_COORDINATES = CABLE2D.coordinates  # a compile-time constant of the kernels


@coordinates.register(CableParameters)
def _coordinates(parameters):
    return _COORDINATES
