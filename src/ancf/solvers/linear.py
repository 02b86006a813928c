"""Direct solves of Newton's matrix, which may be indefinite (compression, multipliers).

The factorization is chosen once per system: banded LU (LAPACK gbtrf/gbtrs, called directly)
when the unknowns can be ordered into a narrow band, as for chains of members with the
multipliers placed next to the coordinates they couple; sparse LU (SuperLU) otherwise.
"""

import warnings

import numpy as np
import scipy.sparse.linalg as spla
from scipy.linalg import lapack

MAX_BANDWIDTH = 48


class SingularMatrixError(ArithmeticError):
    """Newton's matrix could not be factorized."""


def _check_pivots(diagonal: np.ndarray) -> None:
    d = np.abs(diagonal)
    if not np.all(np.isfinite(d)) or d.min() <= 1e-20 * d.max():
        ratio = d.min() / d.max() if np.all(np.isfinite(d)) and d.max() > 0 else float("nan")
        raise SingularMatrixError(f"pivot ratio {ratio:.1e}: the matrix is singular to working precision")


class SparseLU:
    """SuperLU factorization of a matrix with a fixed pattern; factor once, solve many."""

    name = "sparse LU"

    def __init__(self, pattern):
        self.pattern = pattern
        self._lu = None

    def factor(self, data: np.ndarray) -> None:
        A = self.pattern.csr(data).tocsc()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", spla.MatrixRankWarning)
                self._lu = spla.splu(A)
        except (RuntimeError, spla.MatrixRankWarning) as err:
            raise SingularMatrixError(str(err)) from None
        _check_pivots(self._lu.U.diagonal())

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        return self._lu.solve(rhs)


class BandedLU:
    """LU with partial pivoting of a banded matrix, the unknowns renumbered by `order`."""

    name = "banded LU"

    def __init__(self, pattern, order: np.ndarray):
        N = pattern.N
        self.order = order  # order[new] = old
        self.inverse = np.argsort(order)  # inverse[old] = new
        rows = np.repeat(np.arange(N), np.diff(pattern.indptr))
        r, c = self.inverse[rows], self.inverse[pattern.indices]
        self.kl = int(max(0, (r - c).max(initial=0)))
        self.ku = int(max(0, (c - r).max(initial=0)))
        # LAPACK band storage with kl extra rows for the pivoting: ab[kl + ku + i - j, j] = A[i, j]
        self.ab = np.zeros((2 * self.kl + self.ku + 1, N), order="F")
        self._flat = ((self.kl + self.ku + r - c) + c * self.ab.shape[0]).astype(np.int64)  # Fortran order
        self._ab_flat = self.ab.reshape(-1, order="F")
        self._lu = None
        self._piv = None

    @property
    def bandwidth(self) -> int:
        return self.kl + self.ku + 1

    def factor(self, data: np.ndarray) -> None:
        self.ab[:] = 0.0
        self._ab_flat[self._flat] = data
        lu, piv, info = lapack.dgbtrf(self.ab, self.kl, self.ku, overwrite_ab=True)
        if info != 0:
            raise SingularMatrixError(f"zero pivot at unknown {int(self.order[info - 1])}")
        _check_pivots(lu[self.kl + self.ku])
        self._lu, self._piv = lu, piv

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        x, info = lapack.dgbtrs(self._lu, self.kl, self.ku, rhs[self.order], self._piv)
        return x[self.inverse]


def chain_order(n: int, constraint_dofs: np.ndarray) -> np.ndarray:
    """Coordinates in their order, each multiplier right after the last coordinate it couples."""
    key = np.concatenate([np.arange(n, dtype=float), constraint_dofs.max(axis=1, initial=-1) + 0.5])
    return np.argsort(key, kind="stable")


def choose_solver(pattern, n: int, constraint_dofs: np.ndarray, kind: str = "auto"):
    """Banded LU if the chain ordering gives a band of at most MAX_BANDWIDTH, else sparse LU."""
    if kind not in ("auto", "banded", "sparse"):
        raise ValueError(f"linear solver must be 'auto', 'banded' or 'sparse', got {kind!r}")
    if kind == "sparse":
        return SparseLU(pattern)
    banded = BandedLU(pattern, chain_order(n, constraint_dofs))
    if kind == "banded" or banded.kl + banded.ku <= MAX_BANDWIDTH:
        return banded
    return SparseLU(pattern)
