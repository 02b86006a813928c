"""Banded LDL^T of Newton's matrix, compiled: LU with partial pivoting where LDL^T meets a tiny pivot.

For chains of members the unknowns can be numbered into a narrow band (chain_order), with each
multiplier right after the coordinates it couples, so that LDL^T needs no pivoting. The
half-bandwidths of chains of beams (with and without a method-C joint) are compiled as constants.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.elements import ELEMENT_TYPES
from ancf.linalg.interface import OK, RETRY, SINGULAR, factor, factor_pivoting, solve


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


# Half-bandwidths compiled as constants, which lets LLVM unroll the inner loops (3x faster): that of a
# chain of beam elements, one element's coordinates less one, and one more with a method-C joint
# (chain_order).
_CHAIN = ELEMENT_TYPES[("beam", 2)].coordinates - 1
_CHAIN_C = _CHAIN + 1  # a name, not an expression: a literal argument makes Numba compile for that width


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
    if w == _CHAIN:
        return _ldlt(U, _CHAIN)
    if w == _CHAIN_C:
        return _ldlt(U, _CHAIN_C)
    return _ldlt(U, w)


@njit(cache=True)
def band_ldlt_solve(U, b):
    """Solve in place with the factor of band_ldlt; b has the padding of U (zeros)."""
    w = U.shape[1] - 1
    if w == _CHAIN:
        _ldlt_solve(U, _CHAIN, b)
    elif w == _CHAIN_C:
        _ldlt_solve(U, _CHAIN_C, b)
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
def _norm_1(B):
    """max_k sum_j |A_kj| of the row-band matrix B: the 1-norm of the symmetric matrix."""
    norm = 0.0
    for k in range(B.shape[0]):
        v = 0.0
        for j in range(B.shape[1]):
            v += abs(B[k, j])
        norm = max(norm, v)
    return norm


@njit(cache=True)
def _inverse_norm_1(B, kl, ku, piv, last, x, y):
    """An estimate (from below, usually within a factor 3) of ||A^-1||_1 from the LU factors of the
    symmetric A in B: Hager's method, a few solves (Higham, Accuracy and Stability of Numerical
    Algorithms, 15.3). x and y are work vectors (N,)."""
    N = x.shape[0]
    x[:] = 1.0 / N
    estimate = 0.0
    for it in range(5):
        for i in range(N):  # a loop, not y[:] = x: a slice copy compiles its shape-error message
            y[i] = x[i]
        band_solve(B, kl, ku, piv, last, y)
        new = 0.0
        for i in range(N):
            new += abs(y[i])
        if it > 0 and new <= estimate:
            break
        estimate = new
        for i in range(N):
            y[i] = 1.0 if y[i] >= 0.0 else -1.0
        band_solve(B, kl, ku, piv, last, y)  # A^-T = A^-1
        j = int(np.argmax(np.abs(y)))
        if it > 0 and abs(y[j]) <= y @ x:
            break
        x[:] = 0.0
        x[j] = 1.0
    return estimate


class BandLDLT(NamedTuple):
    """The compiled state of the banded solver: Newton's matrix is assembled straight into U."""

    U: np.ndarray  # (N + w, w + 1) upper band (row i: columns i .. i + w of the renumbered matrix), w zero rows
    storage: np.ndarray  # U viewed flat: where assembly writes
    B: np.ndarray  # (N, 3 w + 1) row band for the LU fallback
    kl: int
    ku: int
    piv: np.ndarray
    last: np.ndarray
    order: np.ndarray  # order[new] = old
    work: np.ndarray  # (N + w,)
    probe: np.ndarray  # (N,) for the condition estimate of the LU fallback
    mode: np.ndarray  # (1,): 1 after LDL^T, 2 after LU


@njit(cache=True, inline="always")
def _ldlt_or_retry(s):
    """LDL^T; RETRY (for LU with pivoting) when it meets a tiny pivot or its pivots spread over 20
    orders of magnitude (a nearly singular leading block that pivoting may avoid)."""
    N = s.B.shape[0]
    if band_ldlt(s.U) and band_pivot_ratio(s.U[:N], 0) > 1e-20:
        s.mode[0] = 1
        return OK
    return RETRY  # U is spoilt: assemble again, then factor_pivoting


@njit(cache=True, inline="always")
def _lu(s):
    """LU with partial pivoting; SINGULAR if a pivot is zero or the condition number exceeds 1e15
    (the fallback is rare: it can afford the estimate's few solves)."""
    band_from_upper(s.U, s.B, s.kl)
    norm = _norm_1(s.B)
    if band_factor(s.B, s.kl, s.ku, s.piv, s.last) != 0:
        return SINGULAR
    N = s.B.shape[0]
    if not norm * _inverse_norm_1(s.B, s.kl, s.ku, s.piv, s.last, s.work[:N], s.probe) < 1e15:
        return SINGULAR
    s.mode[0] = 2
    return OK


