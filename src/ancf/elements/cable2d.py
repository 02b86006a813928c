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


# Packed upper triangle of a symmetric 8 x 8 element matrix: entry (i, j), i <= j, at UPPER[i, j]
# (and UPPER[j, i]) of a 36-vector.
UPPER = np.zeros((8, 8), dtype=np.int64)
for _i in range(8):
    for _j in range(_i, 8):
        UPPER[_i, _j] = UPPER[_j, _i] = _i * 8 - _i * (_i - 1) // 2 + (_j - _i)
PACKED = 36
UPPER_PAIRS = np.array([(i, j) for i in range(8) for j in range(i, 8)], dtype=np.int64)  # packed index -> (i, j)


@njit(cache=True, inline="always")
def _coefficients(xi):
    """dS_n/ds and d2S_n/ds2 at xi without their powers of 1/L: c (4,), d (4,) as tuples.

    dS_n/ds = c_n / L^(1 - n % 2) and d2S_n/ds2 = d_n / L^(2 - n % 2) (Hermite functions of
    _derivatives_into).
    """
    c0, c1, c3 = 6.0 * xi * xi - 6.0 * xi, 1.0 - 4.0 * xi + 3.0 * xi * xi, 3.0 * xi * xi - 2.0 * xi
    d0, d1, d3 = 12.0 * xi - 6.0, 6.0 * xi - 4.0, 6.0 * xi - 2.0
    return (c0, c1, -c0, c3), (d0, d1, -d0, d3)


