"""Method C for fully parameterized beams: each member's gradient matrix at a joint keeps its reference
rotation relative to the first member's, by three equations per further member.

Member 0's gradients J_0 = [a_1 a_2 a_3] turned by the constant Q = F_0^T F_k (F: the members'
frames, axis first) are where member k's gradients v_j would be if its end were welded on:
u_i = sum_j Q_ji a_j. The three rows are the antisymmetric parts of u^T v,

    C_1 = (u_2 . v_3 - u_3 . v_2) / 2,  C_2 = (u_3 . v_1 - u_1 . v_3) / 2,  C_3 = (u_1 . v_2 - u_2 . v_1) / 2,

zero at the reference (u = v orthonormal). For v = (I + [theta]x) u they are -theta . u_i: full rank
in the relative rotation, and blind to a symmetric deformation of the gradients (the section's
stretch and shear stay the element's). Every row is a dot product, so a rigid rotation of the
joint (J -> R J) changes none, and each is bilinear in the two blocks: C = y^T H y / 2 in the
row's coordinates y, with a constant H whose gradient and Hessian are exact.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.constraints import (
    add_row,
    constraint_terms,
    constraint_work,
    differenced_accelerations,
    fixed_time_rates,
    multipliers,
    no_work,
)

PAIRS = ((1, 2), (2, 0), (0, 1))  # (p, s) of the rows C = (u_p . v_s - u_s . v_p) / 2
WIDTH = 18  # coordinates of a row: two blocks of three gradients


@dataclass(frozen=True)
class GradientFrameRow:
    """Row `axis` (0, 1, 2) between the gradient blocks of the first member and member k at a joint,
    with Q = F_0^T F_k (3 x 3)."""

    first: int
    other: int
    Q: np.ndarray
    axis: int
    label: str

    def bilinear(self) -> np.ndarray:
        """W (9 x 9) with C = x_first^T W x_other, x a block's values (gradient j at 3 j .. 3 j + 2)."""
        p, s = PAIRS[self.axis]
        W = np.zeros((3, 3))
        W[:, s] += 0.5 * self.Q[:, p]  # u_p . v_s = sum_j Q_jp a_j . v_s
        W[:, p] -= 0.5 * self.Q[:, s]
        return np.kron(W, np.eye(3))


class GradientFrames(NamedTuple):
    """Rows C = y^T H y / 2 in their coordinates y = q[dofs[i]] (-1: a fixed coordinate, 0)."""

    index: np.ndarray  # (m,)
    dofs: np.ndarray  # (m, 18)
    H: np.ndarray  # (m, 18, 18), symmetric
    jac_pos: np.ndarray  # (m, 2, 18)
    hess_pos: np.ndarray  # (m, 18, 18)

    @classmethod
    def from_rows(cls, rows: list[GradientFrameRow], cmap, first: int) -> "GradientFrames":
        m = len(rows)
        dofs = -np.ones((m, WIDTH), dtype=np.int64)
        H = np.zeros((m, WIDTH, WIDTH))
        for i, row in enumerate(rows):
            assert not cmap.offset[[row.first, row.other], :9].any()  # gradients are never offset
            T0, Tk = cmap.T[row.first][:9, :9], cmap.T[row.other][:9, :9]
            dofs[i, :9], dofs[i, 9:] = cmap.dofs[row.first][:9], cmap.dofs[row.other][:9]
            W = T0.T @ row.bilinear() @ Tk  # in the blocks' reduced coordinates
            H[i, :9, 9:], H[i, 9:, :9] = W, W.T
        return cls(
            first + np.arange(m, dtype=np.int64),
            dofs,
            H,
            -np.ones((m, 2, WIDTH), dtype=np.int64),
            -np.ones((m, WIDTH, WIDTH), dtype=np.int64),
        )

    @classmethod
    def joint_rows(cls, blocks: list[int], frames: list[np.ndarray], where: str, add_coordinate) -> list:
        """Method C's rows at a joint of n gradient blocks on members with these frames: three for each
        member after the first (add_coordinate is not needed: no joint has coordinates of its own)."""
        label = f"gradient constraint of {where}"
        return [
            GradientFrameRow(blocks[0], b, frames[0].T @ frame, axis, label)
            for b, frame in zip(blocks[1:], frames[1:])
            for axis in range(3)
        ]

    def values(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """C(q), unscaled."""
        y = np.where(self.dofs >= 0, np.asarray(q)[np.maximum(self.dofs, 0)], 0.0)
        return 0.5 * np.einsum("ma,mab,mb->m", y, self.H, y)

    time_rates = fixed_time_rates
    accelerations = differenced_accelerations
    reactions = multipliers  # a row's reaction is a moment about no fixed axis


GradientFrameRow.constraint_kind = GradientFrames  # the kind whose arrays these rows become

constraint_work.register(GradientFrames)(no_work)


@constraint_terms.register(GradientFrames)
def _terms(constraints, q, t, lam, scale, R, data, with_tangent):
    """The rows' terms (constraint_terms): C = y^T H y / 2, gradient H y, Hessian H."""
    c = constraints
    y, G = np.zeros(WIDTH), np.zeros(WIDTH)
    for i in range(c.index.shape[0]):
        _coordinates(c, i, q, y)
        C = 0.0
        for a in range(WIDTH):
            v = 0.0
            for b in range(WIDTH):
                v += c.H[i, a, b] * y[b]
            G[a] = v
            C += 0.5 * y[a] * v
        add_row(c, i, C, G, lam, scale, R, data, with_tangent)
        if with_tangent:
            li = scale * lam[c.index[i]]
            for a in range(WIDTH):
                for b in range(WIDTH):
                    p = c.hess_pos[i, a, b]
                    if p >= 0:
                        data[p] += li * c.H[i, a, b]


@njit(cache=True, inline="always")
def _coordinates(c, i, q, y):
    """y = q[dofs[i]], 0 where a coordinate is fixed."""
    for a in range(WIDTH):
        d = c.dofs[i, a]
        y[a] = q[d] if d >= 0 else 0.0
