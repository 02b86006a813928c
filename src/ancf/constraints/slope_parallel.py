"""Method C in space where members meet on one line: their slopes stay parallel, r'_k = mu r'_0.

Two equations cannot say "parallel" regularly for every direction in space (any pair of
components of r'_k x r'_0 vanishes to first order for some direction). So each member k beyond
the first gets a coordinate of the joint's own, the length ratio mu of its slope to the first
member's, and three rows, one per component: ``C = r'_k[x] - mu r'_0[x]``. Their Jacobian with
respect to (r'_k, mu) is [I, -r'_0], of full rank 3 whatever the direction; net, the three rows and
the one coordinate take the two freedoms of r'_k's direction and leave its length free. Bilinear:
the only second derivative is d2C / d mu d r'_0[x] = -1.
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


@dataclass(frozen=True)
class SlopeParallelRow:
    """Component `component` of r'_k - mu r'_0 = 0 for the slope blocks k and 0 and the ratio block mu."""

    block_k: int
    block_0: int
    block_mu: int
    component: int
    label: str


class SlopeParallel(NamedTuple):
    """Rows ``r'_k[x] - mu r'_0[x] = 0``; slope s of row i (0: k, 1: the first member's) is
    ``T[i, s] @ q[dofs[i, 3 s: 3 s + 3]]``, mu is q[dofs[i, 6]]."""

    index: np.ndarray  # (m,)
    component: np.ndarray  # (m,) x of the row
    dofs: np.ndarray  # (m, 7)
    T: np.ndarray  # (m, 2, 3, 3)
    jac_pos: np.ndarray  # (m, 2, 7)
    hess_pos: np.ndarray  # (m, 7, 7)

    @classmethod
    def from_rows(cls, rows: list[SlopeParallelRow], cmap, first: int) -> "SlopeParallel":
        m = len(rows)
        dofs = -np.ones((m, 7), dtype=np.int64)
        T = np.zeros((m, 2, 3, 3))
        for i, row in enumerate(rows):
            for s, b in enumerate((row.block_k, row.block_0)):
                dofs[i, 3 * s : 3 * s + 3] = cmap.dofs[b][:3]
                T[i, s] = cmap.T[b][:3, :3]
            dofs[i, 6] = cmap.dofs[row.block_mu][0]
        return cls(
            first + np.arange(m, dtype=np.int64),
            np.array([r.component for r in rows], dtype=np.int64).reshape(m),
            dofs,
            T,
            -np.ones((m, 2, 7), dtype=np.int64),
            -np.ones((m, 7, 7), dtype=np.int64),
        )

    def values(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """C(q), unscaled."""
        return np.array([_row(self, i, q)[0] for i in range(self.index.shape[0])])

    time_rates = fixed_time_rates
    accelerations = differenced_accelerations

    reactions = multipliers  # the rows' generalized forces have no single axis


SlopeParallelRow.constraint_kind = SlopeParallel  # the kind whose arrays these rows become


@njit(cache=True)
def _row(c, i, q):
    """Row i at q: C and its gradient G (7,) on the row's coordinates."""
    x = c.component[i]
    rk = rx0 = 0.0
    G = np.zeros(7)
    for a in range(3):
        dk, d0 = c.dofs[i, a], c.dofs[i, 3 + a]
        if dk >= 0:
            rk += c.T[i, 0, x, a] * q[dk]
        if d0 >= 0:
            rx0 += c.T[i, 1, x, a] * q[d0]
    mu = q[c.dofs[i, 6]]
    for a in range(3):
        G[a] = c.T[i, 0, x, a]
        G[3 + a] = -mu * c.T[i, 1, x, a]
    G[6] = -rx0
    return rk - mu * rx0, G


constraint_work.register(SlopeParallel)(no_work)


@constraint_terms.register(SlopeParallel)
def _terms(constraints, q, t, lam, scale, R, data, with_tangent):
    """The rows' terms (constraint_terms): C_q^T lam, C, C_q, and lam C_qq between mu and r'_0."""
    c = constraints
    for i in range(c.index.shape[0]):
        C, G = _row(c, i, q)
        add_row(c, i, C, G, lam, scale, R, data, with_tangent)
        if with_tangent:
            li = lam[c.index[i]]
            x = c.component[i]
            for a in range(3):  # d2C / d mu d r'_0 = -T[i, 1, x, a], both triangles
                h = -scale * li * c.T[i, 1, x, a]
                for p in (c.hess_pos[i, 6, 3 + a], c.hess_pos[i, 3 + a, 6]):
                    if p >= 0:
                        data[p] += h
