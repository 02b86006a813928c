"""Drives in the plane: a node's position and its slope's angle follow prescribed functions of time."""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.constraints import constraint_terms, constraint_work
from ancf.mapping import block_values, planar_block
from ancf.time_functions import TimeFunction, TimeFunctions, evaluate_function, time_functions

X, Y, ANGLE = range(3)  # what a drive row prescribes
ROW_NAMES = ("x", "y", "slope angle")


@dataclass(frozen=True)
class DriveRow:
    """One prescribed coordinate: x or y of a position block, or the angle of a slope block, is
    reference + motion(t) (motion None: held at the reference); `label` says where."""

    kind: int  # X, Y or ANGLE
    block: int
    reference: float
    motion: TimeFunction | None
    label: str


def row_motions(rows) -> tuple[np.ndarray, TimeFunctions]:
    """For drive rows with a `motion` each (a TimeFunction or None): each row's function (m,), -1
    for none, and the compiled functions."""
    functions: list[TimeFunction] = [r.motion for r in rows if r.motion is not None]
    index, k = [], 0
    for r in rows:
        index.append(-1 if r.motion is None else k)
        k += r.motion is not None
    return np.array(index, dtype=np.int64).reshape(len(rows)), time_functions(functions)


def motion_values(kind, t: float) -> np.ndarray:
    """(m, 3) g, g', g'' at t of every row of a drive kind (fields function, functions; zeros where a
    row holds its value)."""
    out = np.zeros((len(kind.index), 3))
    for i, f in enumerate(kind.function):
        if f >= 0:
            out[i] = evaluate_function(kind.functions, int(f), float(t))
    return out


