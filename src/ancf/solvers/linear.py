"""Direct solves of Newton's matrix, which may be indefinite (compression, multipliers).

The factorization is chosen once per system: banded LDL^T (compiled; LU with partial pivoting
when LDL^T meets a tiny pivot) when the unknowns can be ordered into a narrow band, as for
chains of members with the multipliers placed next to the coordinates they couple; sparse LU
(SuperLU) otherwise.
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
def _ldlt(U, w):
    """U^T D U of the symmetric band matrix in U (see band_ldlt) for the half-bandwidth w."""
    N = U.shape[0] - w
    diagonal = np.empty(N)
    for k in range(N):
        diagonal[k] = abs(U[k, 0])
    for k in range(N):
        d = U[k, 0]
        scale = diagonal[k]
        if scale == 0.0:  # a multiplier: the scale of its column, l d of the rows above
            for i in range(1, min(w, k) + 1):
                scale = max(scale, abs(U[k - i, i] * U[k - i, 0]))
        if not abs(d) > 1e-13 * scale:
            return False
        inv = 1.0 / d
        for j in range(1, w + 1):
            u = U[k, j] * inv
            for c in range(w + 1 - j):
                U[k + j, c] -= u * U[k, j + c]
        for j in range(1, w + 1):
            U[k, j] *= inv
    return True


@njit(cache=True)
def _ldlt_solve(U, w, b):
    """Solve U^T D U x = b in place (b padded like U) for the half-bandwidth w."""
    N = U.shape[0] - w
    for k in range(N):
        v = b[k]
        for j in range(1, w + 1):
            b[k + j] -= U[k, j] * v
    for k in range(N):
        b[k] /= U[k, 0]
    for k in range(N - 1, -1, -1):
        v = b[k]
        for j in range(1, w + 1):
            v -= U[k, j] * b[k + j]
        b[k] = v


# Half-bandwidths compiled as constants, which lets LLVM unroll the inner loops (3x faster):
# 7 for a chain of nodes with 4 coordinates each, 8 with a method-C joint (chain_order).
@njit(cache=True)
def band_ldlt(U):
    """A = U^T D U without pivoting, in place, of a symmetric band matrix in upper-band storage.

    Row i of U holds A[i, i .. i + w], w = U.shape[1] - 1, and U has w zero rows of padding
    after the N of the matrix. D ends on the diagonal. Also for the saddle-point matrices of
    constraints, since each multiplier comes after the coordinates it couples (its pivot is then
    the Schur complement) and its row is scaled like those coordinates. Returns False, with U
    spoilt, when a pivot is tiny against its row's own diagonal (13 digits lost to elimination;
    for a multiplier, whose diagonal is zero, against its column): then LU is needed. The test is
    per row, so that rows of very different scale (positions and slopes on a fine mesh) do not
    count as tiny.
    """
    w = U.shape[1] - 1
    if w == 7:
        return _ldlt(U, 7)
    if w == 8:
        return _ldlt(U, 8)
    return _ldlt(U, w)


@njit(cache=True)
def band_ldlt_solve(U, b):
    """Solve in place with the factor of band_ldlt; b has the padding of U (zeros)."""
    w = U.shape[1] - 1
    if w == 7:
        _ldlt_solve(U, 7, b)
    elif w == 8:
        _ldlt_solve(U, 8, b)
    else:
        _ldlt_solve(U, w, b)


@njit(cache=True)
def band_from_upper(U, B, kl):
    """The full row-band matrix B of band_factor from the symmetric upper band U."""
    N = B.shape[0]
    w = U.shape[1] - 1
    B[:, :] = 0.0
    for i in range(N):
        for j in range(w + 1):
            if i + j < N:
                B[i, kl + j] = U[i, j]
                B[i + j, kl - j] = U[i, j]


@njit(cache=True)
def band_solve_any(U, B, kl, ku, piv, last, ldlt, b):
    """Solve in place with the LDL^T factor in U or the LU factor in B; b is padded like U."""
    if ldlt:
        band_ldlt_solve(U, b)
    else:
        band_solve(B, kl, ku, piv, last, b[: B.shape[0]])


@njit(cache=True)
def band_pivot_ratio(F, diagonal):
    """Smallest over largest |pivot| of the factors in F (diagonal: the column holding the pivots)."""
    lo, hi = np.inf, 0.0
    for k in range(F.shape[0]):
        v = abs(F[k, diagonal])
        lo = min(lo, v)
        hi = max(hi, v)
    return lo / hi if hi > 0 else 0.0


@njit(cache=True)
def _fill(F, positions, data):
    """Scatter CSR data into the band array F (zeroed first); positions < 0 are dropped."""
    F[:, :] = 0.0
    flat = F.ravel()
    for p in range(data.shape[0]):
        if positions[p] >= 0:
            flat[positions[p]] += data[p]


class BandedLU:
    """Banded LDL^T (LU with partial pivoting where that fails) of a symmetric matrix with a fixed
    pattern, the unknowns renumbered by `order`; its arrays also serve the compiled Newton loop.

    The matrix lives in U, its upper band (row i: columns i .. i + w of the renumbered matrix,
    w padding rows); upper_pos maps each entry of the pattern's data array to its place in U
    (-1 for the lower triangle), so that assembly can write straight into U.
    """

    name = "banded LDL^T/LU"

    def __init__(self, pattern, order: np.ndarray):
        N = pattern.N
        self.order = order.astype(np.int64)  # order[new] = old
        self.inverse = np.argsort(order)  # inverse[old] = new
        rows = np.repeat(np.arange(N), np.diff(pattern.indptr))
        r, c = self.inverse[rows], self.inverse[pattern.indices]
        self.kl = self.ku = w = int(max(0, np.abs(r - c).max(initial=0)))
        self.U = np.zeros((N + w, w + 1))
        self.upper_pos = np.where(c >= r, r * (w + 1) + (c - r), -1).astype(np.int64)
        self.B = np.zeros((N, 3 * w + 1))
        self.piv = np.zeros(N, dtype=np.int64)
        self.last = np.zeros(N, dtype=np.int64)
        self.work = np.zeros(N + w)
        self._ldlt = False

    @property
    def bandwidth(self) -> int:
        return self.kl + self.ku + 1

    def factor(self, data: np.ndarray) -> None:
        _fill(self.U, self.upper_pos, data)
        self._ldlt, info = band_ldlt(self.U), 0
        if not self._ldlt:
            _fill(self.U, self.upper_pos, data)  # the failed LDL^T spoilt U
            band_from_upper(self.U, self.B, self.kl)
            info = band_factor(self.B, self.kl, self.ku, self.piv, self.last)
        if info != 0:
            raise SingularMatrixError(f"zero pivot at unknown {int(self.order[info - 1])}")
        ratio = band_pivot_ratio(self.U[: self.B.shape[0]], 0) if self._ldlt else band_pivot_ratio(self.B, self.kl)
        if not ratio > 1e-20:
            raise SingularMatrixError(f"pivot ratio {ratio:.1e}: the matrix is singular to working precision")

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        w = self.work
        w[: rhs.shape[0]] = rhs[self.order]
        w[rhs.shape[0] :] = 0.0
        band_solve_any(self.U, self.B, self.kl, self.ku, self.piv, self.last, self._ldlt, w)
        return w[: rhs.shape[0]][self.inverse]


def chain_order(element_dofs: np.ndarray, constraint_dofs: np.ndarray, n: int) -> np.ndarray:
    """A narrow-band order of the unknowns x = [q (n), lam]: each coordinate by the first and then
    the last element that uses it, each multiplier right after the last coordinate it couples.

    For a chain of elements this is the natural order, except where members meet: at a method-C
    joint the slopes of the ending member come before the shared position, which keeps the band
    two narrower. The multipliers stay behind their coordinates so that LDL^T needs no pivoting.
    """
    first = np.full(n, np.inf)
    last = np.full(n, np.inf)
    elements = np.broadcast_to(np.arange(element_dofs.shape[0])[:, None], element_dofs.shape)
    used = element_dofs >= 0
    np.minimum.at(first, element_dofs[used], elements[used])
    last[np.isfinite(first)] = -np.inf
    np.maximum.at(last, element_dofs[used], elements[used])
    coordinates = np.lexsort((np.arange(n), last, first))  # by first, then last element, then number
    rank = np.empty(n)
    rank[coordinates] = np.arange(n)
    after = rank[constraint_dofs].max(axis=1, initial=-1) + 0.5 if constraint_dofs.size else np.zeros(0)
    return np.argsort(np.concatenate([rank, after]), kind="stable")


def choose_solver(system, kind: str = "auto"):
    """For the pattern of `system` (a System): banded LDL^T/LU if chain_order gives a band of at
    most MAX_BANDWIDTH, else sparse LU."""
    from ancf.joints import constraint_dofs

    if kind not in ("auto", "banded", "sparse"):
        raise ValueError(f"linear solver must be 'auto', 'banded' or 'sparse', got {kind!r}")
    if kind == "sparse":
        return SparseLU(system.pattern)
    order = chain_order(system.assembler.element_dofs, constraint_dofs(system.cmap), system.n)
    banded = BandedLU(system.pattern, order)
    if kind == "banded" or banded.kl + banded.ku <= MAX_BANDWIDTH:
        return banded
    return SparseLU(system.pattern)
