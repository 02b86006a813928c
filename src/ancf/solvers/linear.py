"""Direct solves of Newton's matrix, which may be indefinite (compression, multipliers).

The factorization is chosen once per system: banded LU (compiled, partial pivoting) when the
unknowns can be ordered into a narrow band, as for chains of members with the
multipliers placed next to the coordinates they couple; sparse LU (SuperLU) otherwise.
"""

import warnings

import numpy as np
import scipy.sparse.linalg as spla
from numba import njit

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


@njit(cache=True)
def band_fill(B, flat_pos, data):
    """Scatter CSR data into the row-band array B (zeroed first)."""
    B[:, :] = 0.0
    Bf = B.ravel()
    for p in range(data.shape[0]):
        Bf[flat_pos[p]] = data[p]


@njit(cache=True)
def band_factor(B, kl, ku, piv, last):
    """LU with partial pivoting, in place, of a band matrix in row-band storage.

    Row i of B holds columns i - kl .. i + kl + ku of the matrix (room for the fill-in of row
    exchanges): A[i, j] = B[i, j - i + kl]. last[i] is set to the last column of row i of U that
    can be nonzero: row exchanges are rare, so most rows stay within i + ku and elimination skips
    the rest. Returns 0, or k + 1 if the pivot of column k is zero.
    """
    N = B.shape[0]
    for i in range(N):
        last[i] = min(N - 1, i + ku)
    for k in range(N):
        bottom = min(N - 1, k + kl)
        p = k
        big = abs(B[k, kl])
        for r in range(k + 1, bottom + 1):
            v = abs(B[r, k - r + kl])
            if v > big:
                big, p = v, r
        piv[k] = p
        if big == 0.0:
            return k + 1
        if p != k:
            right = max(last[k], last[p])
            for c in range(k, right + 1):
                t = B[k, c - k + kl]
                B[k, c - k + kl] = B[p, c - p + kl]
                B[p, c - p + kl] = t
            last[k] = last[p] = right
        right = last[k]
        inv = 1.0 / B[k, kl]
        for r in range(k + 1, bottom + 1):
            lr = B[r, k - r + kl] * inv
            B[r, k - r + kl] = lr
            if lr != 0.0:
                for c in range(k + 1, right + 1):
                    B[r, c - r + kl] -= lr * B[k, c - k + kl]
                last[r] = max(last[r], right)
    return 0


@njit(cache=True)
def band_solve(B, kl, ku, piv, last, b):
    """Solve in place with the factors of band_factor."""
    N = B.shape[0]
    for k in range(N):
        p = piv[k]
        if p != k:
            t = b[k]
            b[k] = b[p]
            b[p] = t
        bk = b[k]
        if bk != 0.0:
            for r in range(k + 1, min(N - 1, k + kl) + 1):
                b[r] -= B[r, k - r + kl] * bk
    for k in range(N - 1, -1, -1):
        v = b[k]
        for c in range(k + 1, last[k] + 1):
            v -= B[k, c - k + kl] * b[c]
        b[k] = v / B[k, kl]


@njit(cache=True)
def band_ldlt(B, kl, ku):
    """A = U^T D U of a symmetric band matrix without pivoting, in the upper part of B (D on the diagonal).

    Half the work of band_factor. Also for the saddle-point matrices of constraints, since each
    multiplier comes after the coordinates it couples (its pivot is then the Schur complement)
    and its row is scaled like those coordinates. Returns False, with B spoilt, when a pivot is
    tiny: then LU is needed.
    """
    N = B.shape[0]
    big = 0.0
    for k in range(N):
        big = max(big, abs(B[k, kl]))
    for k in range(N):
        d = B[k, kl]
        if not abs(d) > 1e-13 * big:
            return False
        inv = 1.0 / d
        right = min(N - 1, k + ku)
        for r in range(k + 1, right + 1):
            u = B[k, r - k + kl] * inv
            if u != 0.0:
                for c in range(r, right + 1):
                    B[r, c - r + kl] -= u * B[k, c - k + kl]
        for c in range(k + 1, right + 1):
            B[k, c - k + kl] *= inv
    return True


