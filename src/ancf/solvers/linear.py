"""Sparse direct solves of Newton's matrix, which may be indefinite (compression, multipliers)."""

import warnings

import numpy as np
import scipy.sparse.linalg as spla


class SingularMatrixError(ArithmeticError):
    """Newton's matrix could not be factorized."""


class SparseLU:
    """SuperLU factorization of a CSR matrix with a fixed pattern; factor once, solve many."""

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
        d = np.abs(self._lu.U.diagonal())
        if not np.all(np.isfinite(d)) or d.min() <= 1e-14 * d.max():
            raise SingularMatrixError(
                f"pivot ratio {d.min() / d.max():.1e}: the matrix is singular to working precision"
            )

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        return self._lu.solve(rhs)
