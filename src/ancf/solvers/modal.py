"""Small vibrations about the reference state or a static equilibrium: K_t phi = omega^2 M phi, C_q phi = 0.

The constraints of method C are eliminated by a sparse basis Z of the null space of C_q (phi = Z y),
built joint by joint; the projected problem is solved densely (eigh) or, for large structures, by
shift-invert Lanczos (eigsh) on the sparse projected matrices.
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.csgraph
import scipy.sparse.linalg

from ancf.linearization import tangent_and_constraints
from ancf.solvers.static import StaticSolution
from ancf.system import System

DENSE_UP_TO = 250  # free coordinates up to which dense eigh beats sparse eigsh for 10 modes (measured)
PIVOT_TOLERANCE = 1e-10  # a joint's constraints are dependent when a pivot is below this of its largest


@dataclass(frozen=True)
class Modes:
    """Angular frequencies omega [rad/s] (ascending) and mode shapes (columns, reduced coordinates,
    M-orthonormal), about the reference state (about None) or a static equilibrium."""

    omega: np.ndarray
    shapes: np.ndarray
    omega_squared: np.ndarray | None = None  # the eigenvalues; negative: an unstable equilibrium
    about: StaticSolution | None = None

    @property
    def frequency(self) -> np.ndarray:
        """Frequencies in Hz."""
        return self.omega / (2.0 * np.pi)


def linear_modes(
    system: System, count: int | None = None, about: StaticSolution | None = None, dense: bool | None = None
) -> Modes:
    """The `count` lowest modes (all: None) linearized about the reference state or a static equilibrium.

    About an equilibrium the stiffness is the tangent K(q) + lam C_qq (the multipliers' Hessian term)
    less the moments' load stiffness, at the equilibrium's time (of the drives' positions).
    `dense` None: dense eigh up to DENSE_UP_TO free coordinates (n - m) or for more modes than an eighth
    of them, else shift-invert eigsh.
    """
    if about is None:
        K, C = tangent_and_constraints(system, system.q0, np.zeros(system.m))
    else:  # with the loads' own stiffness (a moment's, through the slope angle) at the equilibrium's time
        K, C = tangent_and_constraints(system, about.q, about.lam, about.time, load_factor=1.0)
    M = system.csr(system.mass_data)[: system.n, : system.n]
    Z = null_space_basis(C)
    K_z, M_z = (Z.T @ K @ Z).tocsc(), (Z.T @ M @ Z).tocsc()
    size = K_z.shape[0]
    if count is not None and not 0 < count <= size:
        raise ValueError(f"count must be between 1 and {size} (the free coordinates), got {count}")
    if dense is None:
        dense = count is None or size <= DENSE_UP_TO or count > size // 8
    if dense:
        w2, y = scipy.linalg.eigh(
            K_z.toarray(), M_z.toarray(), subset_by_index=None if count is None else [0, count - 1]
        )
    else:
        if count is None or count >= size:
            raise ValueError(f"the sparse eigensolver finds fewer modes than the {size} free coordinates: give count")
        w2, y = _lowest_sparse(K_z, M_z, count)
    return Modes(np.sqrt(np.maximum(w2, 0.0)), Z @ y, w2, about)


def null_space_basis(C: sp.csr_matrix) -> sp.csr_matrix:
    """A sparse basis Z (n x n - m) of {dq : C dq = 0}: in every block of constraints that share
    coordinates (a joint's), as many coordinates as constraints, chosen by pivoted QR, are expressed
    through the block's others. Blocks share no coordinates, so the eliminated ones depend on free ones only."""
    m, n = C.shape
    if m == 0:
        return sp.identity(n, format="csr")
    C = C.tocsr()
    C.eliminate_zeros()
    blocks, block_of_row = scipy.sparse.csgraph.connected_components(abs(C) @ abs(C).T, directed=False)
    by_block = np.argsort(block_of_row, kind="stable")
    C = C[by_block]  # each block's rows contiguous
    starts = np.searchsorted(block_of_row[by_block], np.arange(blocks + 1))
    eliminated = np.zeros(n, dtype=bool)
    rows_z, cols_z, values_z = [], [], []  # the eliminated coordinates' entries, by the free coordinate
    for first, last in zip(starts[:-1], starts[1:]):
        block_rows = last - first
        entries = slice(C.indptr[first], C.indptr[last])
        columns = np.unique(C.indices[entries])
        A = np.zeros((block_rows, columns.size))
        local_rows = np.repeat(np.arange(block_rows), np.diff(C.indptr[first : last + 1]))
        A[local_rows, np.searchsorted(columns, C.indices[entries])] = C.data[entries]
        _, R, order = scipy.linalg.qr(A, pivoting=True, mode="economic")
        pivot_sizes = np.abs(np.diag(R))
        if block_rows > columns.size or pivot_sizes[-1] <= PIVOT_TOLERANCE * pivot_sizes[0]:
            dependent = np.sort(by_block[first:last]).tolist()
            raise ValueError(f"constraints {dependent} are dependent: the constraint Jacobian has no full rank")
        pivots, others = columns[order[:block_rows]], columns[order[block_rows:]]
        X = np.linalg.solve(A[:, order[:block_rows]], A[:, order[block_rows:]])  # dq_pivots = -X dq_others
        eliminated[pivots] = True
        r, c = np.nonzero(X)
        rows_z.append(pivots[r])
        cols_z.append(others[c])
        values_z.append(-X[r, c])
    free = np.flatnonzero(~eliminated)
    column_of = -np.ones(n, dtype=np.int64)
    column_of[free] = np.arange(free.size)
    rows_z, cols_z = np.concatenate([free, *rows_z]), column_of[np.concatenate([free, *cols_z])]
    values_z = np.concatenate([np.ones(free.size), *values_z])
    return sp.csr_matrix((values_z, (rows_z, cols_z)), shape=(n, free.size))


def _lowest_sparse(K: sp.csc_matrix, M: sp.csc_matrix, count: int) -> tuple[np.ndarray, np.ndarray]:
    """The `count` lowest eigenpairs by shift-invert Lanczos about a small negative shift, so that
    K - sigma M stays positive definite when K is singular (a structure free to move rigidly)."""
    sigma = -1e-8 * (K.diagonal().sum() / M.diagonal().sum())
    w2, y = scipy.sparse.linalg.eigsh(K, k=count, M=M, sigma=sigma, which="LM")
    order = np.argsort(w2)
    y = y[:, order]
    return w2[order], y / np.sqrt(np.einsum("ij,ij->j", y, M @ y))