@njit(cache=True, inline="always")
def _permuted_solve(s, rhs, x):
    N = s.B.shape[0]
    for i in range(N):
        s.work[i] = rhs[s.order[i]]
    s.work[N:] = 0.0
    band_solve_any(s.U, s.B, s.kl, s.ku, s.piv, s.last, s.mode[0] == 1, s.work)
    for i in range(N):
        x[s.order[i]] = s.work[i]


@factor.register(BandLDLT)
def _factor(state):
    return _ldlt_or_retry(state)


@factor_pivoting.register(BandLDLT)
def _factor_pivoting(state):
    return _lu(state)


@solve.register(BandLDLT)
def _solve(state, rhs, x):
    _permuted_solve(state, rhs, x)


class Banded:
    """The banded solver for a pattern and an order of its unknowns (order[new] = old)."""

    name = "banded"

    def __init__(self, pattern, order: np.ndarray):
        N = pattern.N
        self.order = order.astype(np.int64)
        self.inverse = np.argsort(order)  # inverse[old] = new
        rows = np.repeat(np.arange(N), np.diff(pattern.indptr))
        r, c = self.inverse[rows], self.inverse[pattern.indices]
        self.N = N
        self.w = int(max(0, np.abs(r - c).max(initial=0)))
        self.size = (N + self.w) * (self.w + 1)

    @property
    def bandwidth(self) -> int:
        return 2 * self.w + 1

    @property
    def flops(self) -> int:
        """Floating-point operations of one LDL^T, every column of the band full (counted as the
        sparse solver counts its own)."""
        return self.N * (self.w * self.w + 2 * self.w)

    @property
    def nnz(self) -> int:
        return self.N * (self.w + 1)

    def positions(self, rows, cols) -> np.ndarray:
        """Index in U (flat) of each entry (row, col) on or above the diagonal of the renumbered matrix, else -1."""
        rows, cols = np.broadcast_arrays(np.asarray(rows), np.asarray(cols))
        valid = (rows >= 0) & (cols >= 0)
        r, c = self.inverse[np.maximum(rows, 0)], self.inverse[np.maximum(cols, 0)]
        return np.where(valid & (c >= r), r * (self.w + 1) + (c - r), -1).astype(np.int64)

    def state(self) -> BandLDLT:
        """Fresh compiled state (its own arrays)."""
        N, w = self.N, self.w
        U = np.zeros((N + w, w + 1))
        return BandLDLT(
            U, U.reshape(-1), np.zeros((N, 3 * w + 1)), w, w, np.zeros(N, dtype=np.int64),
            np.zeros(N, dtype=np.int64), self.order, np.zeros(N + w), np.zeros(N), np.zeros(1, dtype=np.int64),
        )  # fmt: skip

    def describe(self) -> str:
        return f"banded LDL^T, half-bandwidth {self.w}"


def chain_order(element_dofs: np.ndarray, constraint_dofs: np.ndarray, n: int) -> np.ndarray:
    """A narrow-band order of the unknowns x = [q (n), lam]: each coordinate by the first and then
    the last element that uses it, each multiplier right after the last coordinate it couples.

    For a chain of elements this is the natural order, except where members meet: at a method-C
    joint the slopes of the ending member come before the shared position, which keeps the band
    two narrower. The multipliers stay behind their coordinates so that LDL^T needs no pivoting,
    and a coordinate that no element uses (a joint's own, with no stiffness or mass) comes right
    behind the multipliers that couple it, whose elimination gives it its pivot.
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
    free = ~np.isfinite(first)  # used by no element
    if not free.any():
        masked = np.where(constraint_dofs >= 0, rank[np.maximum(constraint_dofs, 0)], -1)
        after = masked.max(axis=1, initial=-1) + 0.5 if constraint_dofs.size else np.zeros(0)
        return np.argsort(np.concatenate([rank, after]), kind="stable")
    coupled = np.where(constraint_dofs >= 0, np.maximum(constraint_dofs, 0), 0)
    element_rank = np.where(free, -1.0, rank)
    masked = np.where(constraint_dofs >= 0, element_rank[coupled], -1.0)
    after = masked.max(axis=1, initial=-1) + 0.5
    behind = np.full(n, -np.inf)  # a free coordinate: just behind the last multiplier that couples it
    rows = np.broadcast_to(after[:, None], constraint_dofs.shape)
    np.maximum.at(behind, constraint_dofs[constraint_dofs >= 0], rows[constraint_dofs >= 0] + 0.25)
    return np.argsort(np.concatenate([np.where(free, behind, rank), after]), kind="stable")