@njit(cache=True, error_model="numpy")
def elastic_forces(nb, E, L, EA, EI, ax_xi, ax_w, bd_xi, bd_w, F, K, with_tangent, work):
    """Elastic forces dU/de of elements 0 .. nb - 1 into F (8, :) and, if with_tangent, the packed
    upper triangles (UPPER) of their tangents d2U/de2 into K (36, :).

    Column j of E (8, :) holds the coordinates of element j, L[j], EA[j], EI[j] its properties.
    Every loop over elements is innermost, so that the compiler runs it on several elements at
    once (SIMD); the arrays should be C-contiguous for that. work is a (20, :) array; nothing is
    allocated.
    """
    G = work[0:8]  # gradient of eps or kappa at the quadrature point, per element
    W = work[8]  # quadrature weight times EA L or EI L
    H = work[9:16]  # eps W (axial); kappa W times the second derivatives of kappa (bending)
    P = work[16:20]  # 1, 1/L, 1/L^2, 1/L^3
    for j in range(nb):
        P[0, j] = 1.0
        P[1, j] = 1.0 / L[j]
        P[2, j] = P[1, j] * P[1, j]
        P[3, j] = P[2, j] * P[1, j]
    F[:, :nb] = 0.0
    if with_tangent:
        K[:, :nb] = 0.0

    # axial term: eps = (a.a - 1)/2 with a = r' = sum_n s0_n e_n, deps/de_(2n+c) = s0_n a_c
    for p in range(ax_xi.shape[0]):
        c, _ = _coefficients(ax_xi[p])
        for j in range(nb):
            s0, s2 = c[0] * P[1, j], c[2] * P[1, j]
            a0 = s0 * E[0, j] + c[1] * E[2, j] + s2 * E[4, j] + c[3] * E[6, j]
            a1 = s0 * E[1, j] + c[1] * E[3, j] + s2 * E[5, j] + c[3] * E[7, j]
            eps = 0.5 * (a0 * a0 + a1 * a1 - 1.0)
            w = ax_w[p] * L[j] * EA[j]
            G[0, j], G[1, j], G[2, j], G[3, j] = s0 * a0, s0 * a1, c[1] * a0, c[1] * a1
            G[4, j], G[5, j], G[6, j], G[7, j] = s2 * a0, s2 * a1, c[3] * a0, c[3] * a1
            W[j] = w
            H[0, j] = w * eps
            for i in range(8):
                F[i, j] += w * eps * G[i, j]
        if with_tangent:
            _add_outer(K, G, W, nb)
            # eps times d2eps/de2 = s0 s0^T (x) I2
            for n in range(4):
                for m in range(n, 4):
                    un, um = UPPER[2 * n, 2 * m], UPPER[2 * n + 1, 2 * m + 1]
                    cc = c[n] * c[m]
                    Lp = P[(n + 1) % 2 + (m + 1) % 2]
                    for j in range(nb):
                        v = H[0, j] * cc * Lp[j]
                        K[un, j] += v
                        K[um, j] += v

    # bending term: kappa = c / nn with c = a x b (a = r', b = r'' = sum_n s1_n e_n), nn = a.a
    for p in range(bd_xi.shape[0]):
        c, d = _coefficients(bd_xi[p])
        for j in range(nb):
            s0, s2 = c[0] * P[1, j], c[2] * P[1, j]
            t0, t1, t2, t3 = d[0] * P[2, j], d[1] * P[1, j], d[2] * P[2, j], d[3] * P[1, j]
            a0 = s0 * E[0, j] + c[1] * E[2, j] + s2 * E[4, j] + c[3] * E[6, j]
            a1 = s0 * E[1, j] + c[1] * E[3, j] + s2 * E[5, j] + c[3] * E[7, j]
            b0 = t0 * E[0, j] + t1 * E[2, j] + t2 * E[4, j] + t3 * E[6, j]
            b1 = t0 * E[1, j] + t1 * E[3, j] + t2 * E[5, j] + t3 * E[7, j]
            inv = 1.0 / (a0 * a0 + a1 * a1)
            kappa = (a0 * b1 - a1 * b0) * inv
            # dkappa/da = J b / nn - 2 c a / nn^2, J = [[0, 1], [-1, 0]]; dkappa/db = -J a / nn
            ka0 = (b1 - 2.0 * kappa * a0) * inv
            ka1 = (-b0 - 2.0 * kappa * a1) * inv
            kb0 = -a1 * inv
            kb1 = a0 * inv
            w = bd_w[p] * L[j] * EI[j]
            G[0, j], G[1, j] = s0 * ka0 + t0 * kb0, s0 * ka1 + t0 * kb1
            G[2, j], G[3, j] = c[1] * ka0 + t1 * kb0, c[1] * ka1 + t1 * kb1
            G[4, j], G[5, j] = s2 * ka0 + t2 * kb0, s2 * ka1 + t2 * kb1
            G[6, j], G[7, j] = c[3] * ka0 + t3 * kb0, c[3] * ka1 + t3 * kb1
            W[j] = w
            for i in range(8):
                F[i, j] += w * kappa * G[i, j]
            if with_tangent:
                # kappa w times the second derivatives of kappa(a, b) (d2kappa/db2 = 0):
                # d2kappa/da2 and d2kappa/(da_c db_d) = J_cd / nn - 2 a_c (a^T J)_d / nn^2
                wk = w * kappa
                inv2 = inv * inv
                H[0, j] = wk * (-4.0 * b1 * a0 * inv2 - 2.0 * kappa * inv + 8.0 * kappa * a0 * a0 * inv2)
                H[1, j] = wk * (-2.0 * (b1 * a1 - a0 * b0) * inv2 + 8.0 * kappa * a0 * a1 * inv2)
                H[2, j] = wk * (4.0 * b0 * a1 * inv2 - 2.0 * kappa * inv + 8.0 * kappa * a1 * a1 * inv2)
                H[3, j] = wk * 2.0 * a0 * a1 * inv2
                H[4, j] = wk * (inv - 2.0 * a0 * a0 * inv2)
                H[5, j] = wk * (-inv + 2.0 * a1 * a1 * inv2)
                H[6, j] = -H[3, j]
        if with_tangent:
            _add_outer(K, G, W, nb)
            for n in range(4):
                for m in range(n, 4):
                    # s0_n s0_m, s0_n s1_m and s1_n s0_m carry 1/L^e and 1/L^(e + 1)
                    e = (n + 1) % 2 + (m + 1) % 2
                    cc, cd, dc = c[n] * c[m], c[n] * d[m], d[n] * c[m]
                    Le, Le1 = P[e], P[e + 1]
                    u00, u01 = UPPER[2 * n, 2 * m], UPPER[2 * n, 2 * m + 1]
                    u10, u11 = UPPER[2 * n + 1, 2 * m], UPPER[2 * n + 1, 2 * m + 1]
                    for j in range(nb):
                        p11, p12, p21 = cc * Le[j], cd * Le1[j], dc * Le1[j]
                        K[u00, j] += p11 * H[0, j] + (p12 + p21) * H[3, j]
                        K[u11, j] += p11 * H[2, j] + (p12 + p21) * H[6, j]
                        K[u01, j] += p11 * H[1, j] + p12 * H[4, j] + p21 * H[5, j]
                        if m != n:  # (2n + 1, 2n) is the same entry as (2n, 2n + 1)
                            K[u10, j] += p11 * H[1, j] + p12 * H[5, j] + p21 * H[4, j]


@njit(cache=True, inline="always")
def _add_outer(K, G, W, nb):
    """K += W G G^T, element by element, on the packed upper triangle."""
    for u in range(PACKED):
        gi, gj = G[UPPER_PAIRS[u, 0]], G[UPPER_PAIRS[u, 1]]
        for j in range(nb):
            K[u, j] += W[j] * gi[j] * gj[j]


def element_force(e, L: float, EA: float, EI: float, integration: Integration, with_tangent: bool = True):
    """Elastic force (8,) and tangent (8, 8) (None without) of one element: elastic_forces for one."""
    F, K = np.empty((8, 1)), np.empty((PACKED, 1))
    ig = integration
    rules = ig.axial.points, ig.axial.weights, ig.bending.points, ig.bending.weights
    E = np.asarray(e, dtype=float).reshape(8, 1)
    elastic_forces(1, E, np.array([L]), np.array([EA]), np.array([EI]), *rules, F, K, with_tangent, np.empty((20, 1)))
    return F[:, 0], (K[UPPER, 0] if with_tangent else None)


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