@njit(cache=True)
def band_ldlt_solve(B, kl, ku, b):
    """Solve U^T D U x = b in place with the factor of band_ldlt."""
    N = B.shape[0]
    for k in range(N):
        v = b[k]
        if v != 0.0:
            for c in range(k + 1, min(N - 1, k + ku) + 1):
                b[c] -= B[k, c - k + kl] * v
    for k in range(N):
        b[k] /= B[k, kl]
    for k in range(N - 1, -1, -1):
        v = b[k]
        for c in range(k + 1, min(N - 1, k + ku) + 1):
            v -= B[k, c - k + kl] * b[c]
        b[k] = v


@njit(cache=True)
def band_factor_any(B, kl, ku, piv, last, flat_pos, data):
    """Fill B with the symmetric matrix data and factor it: LDL^T, or LU if LDL^T meets a tiny pivot.

    Returns (0 or the LU's zero-pivot info, whether the factor is LDL^T).
    """
    band_fill(B, flat_pos, data)
    if band_ldlt(B, kl, ku):
        return 0, True
    band_fill(B, flat_pos, data)
    return band_factor(B, kl, ku, piv, last), False


@njit(cache=True)
def band_solve_any(B, kl, ku, piv, last, ldlt, b):
    """Solve in place with the factor of band_factor_any."""
    if ldlt:
        band_ldlt_solve(B, kl, ku, b)
    else:
        band_solve(B, kl, ku, piv, last, b)


@njit(cache=True)
def band_pivot_ratio(B, kl):
    """Smallest over largest |pivot| of the factors."""
    lo, hi = np.inf, 0.0
    for k in range(B.shape[0]):
        v = abs(B[k, kl])
        lo = min(lo, v)
        hi = max(hi, v)
    return lo / hi if hi > 0 else 0.0


class BandedLU:
    """Banded LDL^T (LU with partial pivoting where that fails) of a symmetric matrix with a fixed
    pattern, the unknowns renumbered by `order`; its arrays also serve the compiled Newton loop."""

    name = "banded LDL^T/LU"

    def __init__(self, pattern, order: np.ndarray):
        N = pattern.N
        self.order = order.astype(np.int64)  # order[new] = old
        self.inverse = np.argsort(order)  # inverse[old] = new
        rows = np.repeat(np.arange(N), np.diff(pattern.indptr))
        r, c = self.inverse[rows], self.inverse[pattern.indices]
        self.kl = int(max(0, (r - c).max(initial=0)))
        self.ku = int(max(0, (c - r).max(initial=0)))
        width = 2 * self.kl + self.ku + 1
        self.B = np.zeros((N, width))
        self.flat_pos = (r * width + (c - r + self.kl)).astype(np.int64)
        self.piv = np.zeros(N, dtype=np.int64)
        self.last = np.zeros(N, dtype=np.int64)
        self.work = np.zeros(N)
        self._ldlt = False

    @property
    def bandwidth(self) -> int:
        return self.kl + self.ku + 1

    def factor(self, data: np.ndarray) -> None:
        info, self._ldlt = band_factor_any(self.B, self.kl, self.ku, self.piv, self.last, self.flat_pos, data)
        if info != 0:
            raise SingularMatrixError(f"zero pivot at unknown {int(self.order[info - 1])}")
        ratio = band_pivot_ratio(self.B, self.kl)
        if not ratio > 1e-20:
            raise SingularMatrixError(f"pivot ratio {ratio:.1e}: the matrix is singular to working precision")

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        w = rhs[self.order]
        band_solve_any(self.B, self.kl, self.ku, self.piv, self.last, self._ldlt, w)
        return w[self.inverse]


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
