"""Method C in the plane: the angle between two members' slopes at a joint stays what it was."""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ancf.constraints import constraint_terms, constraint_work, differenced_accelerations, fixed_time_rates, no_work
from ancf.geometry import angle_between
from ancf.mapping import block_values, planar_block


@dataclass(frozen=True)
class SlopeAngleRow:
    """One constraint: the angle from slope block j to slope block k stays theta; `label` says where."""

    block_j: int
    block_k: int
    theta: float
    label: str


class SlopeAngle(NamedTuple):
    """Constraints ``r'_k x (A(theta) r'_j) = 0``: the angle from slope j to slope k stays theta.

    Each slope has two components, a linear function of (at most) two reduced coordinates,
    ``r' = T[i, side] @ q[dofs]`` (side 0: j, 1: k; dofs[i, 2 side: 2 side + 2], -1 for none); a
    constraint couples the four.
    """

    index: np.ndarray  # (m,) place of each constraint's multiplier in lam
    dofs: np.ndarray  # (m, 4)
    T: np.ndarray  # (m, 2, 2, 2)
    cos_theta: np.ndarray
    sin_theta: np.ndarray
    jac_pos: np.ndarray  # (m, 2, 4)
    hess_pos: np.ndarray  # (m, 4, 4)

    @classmethod
    def from_rows(cls, rows: list[SlopeAngleRow], cmap, first: int) -> "SlopeAngle":
        """The constraints of these rows, multipliers from `first`, with no matrix positions yet."""
        m = len(rows)
        dofs = [np.concatenate([cmap.dofs[r.block_j], cmap.dofs[r.block_k]]) for r in rows]
        T = [np.stack([cmap.T[r.block_j], cmap.T[r.block_k]]) for r in rows]
        theta = np.array([r.theta for r in rows], dtype=float).reshape(m)
        return cls(
            first + np.arange(m, dtype=np.int64),
            np.asarray(dofs, dtype=np.int64).reshape(m, 4),
            np.asarray(T, dtype=float).reshape(m, 2, 2, 2),
            np.cos(theta),
            np.sin(theta),
            -np.ones((m, 2, 4), dtype=np.int64),
            -np.ones((m, 4, 4), dtype=np.int64),
        )

    @classmethod
    def joint_rows(cls, blocks: list[int], frames: list[np.ndarray], where: str, add_coordinate) -> list[SlopeAngleRow]:
        """Method C's rows at a joint: the angle from the first member's slope block to each other's
        stays that of their axes (frames, d x d, axis first); in the plane no joint needs
        coordinates of its own (add_coordinate, see SlopeDirections.joint_rows, is not called)."""
        t0 = frames[0][:, 0]
        label = f"slope constraint of {where}"
        return [SlopeAngleRow(blocks[0], b, angle_between(t0, f[:, 0]), label) for b, f in zip(blocks[1:], frames[1:])]

    def slopes(self, q: np.ndarray) -> np.ndarray:
        """The slopes (..., m, 2 sides, 2) at reduced coordinates q (..., n)."""
        m = self.index.shape[0]
        values = block_values(self.dofs.reshape(2 * m, 2), self.T.reshape(2 * m, 2, 2), 0.0, q, rates=True)
        return values.reshape(values.shape[:-2] + (m, 2, 2))

    def values(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """C(q), unscaled."""
        r = self.slopes(q)
        rj, rk = r[..., 0, :], r[..., 1, :]
        w0 = self.cos_theta * rj[..., 0] - self.sin_theta * rj[..., 1]
        w1 = self.sin_theta * rj[..., 0] + self.cos_theta * rj[..., 1]
        return rk[..., 0] * w1 - rk[..., 1] * w0

    time_rates = fixed_time_rates
    accelerations = differenced_accelerations

    def reactions(self, q: np.ndarray, lam: np.ndarray, t=0.0) -> np.ndarray:
        """(k, m) the moment [N m] each constraint applies to member k's slope (counter-clockwise; the
        opposite to member j's), at states q (k, n) with multipliers lam (k, all multipliers):
        -lam |r'_j| |r'_k|, whose virtual work is that of -lam C_q dq on a satisfied constraint."""
        r = self.slopes(np.atleast_2d(q))
        lengths = np.hypot(r[..., 0, 0], r[..., 0, 1]) * np.hypot(r[..., 1, 0], r[..., 1, 1])
        return -np.atleast_2d(lam)[:, self.index] * lengths


SlopeAngleRow.constraint_kind = SlopeAngle  # the kind whose arrays these rows become


_NO_OFFSET = np.zeros(2)  # (slopes are linear in q)


constraint_work.register(SlopeAngle)(no_work)


@constraint_terms.register(SlopeAngle)
def _slope_angle_terms(constraints, q, t, lam, scale, R, data, with_tangent):
    """The slope-angle constraints' terms (constraint_terms)."""
    c = constraints
    n = q.shape[0]
    g = np.empty(4)
    for i in range(c.index.shape[0]):
        rj0, rj1 = planar_block(c.dofs[i, :2], c.T[i, 0], _NO_OFFSET, q)
        rk0, rk1 = planar_block(c.dofs[i, 2:], c.T[i, 1], _NO_OFFSET, q)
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
