"""Method C in space for gradient-deficient beams: the members' slope directions at a joint keep their
relative orientation, by equations that no rigid rotation changes.

A rigid joint of n members whose directions are not all collinear has 2n - 3 such equations (each
direction has two freedoms, the joint as a whole three). Two kinds of row, each homogeneous in every
slope's length, so that only directions count and the members stretch freely at the joint:

- ANGLE between slopes a and b: ``C = r_a . r_b - c |r_a| |r_b|`` (c = cos of the reference angle);
- TRIPLE of slopes m, a, b: ``C = r_m . (r_a x r_b) - c |r_m| |r_a| |r_b|`` (c = the reference
  value of d_m . (d_a x d_b), d = r / |r|).

`joint_rows` takes the pair of members farthest from collinear as the joint's frame (one ANGLE
row) and gives every other member the two of its three rows against that pair (ANGLE with a,
ANGLE with b, TRIPLE) whose gradients span its directions' freedoms best at the reference. Where
all members lie on one line no such pair exists: there the members' slopes are kept parallel by
the SlopeParallel kind (ancf.constraints.slope_parallel). The
rows' values, gradients and ranks depend only on the slopes' relative geometry, so a rigid rotation
of the joint leaves them as they were: the Jacobian stays regular however the joint turns.
"""

import warnings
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
from ancf.constraints.slope_parallel import SlopeParallelRow

ANGLE, TRIPLE = 0, 1
COLLINEAR = 1e-9  # |d_a x d_b| below this: the directions are one line (as the mesh merges points)
NEARLY_STRAIGHT = 1e-3  # above COLLINEAR and below this: a kink too slight for well-conditioned rows


@dataclass(frozen=True)
class SlopeDirectionRow:
    """One equation among two (ANGLE) or three (TRIPLE) slope blocks, of reference value c."""

    kind: int
    blocks: tuple[int, ...]
    value: float
    label: str