class DriveConstraint(NamedTuple):
    """Prescribed motion of a node: C = r_x - (x0 + g(t)), r_y - (y0 + g(t)), or, for its slope's
    angle, C = r'_x sin(phi) - r'_y cos(phi) with phi = theta0 + g(t) (the slope points along phi).

    A row's block (the node's position or slope) is ``T @ q[dofs] + offset``; each row is linear in
    q, so C_qq = 0. g is row `function` of `functions` (-1: none, the value held).
    """

    index: np.ndarray  # (m,) place of each row's multiplier in lam
    kind: np.ndarray  # (m,) X, Y or ANGLE
    dofs: np.ndarray  # (m, 2)
    T: np.ndarray  # (m, 2, 2)
    offset: np.ndarray  # (m, 2)
    reference: np.ndarray  # (m,) x0, y0 or theta0
    function: np.ndarray  # (m,)
    functions: TimeFunctions
    jac_pos: np.ndarray  # (m, 2, 2)
    hess_pos: np.ndarray  # (m, 0, 0): linear in q

    @classmethod
    def from_rows(cls, rows: list[DriveRow], cmap, first: int) -> "DriveConstraint":
        """The drive rows, multipliers from `first`, with no matrix positions yet."""
        m = len(rows)
        function, functions = row_motions(rows)
        return cls(
            first + np.arange(m, dtype=np.int64),
            np.array([r.kind for r in rows], dtype=np.int64).reshape(m),
            np.array([cmap.dofs[r.block][:2] for r in rows], dtype=np.int64).reshape(m, 2),
            np.array([cmap.T[r.block][:2, :2] for r in rows], dtype=float).reshape(m, 2, 2),
            np.array([cmap.offset[r.block][:2] for r in rows], dtype=float).reshape(m, 2),
            np.array([r.reference for r in rows], dtype=float).reshape(m),
            function,
            functions,
            -np.ones((m, 2, 2), dtype=np.int64),
            -np.ones((m, 0, 0), dtype=np.int64),
        )

    def motion(self, t: float) -> np.ndarray:
        """(m, 3) g, g', g'' of every row at t (zeros where a row holds its value)."""
        return motion_values(self, t)

    def blocks(self, x: np.ndarray, rates: bool = False) -> np.ndarray:
        """(..., m, 2) each row's block (position or slope) at reduced values x (rates: no offset)."""
        return block_values(self.dofs, self.T, self.offset, x, rates)

    def values(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """C(q, t) of every row."""
        return np.array([_drive_row(self, i, q, float(t))[0] for i in range(len(self.index))])

    def time_rates(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """C_t(q, t) of every row (C_q v + C_t = 0 for velocities v that keep the rows)."""
        return np.array([_drive_row(self, i, q, float(t))[3] for i in range(len(self.index))])

    def accelerations(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """gamma of every row from the exact derivatives of the motion (an angle row's C = r'.n(phi)
        gives gamma = -2 phi' v'.e - phi'' r'.e + phi'^2 r'.n; a position row's, g'')."""
        g = self.motion(t)
        r, rdot = self.blocks(q), self.blocks(v, rates=True)
        phi = self.reference + g[:, 0]
        e, nrm = np.stack([np.cos(phi), np.sin(phi)], axis=1), np.stack([np.sin(phi), -np.cos(phi)], axis=1)
        re, rn, rdot_e = (np.einsum("ia,ia->i", a, b) for a, b in ((r, e), (r, nrm), (rdot, e)))
        angle_gamma = -2.0 * g[:, 1] * rdot_e - g[:, 2] * re + g[:, 1] ** 2 * rn
        return np.where(self.kind == ANGLE, angle_gamma, g[:, 2])

    def reactions(self, q: np.ndarray, lam: np.ndarray, t=0.0) -> np.ndarray:
        """(k, m) what each row applies to the structure at states q (k, n) with multipliers lam (k,
        all multipliers): -lam [N] of a position row, lam |r'| [N m] of an angle row (the moment
        whose virtual work M dtheta is that of -lam C_q dq, with C = r' . n(phi))."""
        q, lam = np.atleast_2d(q), np.atleast_2d(lam)[:, self.index]
        k, m = q.shape[0], self.index.shape[0]
        slope_length = np.array([np.hypot(*self.blocks(state).T) for state in q]).reshape(k, m)
        return np.where(self.kind == ANGLE, lam * slope_length, -lam)


@njit(cache=True)
def _drive_row(c, i, q, t):
    """Row i at q, t: C, its gradient (g0, g1) on the row's two coordinates, and C_t."""
    motion, rate = 0.0, 0.0
    if c.function[i] >= 0:
        motion, rate, _ = evaluate_function(c.functions, c.function[i], t)
    r0, r1 = planar_block(c.dofs[i], c.T[i], c.offset[i], q)
    if c.kind[i] == ANGLE:
        phi = c.reference[i] + motion
        sn, cs = np.sin(phi), np.cos(phi)
        return (
            r0 * sn - r1 * cs,
            c.T[i, 0, 0] * sn - c.T[i, 1, 0] * cs,
            c.T[i, 0, 1] * sn - c.T[i, 1, 1] * cs,
            rate * (r0 * cs + r1 * sn),
        )
    row = c.kind[i]
    value = r0 if row == X else r1
    return value - c.reference[i] - motion, c.T[i, row, 0], c.T[i, row, 1], -rate


DriveRow.constraint_kind = DriveConstraint  # the kind whose arrays these rows become


@constraint_work.register(DriveConstraint)
def _drive_work(constraints, q0, q1, t0, t1, lam0, lam1):
    """The drive's work over a step (constraint_work)."""
    middle = 0.5 * (q0 + q1)
    work = 0.0
    for i in range(constraints.index.shape[0]):
        j = constraints.index[i]
        change = _drive_row(constraints, i, middle, t1)[0] - _drive_row(constraints, i, middle, t0)[0]
        work += 0.5 * (lam0[j] + lam1[j]) * change
    return work


@constraint_terms.register(DriveConstraint)
def _drive_terms(constraints, q, t, lam, scale, R, data, with_tangent):
    """The drive rows' terms (constraint_terms); linear in q, so no C_qq."""
    c = constraints
    n = q.shape[0]
    for i in range(c.index.shape[0]):
        C, g0, g1, _ = _drive_row(c, i, q, t)
        li = lam[c.index[i]]
        R[n + c.index[i]] += scale * C
        for a in range(2):
            g = g0 if a == 0 else g1
            d = c.dofs[i, a]
            if d >= 0:
                R[d] += scale * li * g
                if with_tangent:
                    for side in range(2):
                        p = c.jac_pos[i, side, a]
                        if p >= 0:
                            data[p] += scale * g
