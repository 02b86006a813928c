"""Constraint kinds: nonlinear constraints C(q) = 0 between reduced coordinates, with multipliers.

A constraint kind is a NamedTuple of arrays (one row per constraint) and a compiled kernel
registered for `constraint_terms`, which adds a kind's share of the residual and of Newton's
matrix: ``scale C_q^T lam`` to the coordinate rows, ``scale C`` to the constraint rows, and with
the tangent ``scale C_q`` (both triangles) and ``scale lam C_qq``. `scale` makes the constraint
rows as large as the coordinate rows they couple (ancf.solvers.newton).
"""

from typing import NamedTuple

import numpy as np

from ancf.dispatch import generic


@generic
def constraint_terms(constraints, q, lam, scale, R, data, with_tangent):
    """Add the constraints' share of the residual R (coordinates, then multipliers) and, with_tangent,
    of Newton's matrix data."""


class SlopeAngle(NamedTuple):
    """Constraints ``r'_k x (A(theta) r'_j) = 0``: the angle from slope j to slope k stays theta.

    A planar kind: each slope has two components, a linear function of (at most) two reduced
    coordinates, ``r' = T[i, side] @ q[dofs]`` (side 0: j, 1: k; dofs[i, 2 side: 2 side + 2], -1
    for none); a constraint couples the four.
    """

    index: np.ndarray  # (m,) place of each constraint's multiplier in lam
    dofs: np.ndarray  # (m, 4)
    T: np.ndarray  # (m, 2, 2, 2)
    cos_theta: np.ndarray
    sin_theta: np.ndarray
    jac_pos: np.ndarray  # (m, 2, 4): where C_q goes in Newton's matrix, row lam_i and column lam_i; -1 nowhere
    hess_pos: np.ndarray  # (m, 4, 4): where lam_i C_qq goes


def slope_angle(index, dofs, T, theta) -> SlopeAngle:
    """SlopeAngle constraints with no matrix positions yet (with_positions gives them)."""
    m = len(index)
    return SlopeAngle(
        np.asarray(index, dtype=np.int64).reshape(m),
        np.asarray(dofs, dtype=np.int64).reshape(m, 4),
        np.asarray(T, dtype=float).reshape(m, 2, 2, 2),
        np.cos(np.asarray(theta, dtype=float).reshape(m)),
        np.sin(np.asarray(theta, dtype=float).reshape(m)),
        -np.ones((m, 2, 4), dtype=np.int64),
        -np.ones((m, 4, 4), dtype=np.int64),
    )


def clique(c: SlopeAngle, n: int) -> np.ndarray:
    """(m, 5): each constraint's multiplier (unknown n + index) with the coordinates it couples: its
    rows and columns of Newton's matrix (C_q, and C_qq between the coordinates)."""
    return np.concatenate([(n + c.index)[:, None], c.dofs], axis=1)


def entries(c: SlopeAngle, n: int):
    """The (rows, columns) of Newton's matrix that the constraints touch: C_q in the multiplier rows
    and in their columns, each (m, 4), and C_qq in the coordinate block, (m, 4, 4); -1 for none."""
    m = len(c.index)
    rows = np.broadcast_to((n + c.index)[:, None], c.dofs.shape)
    jac = ((rows, c.dofs), (c.dofs, rows))
    hess = (np.broadcast_to(c.dofs[:, :, None], (m, 4, 4)), np.broadcast_to(c.dofs[:, None, :], (m, 4, 4)))
    return jac, hess


def slopes(c: SlopeAngle, q: np.ndarray) -> np.ndarray:
    """The slopes (m, 2 sides, 2) at reduced coordinates q."""
    values = np.where(c.dofs >= 0, q[np.maximum(c.dofs, 0)], 0.0).reshape(-1, 2, 2)
    return np.einsum("isab,isb->isa", c.T, values)


def values(c: SlopeAngle, q: np.ndarray) -> np.ndarray:
    """C(q), unscaled, of every constraint."""
    r = slopes(c, q)
    rj, rk = r[:, 0], r[:, 1]
    w0 = c.cos_theta * rj[:, 0] - c.sin_theta * rj[:, 1]
    w1 = c.sin_theta * rj[:, 0] + c.cos_theta * rj[:, 1]
    return rk[:, 0] * w1 - rk[:, 1] * w0


@constraint_terms.register(SlopeAngle)
def _slope_angle_terms(constraints, q, lam, scale, R, data, with_tangent):
    """The slope-angle constraints' terms (constraint_terms)."""
    c = constraints
    n = q.shape[0]
    g = np.empty(4)
    for i in range(c.index.shape[0]):
        rj0 = rj1 = rk0 = rk1 = 0.0
        for a in range(2):
            dj, dk = c.dofs[i, a], c.dofs[i, 2 + a]
            if dj >= 0:
                rj0 += c.T[i, 0, 0, a] * q[dj]
                rj1 += c.T[i, 0, 1, a] * q[dj]
            if dk >= 0:
                rk0 += c.T[i, 1, 0, a] * q[dk]
                rk1 += c.T[i, 1, 1, a] * q[dk]
        cs, sn = c.cos_theta[i], c.sin_theta[i]
        w0 = cs * rj0 - sn * rj1  # w = A r'_j
        w1 = sn * rj0 + cs * rj1
        li = lam[c.index[i]]
        R[n + c.index[i]] += scale * (rk0 * w1 - rk1 * w0)
        # dC/dr'_k = J w = (w1, -w0); dC/dr'_j = -A^T J r'_k with J r'_k = (rk1, -rk0)
        gk0, gk1 = w1, -w0
        gj0 = -(cs * rk1 - sn * rk0)
        gj1 = -(-sn * rk1 - cs * rk0)
        for a in range(2):
            g[a] = c.T[i, 0, 0, a] * gj0 + c.T[i, 0, 1, a] * gj1
            g[2 + a] = c.T[i, 1, 0, a] * gk0 + c.T[i, 1, 1, a] * gk1
        for a in range(4):
            if c.dofs[i, a] >= 0:
                R[c.dofs[i, a]] += scale * li * g[a]
        if with_tangent:
            for a in range(4):
                for side in range(2):
                    p = c.jac_pos[i, side, a]
                    if p >= 0:
                        data[p] += scale * g[a]
            # d2C/(dr'_k dr'_j) = J A = [[sn, cs], [-cs, sn]]; in reduced slots T_k^T J A T_j
            for a in range(2):
                for b in range(2):
                    v = 0.0
                    for x in range(2):
                        tk = c.T[i, 1, x, a]
                        if x == 0:
                            v += tk * (sn * c.T[i, 0, 0, b] + cs * c.T[i, 0, 1, b])
                        else:
                            v += tk * (-cs * c.T[i, 0, 0, b] + sn * c.T[i, 0, 1, b])
                    v *= scale * li
                    for p in (c.hess_pos[i, 2 + a, b], c.hess_pos[i, b, 2 + a]):
                        if p >= 0:
                            data[p] += v
