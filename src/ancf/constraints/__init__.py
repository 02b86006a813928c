"""Constraint kinds: constraints C(q, t) = 0 on reduced coordinates, with multipliers, behind one protocol.

A kind is a NamedTuple class of arrays with one row per constraint. Every kind has the fields

- ``index`` (m,): the place of each row's multiplier in lam;
- ``dofs`` (m, w): the reduced coordinates a row couples (-1: none);
- ``jac_pos`` (m, 2, w): where C_q goes in Newton's matrix, in row lam_i and in column lam_i (-1: nowhere);
- ``hess_pos`` (m, w, w): where lam_i C_qq goes ((m, 0, 0) for a kind linear in q);

compiled kernels registered for `constraint_terms` and `constraint_work` below, and the methods

- ``from_rows(rows, cmap, first)`` (a class method): the kind's arrays from the rows that joints,
  supports and drives describe (each row a small dataclass of the kind's module, whose class attribute
  ``constraint_kind`` names the kind), multipliers from `first`;
- ``values(q, t)``: C(q, t), unscaled; ``time_rates(q, t)``: C_t;
- ``accelerations(q, v, t)``: gamma, the right-hand side of C_q a = gamma, or None where the system
  is to differentiate C_q v along v itself;
- ``reactions(q, lam, t)``: (k, m) what each row applies to the structure in the user's terms (a
  force component [N] or a moment [N m]) at k states at the times t (a number or (k,)); (k, m, 3),
  vectors, for the drives in space.

`scale` makes the constraint rows as large as the coordinate rows they couple (ancf.solvers.newton).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.dispatch import generic


@generic
def constraint_terms(constraints, q, t, lam, scale, R, data, with_tangent):
    """Add the constraints' share at time t of the residual R (coordinates, then multipliers):
    ``scale C_q^T lam`` to the coordinate rows and ``scale C`` to the constraint rows; with_tangent,
    ``scale C_q`` (both triangles) and ``scale lam C_qq`` to Newton's matrix data."""


@generic
def constraint_work(constraints, q0, q1, t0, t1, lam0, lam1):
    """The work of the constraints' reactions over a step from (t0, q0, lam0) to (t1, q1, lam1): the
    integral of lam C_t, as the mean multipliers times the change of C(q_mid, t) from t0 to t1 (exact
    for the increment of the motion, so a ramp's corner inside the step costs no accuracy)."""


def fixed_time_rates(kind, q: np.ndarray, t: float = 0.0) -> np.ndarray:
    """C_t of a kind whose rows do not move in time (the joints'): zeros (the kind's time_rates)."""
    return np.zeros(kind.index.shape[0])


def differenced_accelerations(kind, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> None:
    """None: the system is to differentiate C_q v along v itself (the kind's accelerations)."""
    return None


def multipliers(kind, q: np.ndarray, lam: np.ndarray, t=0.0) -> np.ndarray:
    """(k, m) each row's multiplier, for a kind whose rows have no reaction in simpler terms (its reactions)."""
    return np.atleast_2d(lam)[:, kind.index]


def no_work(constraints, q0, q1, t0, t1, lam0, lam1):
    """The constraint_work kernel of a kind fixed in time: its reactions do no work."""
    return 0.0


def clique(kind, n: int) -> np.ndarray:
    """(m, 1 + w): each row's multiplier (unknown n + index) with the coordinates it couples: its
    rows and columns of Newton's matrix (C_q, and C_qq between the coordinates)."""
    return np.concatenate([(n + kind.index)[:, None], kind.dofs], axis=1)


def with_positions(kind, positions, n: int):
    """The kind with the positions of its entries in a storage of Newton's matrix, where
    positions(rows, cols) gives the index of each entry (-1: not stored)."""
    rows = np.broadcast_to((n + kind.index)[:, None], kind.dofs.shape)
    jac_pos = np.stack([positions(rows, kind.dofs), positions(kind.dofs, rows)], axis=1)
    hess_pos = kind.hess_pos
    if hess_pos.shape[1]:
        m, w = kind.dofs.shape
        hess_pos = positions(
            np.broadcast_to(kind.dofs[:, :, None], (m, w, w)), np.broadcast_to(kind.dofs[:, None, :], (m, w, w))
        )
    return kind._replace(jac_pos=jac_pos, hess_pos=hess_pos)


@njit(cache=True, inline="always")
def add_row(c, i, C, G, lam, scale, R, data, with_tangent):
    """Row i of kind c, of value C and gradient G on its coordinates c.dofs[i]: scale C into its
    constraint row of R, scale lam_i G into the coordinate rows and, with_tangent, scale G into
    both triangles of Newton's matrix (c.jac_pos), as constraint_terms asks."""
    n = R.shape[0] - lam.shape[0]
    li = lam[c.index[i]]
    R[n + c.index[i]] += scale * C
    for k in range(G.shape[0]):
        d = c.dofs[i, k]
        if d >= 0:
            R[d] += scale * li * G[k]
            if with_tangent:
                for side in range(2):
                    p = c.jac_pos[i, side, k]
                    if p >= 0:
                        data[p] += scale * G[k]


class NoConstraints(NamedTuple):
    """The kind that compiled code sees for a structure without constraints (its loops over the kinds
    need one): no rows, and kernels that do nothing, so that no real kind is compiled for it."""

    index: np.ndarray
    dofs: np.ndarray
    jac_pos: np.ndarray
    hess_pos: np.ndarray

    @classmethod
    def none(cls) -> "NoConstraints":
        rows = np.zeros(0, dtype=np.int64)
        return cls(rows, rows.reshape(0, 0), rows.reshape(0, 2, 0), rows.reshape(0, 0, 0))


def _no_terms(constraints, q, t, lam, scale, R, data, with_tangent):
    """No rows, no terms (constraint_terms)."""


constraint_terms.register(NoConstraints)(_no_terms)
constraint_work.register(NoConstraints)(no_work)
