"""Drives in space: a node's position, and the direction of its slope, follow prescribed functions of time.

Every row is ``C = w(t) . b - c(t)`` on a block b (the node's position or its slope), linear in q:

- a position row: w = e_x, e_y or e_z, c = x0 + g(t) (x0 the reference coordinate);
- a direction row: w(t) = R(a, g(t)) w0 and c = 0, with w0 one of two unit vectors normal to the
  slope at the reference and R(a, phi) the rotation by phi about the drive's axis a. The two rows
  keep the slope along R(a, g(t)) d0, its length free (a cable has no twist to drive).

Their time derivatives are exact: C_t = w' . b - c' with w' = g' a x w, and the acceleration term
of C_q a = gamma is gamma = -w'' . b - 2 w' . b' + c'' with w'' = g'' a x w + g'^2 a x (a x w).
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.constraints import add_row, constraint_terms, constraint_work
from ancf.constraints.drive import motion_values, row_motions
from ancf.geometry import rotation_about
from ancf.mapping import block_values
from ancf.time_functions import TimeFunction, TimeFunctions, evaluate_function

POSITION, DIRECTION = 0, 1  # what a row prescribes


@dataclass(frozen=True)
class SpaceDriveRow:
    """One row ``w(t) . block - c(t)`` (see the module): `kind` POSITION or DIRECTION, w0 the row's
    vector at the reference, `axis` the rotation axis of a direction row, `reference` c's value at
    the reference (x0; 0 for a direction), `motion` g (None: held); `label` says where."""

    kind: int
    block: int
    w0: tuple[float, float, float]
    axis: tuple[float, float, float]
    reference: float
    motion: TimeFunction | None
    label: str


class SpaceDrive(NamedTuple):
    """Drive rows in space (see the module); a row's block is ``T @ q[dofs] + offset``."""

    index: np.ndarray  # (m,)
    kind: np.ndarray  # (m,) POSITION or DIRECTION
    dofs: np.ndarray  # (m, 3)
    T: np.ndarray  # (m, 3, 3)
    offset: np.ndarray  # (m, 3)
    w0: np.ndarray  # (m, 3)
    axis: np.ndarray  # (m, 3) unit, zero for a position row
    reference: np.ndarray  # (m,)
    function: np.ndarray  # (m,) its motion: a row of functions, -1 none
    functions: TimeFunctions
    jac_pos: np.ndarray  # (m, 2, 3)
    hess_pos: np.ndarray  # (m, 0, 0): linear in q

    @classmethod
    def from_rows(cls, rows: list[SpaceDriveRow], cmap, first: int) -> "SpaceDrive":
        m = len(rows)
        function, functions = row_motions(rows)
        return cls(
            first + np.arange(m, dtype=np.int64),
            np.array([r.kind for r in rows], dtype=np.int64).reshape(m),
            np.array([cmap.dofs[r.block][:3] for r in rows], dtype=np.int64).reshape(m, 3),
            np.array([cmap.T[r.block][:3, :3] for r in rows], dtype=float).reshape(m, 3, 3),
            np.array([cmap.offset[r.block][:3] for r in rows], dtype=float).reshape(m, 3),
            np.array([r.w0 for r in rows], dtype=float).reshape(m, 3),
            np.array([r.axis for r in rows], dtype=float).reshape(m, 3),
            np.array([r.reference for r in rows], dtype=float).reshape(m),
            function,
            functions,
            -np.ones((m, 2, 3), dtype=np.int64),
            -np.ones((m, 0, 0), dtype=np.int64),
        )

    def motion(self, t: float) -> np.ndarray:
        """(m, 3) g, g', g'' of every row at t (zeros where a row holds its value)."""
        return motion_values(self, t)

    def vectors(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """w, w' and w'' (each (m, 3)) of every row at t."""
        g = self.motion(t)
        turning = np.where(self.kind == DIRECTION, 1.0, 0.0)[:, None]
        turned = zip(self.axis, g[:, 0], self.w0, self.kind)
        w = np.array([rotation_about(a, x) @ w0 if k == DIRECTION else w0 for a, x, w0, k in turned]).reshape(-1, 3)
        aw = np.cross(self.axis, w)
        w1 = turning * g[:, 1:2] * aw
        w2 = turning * (g[:, 2:3] * aw + g[:, 1:2] ** 2 * np.cross(self.axis, aw))
        return w, w1, w2

    def blocks(self, x: np.ndarray, rates: bool = False) -> np.ndarray:
        """(..., m, 3) each row's block at reduced values x (rates: no offset)."""
        return block_values(self.dofs, self.T, self.offset, x, rates)

    def values(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """C(q, t) of every row."""
        return np.array([_row(self, i, q, float(t))[0] for i in range(len(self.index))])

    def time_rates(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """C_t(q, t) of every row."""
        return np.array([_row(self, i, q, float(t))[2] for i in range(len(self.index))])

    def accelerations(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """gamma = -w'' . b - 2 w' . b' + c'' of every row (c'' = g'' for a position row)."""
        g = self.motion(t)
        _, w1, w2 = self.vectors(t)
        b, b1 = self.blocks(q), self.blocks(v, rates=True)
        position = np.where(self.kind == POSITION, g[:, 2], 0.0)
        return -np.einsum("ia,ia->i", w2, b) - 2.0 * np.einsum("ia,ia->i", w1, b1) + position

    def reactions(self, q: np.ndarray, lam: np.ndarray, t=0.0) -> np.ndarray:
        """(k, m, 3) what each row applies to the structure at states q (k, n) with multipliers lam
        (k, all) at the times t: a position row the force -lam w [N]; a direction row the moment
        -lam r' x w [N m] (the moment whose generalized force on the slope, M x r' / |r'|^2, is -lam w)."""
        q, lam = np.atleast_2d(q), np.atleast_2d(lam)[:, self.index]
        times = np.broadcast_to(np.asarray(t, dtype=float), (q.shape[0],))
        out = np.zeros((q.shape[0], len(self.index), 3))
        for s, (state, time) in enumerate(zip(q, times)):
            w = self.vectors(float(time))[0]
            moment = -lam[s][:, None] * np.cross(self.blocks(state), w)
            out[s] = np.where((self.kind == DIRECTION)[:, None], moment, -lam[s][:, None] * w)
        return out


SpaceDriveRow.constraint_kind = SpaceDrive  # the kind whose arrays these rows become


@njit(cache=True)
def _row(c, i, q, t):
    """Row i at q, t: C, its gradient (3,) on the row's three coordinates, and C_t."""
    phi = rate = 0.0
    if c.function[i] >= 0:
        phi, rate, _ = evaluate_function(c.functions, c.function[i], t)
    w = c.w0[i].copy()
    a = c.axis[i]
    if c.kind[i] == DIRECTION and phi != 0.0:  # Rodrigues: w cos + (a x w) sin + a (a . w)(1 - cos)
        cs, sn = np.cos(phi), np.sin(phi)
        aw = np.cross(a, w)
        dot = a[0] * w[0] + a[1] * w[1] + a[2] * w[2]
        w = w * cs + aw * sn + a * dot * (1.0 - cs)
    b = c.offset[i].copy()
    for k in range(3):
        d = c.dofs[i, k]
        if d >= 0:
            for x in range(3):
                b[x] += c.T[i, x, k] * q[d]
    G = np.zeros(3)
    for k in range(3):
        G[k] = c.T[i, 0, k] * w[0] + c.T[i, 1, k] * w[1] + c.T[i, 2, k] * w[2]
    C = w[0] * b[0] + w[1] * b[1] + w[2] * b[2]
    if c.kind[i] == POSITION:
        return C - c.reference[i] - phi, G, -rate
    aw = np.cross(a, w)
    return C, G, rate * (aw[0] * b[0] + aw[1] * b[1] + aw[2] * b[2])


@constraint_work.register(SpaceDrive)
def _drive_work(constraints, q0, q1, t0, t1, lam0, lam1):
    """The drive's work over a step (constraint_work)."""
    middle = 0.5 * (q0 + q1)
    work = 0.0
    for i in range(constraints.index.shape[0]):
        j = constraints.index[i]
        change = _row(constraints, i, middle, t1)[0] - _row(constraints, i, middle, t0)[0]
        work += 0.5 * (lam0[j] + lam1[j]) * change
    return work


@constraint_terms.register(SpaceDrive)
def _drive_terms(constraints, q, t, lam, scale, R, data, with_tangent):
    """The drive rows' terms (constraint_terms); linear in q, so no C_qq."""
    c = constraints
    for i in range(c.index.shape[0]):
        C, G, _ = _row(c, i, q, t)
        add_row(c, i, C, G, lam, scale, R, data, with_tangent)