class SlopeDirections(NamedTuple):
    """ANGLE and TRIPLE rows on slopes in space; slope s of row i is ``T[i, s] @ q[dofs[i, 3 s: 3 s + 3]]``
    (-1: none; the third slope of an ANGLE row is none)."""

    index: np.ndarray  # (m,)
    kind: np.ndarray  # (m,) ANGLE or TRIPLE
    dofs: np.ndarray  # (m, 9)
    T: np.ndarray  # (m, 3, 3, 3)
    value: np.ndarray  # (m,)
    jac_pos: np.ndarray  # (m, 2, 9)
    hess_pos: np.ndarray  # (m, 9, 9)

    @classmethod
    def from_rows(cls, rows: list[SlopeDirectionRow], cmap, first: int) -> "SlopeDirections":
        m = len(rows)
        dofs = -np.ones((m, 9), dtype=np.int64)
        T = np.zeros((m, 3, 3, 3))
        for i, row in enumerate(rows):
            for s, b in enumerate(row.blocks):
                dofs[i, 3 * s : 3 * s + 3] = cmap.dofs[b][:3]
                T[i, s] = cmap.T[b][:3, :3]
        return cls(
            first + np.arange(m, dtype=np.int64),
            np.array([r.kind for r in rows], dtype=np.int64).reshape(m),
            dofs,
            T,
            np.array([r.value for r in rows], dtype=float).reshape(m),
            -np.ones((m, 2, 9), dtype=np.int64),
            -np.ones((m, 9, 9), dtype=np.int64),
        )

    @classmethod
    def joint_rows(cls, blocks: list[int], frames: list[np.ndarray], where: str, add_coordinate) -> list:
        """Method C's rows at a joint of n slope blocks on members with these frames (axis first):
        2n - 3 ANGLE and TRIPLE rows, or, where all members lie on one line, the SlopeParallel rows
        of each member against the first, with a length ratio from add_coordinate(block, value,
        meaning) -> the new block of the joint's own coordinate."""
        d = [f[:, 0] / np.linalg.norm(f[:, 0]) for f in frames]
        spread = [np.linalg.norm(np.cross(d[0], x)) for x in d]
        k = int(np.argmax(spread))
        label = f"slope constraint of {where}"
        if COLLINEAR < spread[k] < NEARLY_STRAIGHT:
            warnings.warn(
                f"{where}: the members meet at an angle of {np.arcsin(spread[k]):.3g} rad, nearly straight: method C's "
                "rows there have gradients of that size, so Newton's matrix is nearly singular; make the "
                "members collinear or the kink clearer",
                stacklevel=4,
            )
        if spread[k] <= COLLINEAR:
            rows = []
            for b, x in zip(blocks[1:], d[1:]):
                meaning = f"length ratio of two collinear slopes at {where}"
                mu = add_coordinate(b, float(np.sign(d[0] @ x)), meaning)
                rows += [SlopeParallelRow(b, blocks[0], mu, c, label) for c in range(3)]
            return rows
        rows = [SlopeDirectionRow(ANGLE, (blocks[0], blocks[k]), float(d[0] @ d[k]), label)]
        normal = np.cross(d[0], d[k])
        for i in range(1, len(blocks)):
            if i == k:
                continue
            candidates = [
                (ANGLE, (blocks[i], blocks[0]), d[0]),
                (ANGLE, (blocks[i], blocks[k]), d[k]),
                (TRIPLE, (blocks[i], blocks[0], blocks[k]), normal),
            ]
            freedoms = [w - (w @ d[i]) * d[i] for _, _, w in candidates]  # each row's gradient in d_i's freedoms
            pairs = [(0, 1), (0, 2), (1, 2)]
            best = max(pairs, key=lambda p: np.linalg.norm(np.cross(freedoms[p[0]], freedoms[p[1]])))
            for j in best:
                kind, row_blocks, w = candidates[j]
                rows.append(SlopeDirectionRow(kind, row_blocks, float(d[i] @ w), label))
        return rows

    def values(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """C(q), unscaled."""
        return np.array([_row(self, i, q)[0] for i in range(self.index.shape[0])])

    time_rates = fixed_time_rates
    accelerations = differenced_accelerations

    reactions = multipliers  # the rows' generalized forces have no single axis


SlopeDirectionRow.constraint_kind = SlopeDirections  # the kind whose arrays these rows become


@njit(cache=True)
def _slopes(c, i, q, r):
    """r[s] = T[i, s] q[dofs] of row i's slopes (the unused ones zero)."""
    for s in range(3):
        for x in range(3):
            v = 0.0
            for a in range(3):
                d = c.dofs[i, 3 * s + a]
                if d >= 0:
                    v += c.T[i, s, x, a] * q[d]
            r[s, x] = v


@njit(cache=True)
def _row(c, i, q):
    """Row i at q: C, its gradient g (3 slopes, 3) and Hessian H (9, 9) in the slopes' components."""
    r = np.zeros((3, 3))
    _slopes(c, i, q, r)
    g = np.zeros((3, 3))
    H = np.zeros((9, 9))
    slopes = 2 if c.kind[i] == ANGLE else 3
    N = np.zeros(3)
    u = np.zeros((3, 3))  # unit directions
    for s in range(slopes):
        N[s] = np.sqrt(r[s, 0] ** 2 + r[s, 1] ** 2 + r[s, 2] ** 2)
        for x in range(3):
            u[s, x] = r[s, x] / N[s]
    cv = c.value[i]
    if c.kind[i] == ANGLE:
        C = r[0, 0] * r[1, 0] + r[0, 1] * r[1, 1] + r[0, 2] * r[1, 2]
        for x in range(3):
            g[0, x] = r[1, x]
            g[1, x] = r[0, x]
            H[x, 3 + x] = 1.0
            H[3 + x, x] = 1.0
    else:  # det(r_m, r_a, r_b) with slopes 0, 1, 2 = m, a, b
        m, a, b = r[0], r[1], r[2]
        C = m[0] * (a[1] * b[2] - a[2] * b[1]) + m[1] * (a[2] * b[0] - a[0] * b[2]) + m[2] * (a[0] * b[1] - a[1] * b[0])
        for x in range(3):
            y, z = (x + 1) % 3, (x + 2) % 3
            g[0, x] = a[y] * b[z] - a[z] * b[y]  # a x b
            g[1, x] = b[y] * m[z] - b[z] * m[y]  # b x m
            g[2, x] = m[y] * a[z] - m[z] * a[y]  # m x a
        # det = eps_ijk m_i a_j b_k: d2/dm_i da_j = eps_ijk b_k, d2/dm_i db_k = eps_ijk a_j, d2/da_j db_k = eps_ijk m_i
        for i_ in range(3):
            for j_ in range(3):
                for k_ in range(3):
                    e = 0.5 * (i_ - j_) * (j_ - k_) * (k_ - i_)
                    if e != 0.0:
                        H[i_, 3 + j_] += e * b[k_]
                        H[i_, 6 + k_] += e * a[j_]
                        H[3 + j_, 6 + k_] += e * m[i_]
        for s in range(3):
            for t in range(s + 1, 3):
                for x in range(3):
                    for w in range(3):
                        H[3 * t + w, 3 * s + x] = H[3 * s + x, 3 * t + w]
    # minus c times the product P of the lengths
    P = 1.0
    for s in range(slopes):
        P *= N[s]
    C -= cv * P
    for s in range(slopes):
        others = P / N[s]
        for x in range(3):
            g[s, x] -= cv * others * u[s, x]
            for w in range(3):
                H[3 * s + x, 3 * s + w] -= cv * others * ((1.0 if x == w else 0.0) - u[s, x] * u[s, w]) / N[s]
        for t in range(slopes):
            if t != s:
                pair = P / (N[s] * N[t])
                for x in range(3):
                    for w in range(3):
                        H[3 * s + x, 3 * t + w] -= cv * pair * u[s, x] * u[t, w]
    return C, g, H


constraint_work.register(SlopeDirections)(no_work)


@constraint_terms.register(SlopeDirections)
def _terms(constraints, q, t, lam, scale, R, data, with_tangent):
    """The rows' terms (constraint_terms), reduced to the rows' coordinates through T."""
    c = constraints
    G = np.zeros(9)
    for i in range(c.index.shape[0]):
        C, g, H = _row(c, i, q)
        li = lam[c.index[i]]
        for s in range(3):
            for a in range(3):
                v = 0.0
                for x in range(3):
                    v += c.T[i, s, x, a] * g[s, x]
                G[3 * s + a] = v
        add_row(c, i, C, G, lam, scale, R, data, with_tangent)
        if with_tangent:
            for s in range(3):
                for t in range(3):
                    for a in range(3):
                        for b in range(3):
                            p = c.hess_pos[i, 3 * s + a, 3 * t + b]
                            if p < 0:
                                continue
                            v = 0.0
                            for x in range(3):
                                for w in range(3):
                                    v += c.T[i, s, x, a] * H[3 * s + x, 3 * t + w] * c.T[i, t, w, b]
                            data[p] += scale * li * v
