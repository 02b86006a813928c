"""Supernodal multifrontal LDL^T, compiled, for Newton's matrix of structures that are not chains.

The unknowns are ordered by nested dissection of the graph of their groups (the unknowns of a
node or of a joint, its multipliers last), so that LDL^T needs no pivoting: a multiplier's pivot is
the Schur complement of the coordinates it couples, eliminated before it. All symbolic work
(order, elimination tree, supernodes, the row structure of L, the storage of its values, the
work arrays) is done once per pattern by `analyze`; `ldlt` and `ldlt_solve` are compiled functions
that allocate nothing, so that a compiled Newton loop can call them. The matrix is assembled
straight into the factor's storage through `positions`.

L is stored by supernodes (contiguous columns with the same rows below their diagonal block):
the nrow x ncol block of supernode s, column-major, holds its columns at all its rows (the upper
triangle of the diagonal block unused, D on its diagonal). The factorization is multifrontal: each
supernode adds its children's update matrices into its block and into its own update matrix,
factors its block and subtracts L_s D_s L_s^T from its update matrix, for its parent.

Loops that LLVM is to vectorize run from 0 over views, or over unsigned offsets into one array:
a signed index may be negative, which wraps around, and that keeps LLVM from vectorizing.
"""

from typing import NamedTuple

import numpy as np
import pymetis
import scipy.sparse as sp
from numba import njit

from ancf.linalg.interface import OK, PERTURBED, SINGULAR, factor, factor_pivoting, solve

# A pivot at most TINY times the largest |entry| of its row and column in the matrix (13 digits
# lost to elimination; for a multiplier, whose diagonal is zero, against its coupling entries) is
# replaced by that bound with its sign: the static pivot perturbation of PARDISO.
TINY = 1e-13

# Relaxed amalgamation: a supernode is merged into the one after it while the merged supernode has
# at most RELAX_COLUMNS[i] columns and a fraction of explicit zeros below RELAX_ZEROS[i] for some i.
# Tuned on frame matrices (6 to 24 bays): a merge saves loop overhead, its zeros cost flops and
# stores; beyond these fractions the zeros cost more (CHOLMOD's 16 columns at 80 % is 5-10 % slower).
RELAX_COLUMNS = (4, 8, 16, 1 << 62)
RELAX_ZEROS = (1.0, 0.4, 0.2, 0.05)

FAST = {"nsz", "arcp", "contract", "reassoc"}  # no "nnan"/"ninf": the pivot test must see NaN
ABS = np.int64(0x7FFFFFFFFFFFFFFF)  # the bits of a float64 but its sign


class SupernodalFactor(NamedTuple):
    """Symbolic analysis, storage and work arrays of the LDL^T of one pattern and order."""

    N: int
    order: np.ndarray  # order[new] = old
    inverse: np.ndarray  # inverse[old] = new
    first: np.ndarray  # supernode s holds the columns first[s] .. first[s + 1] - 1
    row_ptr: np.ndarray  # the rows of supernode s are rows[row_ptr[s] : row_ptr[s + 1]], sorted
    rows: np.ndarray
    relative: np.ndarray  # for each row of the update matrix of s, its place in its parent's rows
    child_ptr: np.ndarray  # the children of supernode s are children[child_ptr[s] : child_ptr[s + 1]]
    children: np.ndarray
    value_ptr: np.ndarray  # the block of supernode s starts at values[value_ptr[s]]
    update_ptr: np.ndarray  # its update matrix (nrow - ncol square, column-major), at stack[update_ptr[s]]
    values: np.ndarray  # the matrix, assembled through positions(), then L and D
    stack: np.ndarray  # the update matrices waiting for their parent, on two stacks
    scale: np.ndarray  # (N,) the largest |entry| of each row and column of the matrix
    work: np.ndarray  # (N,) the right-hand side in the new numbering
    gather: np.ndarray  # (max rows,) the rows of a supernode's right-hand side below its columns
    row_max: np.ndarray  # (max rows,) int64: the largest |entry| of each row of a block, its bits
    pivots: np.ndarray  # (max columns,) D of the supernode being factored
    coefficients: np.ndarray  # (4 max columns,) four rows of L D in the update kernel
    nnz: int  # nonzeros of L with the diagonal, without the zeros of amalgamation
    flops: int  # floating-point operations of one factorization (without those zeros)
    storage: np.ndarray  # values itself: where assembly writes (ancf.linalg.interface)
    perturbed: np.ndarray  # (1,) int64: pivots replaced by the factorizations so far


def nested_dissection(
    indptr: np.ndarray, indices: np.ndarray, N: int, groups: np.ndarray, last: np.ndarray | None = None
) -> np.ndarray:
    """A fill-reducing order (order[new] = old) of the unknowns of the symmetric CSR pattern: METIS
    nested dissection of the graph of the groups, weighted by their sizes; each group's unknowns
    in increasing index, so that its multipliers come after the coordinates they couple, but the
    unknowns marked `last` (a joint's own coordinates, which their multipliers give their pivot) at
    the group's end."""
    labels, group = np.unique(np.asarray(groups), return_inverse=True)
    G = labels.shape[0]
    if G <= 1:
        return np.arange(N, dtype=np.int64)
    # the groups' graph: P^T A P with P (N x G) the groups' indicator, its entries counts
    pattern = sp.csr_matrix((np.ones(indices.shape[0], dtype=np.int32), indices, indptr), shape=(N, N))
    P = sp.csr_matrix((np.ones(N, dtype=np.int32), group, np.arange(N + 1)), shape=(N, G))
    Q = (P.T @ pattern @ P).tocsr()
    rows = np.repeat(np.arange(G), np.diff(Q.indptr))
    coupled = Q.indices != rows
    adj_starts = np.zeros(G + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows[coupled], minlength=G), out=adj_starts[1:])
    graph = pymetis.CSRAdjacency(adj_starts=adj_starts, adjacent=Q.indices[coupled].astype(np.int64))
    perm, _ = pymetis.nested_dissection(graph, vweights=np.bincount(group, minlength=G))
    rank = np.empty(G, dtype=np.int64)
    rank[np.asarray(perm, dtype=np.int64)] = np.arange(G)
    if last is None or not last.any():
        return np.argsort(rank[group], kind="stable").astype(np.int64)
    return np.lexsort((np.arange(N), last, rank[group])).astype(np.int64)


@njit(cache=True)
def _etree(indptr, indices, order, inverse):
    """Parent of each column in the elimination tree of the reordered pattern (-1: a root)."""
    N = order.shape[0]
    parent = np.full(N, -1, dtype=np.int64)
    ancestor = np.full(N, -1, dtype=np.int64)  # path-compressed: a known ancestor of each column
    for j in range(N):
        old = order[j]
        for p in range(indptr[old], indptr[old + 1]):
            i = inverse[indices[p]]
            while i != -1 and i < j:
                up = ancestor[i]
                ancestor[i] = j
                if up == -1:
                    parent[i] = j
                i = up
    return parent


@njit(cache=True)
def _postorder(parent):
    """The columns in a postorder of the forest (children in increasing order, before their parent)."""
    N = parent.shape[0]
    head = np.full(N, -1, dtype=np.int64)
    sibling = np.full(N, -1, dtype=np.int64)
    for j in range(N - 1, -1, -1):  # linked lists of children, in increasing order
        if parent[j] != -1:
            sibling[j] = head[parent[j]]
            head[parent[j]] = j
    post = np.empty(N, dtype=np.int64)
    stack = np.empty(N, dtype=np.int64)
    k = 0
    for root in range(N):
        if parent[root] != -1:
            continue
        top = 0
        stack[0] = root
        while top >= 0:
            j = stack[top]
            child = head[j]
            if child == -1:
                post[k] = j
                k += 1
                top -= 1
            else:
                head[j] = sibling[child]
                top += 1
                stack[top] = child
    return post


@njit(cache=True)
def _column_counts(indptr, indices, order, inverse, parent):
    """Nonzeros of each column of L with its diagonal, for a postordered elimination tree
    (Gilbert, Ng & Peyton's skeleton-matrix algorithm, as cs_counts of CSparse)."""
    N = parent.shape[0]
    first = np.full(N, -1, dtype=np.int64)  # first descendant of each column
    max_first = np.full(N, -1, dtype=np.int64)
    prev_leaf = np.full(N, -1, dtype=np.int64)
    ancestor = np.arange(N)
    delta = np.zeros(N, dtype=np.int64)
    for k in range(N):
        delta[k] = 1 if first[k] == -1 else 0  # a leaf
        j = k
        while j != -1 and first[j] == -1:
            first[j] = k
            j = parent[j]
    for j in range(N):
        if parent[j] != -1:
            delta[parent[j]] -= 1
        old = order[j]
        for p in range(indptr[old], indptr[old + 1]):
            i = inverse[indices[p]]
            if i <= j or first[j] <= max_first[i]:
                continue  # j is not a leaf of row i's subtree
            max_first[i] = first[j]
            previous = prev_leaf[i]
            prev_leaf[i] = j
            delta[j] += 1
            if previous != -1:  # not the first leaf: the overlap at the least common ancestor
                q = previous
                while q != ancestor[q]:
                    q = ancestor[q]
                s = previous
                while s != q:
                    up = ancestor[s]
                    ancestor[s] = q
                    s = up
                delta[q] -= 1
        if parent[j] != -1:
            ancestor[j] = parent[j]
    for j in range(N):
        if parent[j] != -1:
            delta[parent[j]] += delta[j]
    return delta


@njit(cache=True)
def _supernodes(parent, counts, relax_columns, relax_zeros):
    """First column of each supernode (and N): fundamental supernodes (each column's parent is
    the next one, with one row less), merged by relaxed amalgamation.

    Going down the postorder, supernode s joins the merged supernode that starts right after it if
    its parent is in there: the last child of its first supernode, or a sibling of one of them that
    is a leaf (so its columns adjoin too). Then its rows are its columns and those of the merged one.
    """
    N = parent.shape[0]
    if N == 0:
        return np.zeros(1, dtype=np.int64)
    starts = [0]
    for j in range(1, N):
        if not (parent[j - 1] == j and counts[j - 1] == counts[j] + 1):
            starts.append(j)
    starts.append(N)
    n = len(starts) - 1
    start = np.array(starts, dtype=np.int64)
    columns = np.diff(start)
    rows = counts[start[:n]]
    exact = np.zeros(n, dtype=np.int64)  # nonzeros of the columns, without amalgamation zeros
    for s in range(n):
        exact[s] = columns[s] * rows[s] - columns[s] * (columns[s] - 1) // 2
    kept = np.ones(n + 1, dtype=np.bool_)  # supernode s starts a merged supernode
    end = start[1:] - 1  # the last column of the merged supernode that starts at start[s]
    for s in range(n - 2, -1, -1):
        p = parent[start[s + 1] - 1]
        if p == -1 or p > end[s + 1]:
            continue  # its parent is not in the merged supernode after it
        c = columns[s] + columns[s + 1]
        r = columns[s] + rows[s + 1]
        stored = c * r - c * (c - 1) // 2
        nonzeros = exact[s] + exact[s + 1]
        zeros = (stored - nonzeros) / stored
        for i in range(relax_columns.shape[0]):
            if c <= relax_columns[i] and zeros < relax_zeros[i]:
                kept[s + 1] = False
                columns[s], rows[s], exact[s], end[s] = c, r, nonzeros, end[s + 1]
                break
    return start[kept]


@njit(cache=True)
def _structure(indptr, indices, order, inverse, parent, first):
    """The sorted rows of each supernode, the places of its update rows in its parent's rows, its
    children, the offsets of its block, and the size of the update stack."""
    N = order.shape[0]
    n = first.shape[0] - 1
    owner = np.empty(N, dtype=np.int64)
    for s in range(n):
        owner[first[s] : first[s + 1]] = s
    sparent = np.full(n, -1, dtype=np.int64)
    child_count = np.zeros(n + 1, dtype=np.int64)
    for s in range(n):
        p = parent[first[s + 1] - 1]
        if p != -1:
            sparent[s] = owner[p]
            child_count[owner[p] + 1] += 1
    child_ptr = np.cumsum(child_count)
    children = np.empty(max(n - 1, 0), dtype=np.int64)
    fill = child_ptr[:n].copy()
    for s in range(n):  # in increasing order, as the postorder processes them
        if sparent[s] != -1:
            children[fill[sparent[s]]] = s
            fill[sparent[s]] += 1
    mark = np.full(N, -1, dtype=np.int64)
    place = np.empty(N, dtype=np.int64)
    row_ptr = np.zeros(n + 1, dtype=np.int64)
    rows = np.empty(0, dtype=np.int64)  # grown by doubling
    below = np.empty(N, dtype=np.int64)
    for s in range(n):
        f, last = first[s], first[s + 1] - 1
        m = 0
        for j in range(f, last + 1):
            old = order[j]
            for p in range(indptr[old], indptr[old + 1]):
                i = inverse[indices[p]]
                if i > last and mark[i] != s:
                    mark[i] = s
                    below[m] = i
                    m += 1
        for c in children[child_ptr[s] : child_ptr[s + 1]]:
            for p in range(row_ptr[c] + first[c + 1] - first[c], row_ptr[c + 1]):
                i = rows[p]
                if i > last and mark[i] != s:
                    mark[i] = s
                    below[m] = i
                    m += 1
        nrow = last + 1 - f + m
        start = row_ptr[s]
        row_ptr[s + 1] = start + nrow
        if row_ptr[s + 1] > rows.shape[0]:
            grown = np.empty(max(2 * rows.shape[0], row_ptr[s + 1], 1024), dtype=np.int64)
            grown[:start] = rows[:start]
            rows = grown
        rows[start : start + last + 1 - f] = np.arange(f, last + 1)
        rows[start + last + 1 - f : start + nrow] = np.sort(below[:m])
    rows = rows[: row_ptr[n]].copy()
    relative = np.full(row_ptr[n], -1, dtype=np.int64)
    for s in range(n):
        for k in range(row_ptr[s + 1] - row_ptr[s]):
            place[rows[row_ptr[s] + k]] = k
        for c in children[child_ptr[s] : child_ptr[s + 1]]:
            for p in range(row_ptr[c] + first[c + 1] - first[c], row_ptr[c + 1]):
                relative[p] = place[rows[p]]
    # The update matrices on two stacks at the ends of one array, by the parity of their depth in
    # the tree: a supernode's children's are then on top of one stack while its own goes on top
    # of the other, and nothing has to be moved down when the children's are used up.
    depth = np.zeros(n, dtype=np.int64)
    for s in range(n - 1, -1, -1):
        if sparent[s] != -1:
            depth[s] = depth[sparent[s]] + 1
    value_ptr = np.zeros(n + 1, dtype=np.int64)
    update_ptr = np.zeros(n, dtype=np.int64)
    height = np.zeros(2, dtype=np.int64)
    peak = 0
    for s in range(n):
        ncol = first[s + 1] - first[s]
        nrow = row_ptr[s + 1] - row_ptr[s]
        value_ptr[s + 1] = value_ptr[s] + nrow * ncol
        side = depth[s] % 2
        update_ptr[s] = height[side] if side == 0 else -height[side] - (nrow - ncol) ** 2
        height[side] += (nrow - ncol) ** 2
        peak = max(peak, height[0] + height[1])
        for c in children[child_ptr[s] : child_ptr[s + 1]]:
            height[1 - side] -= (row_ptr[c + 1] - row_ptr[c] - (first[c + 1] - first[c])) ** 2
    for s in range(n):
        if depth[s] % 2 == 1:
            update_ptr[s] += peak  # from the end of the array
    return row_ptr, rows, relative, child_ptr, children, value_ptr, update_ptr, peak


def analyze(
    indptr: np.ndarray, indices: np.ndarray, order: np.ndarray, relax: tuple = (RELAX_COLUMNS, RELAX_ZEROS)
) -> SupernodalFactor:
    """The symbolic LDL^T of the symmetric CSR pattern (both triangles) in the order `order`
    (order[new] = old), postordered: supernodes (amalgamated by `relax`, see RELAX_COLUMNS), rows,
    storage and work arrays."""
    indptr = np.asarray(indptr, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    order = np.asarray(order, dtype=np.int64)
    N = order.shape[0]
    inverse = np.argsort(order)
    parent = _etree(indptr, indices, order, inverse)
    post = _postorder(parent)  # the same fill and pivots, with each subtree's columns contiguous
    rank = np.argsort(post)
    parent = np.where(parent[post] >= 0, rank[parent[post]], -1)
    order = order[post]
    inverse = np.argsort(order)
    counts = _column_counts(indptr, indices, order, inverse, parent)
    first = _supernodes(parent, counts, np.array(relax[0], dtype=np.int64), np.array(relax[1], dtype=np.float64))
    row_ptr, rows, relative, child_ptr, children, value_ptr, update_ptr, peak = _structure(
        indptr, indices, order, inverse, parent, first
    )
    nrow = np.diff(row_ptr).max(initial=0)
    ncol = np.diff(first).max(initial=0)
    below = counts - 1
    values = np.zeros(value_ptr[-1])
    return SupernodalFactor(
        N=N,
        order=order,
        inverse=inverse,
        first=first,
        row_ptr=row_ptr,
        rows=rows,
        relative=relative,
        child_ptr=child_ptr,
        children=children,
        value_ptr=value_ptr,
        update_ptr=update_ptr,
        values=values,
        stack=np.zeros(peak),
        scale=np.zeros(N),
        work=np.zeros(N),
        gather=np.zeros(nrow),
        row_max=np.zeros(nrow, dtype=np.int64),
        pivots=np.zeros(ncol),
        coefficients=np.zeros(4 * ncol),
        nnz=int(counts.sum()),
        flops=int((below * below + 2 * below).sum()),
        storage=values,
        perturbed=np.zeros(1, dtype=np.int64),
    )


def positions(F: SupernodalFactor, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Index into F.values of each matrix entry (row, col), in the original numbering, where its
    value is to be added; -1 for the other triangle (of the reordered matrix), for entries outside
    the pattern of L and for negative rows or columns. Of (i, j) and (j, i) exactly one has a place."""
    rows, cols = np.broadcast_arrays(np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64))
    valid = (rows >= 0) & (cols >= 0) & (rows < F.N) & (cols < F.N)
    i = F.inverse[np.where(valid, rows, 0)]
    j = F.inverse[np.where(valid, cols, 0)]
    valid &= i >= j
    s = np.searchsorted(F.first, j, side="right") - 1
    n = F.first.shape[0] - 1
    keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(F.row_ptr)) * F.N + F.rows  # sorted
    key = s * F.N + i
    p = np.minimum(np.searchsorted(keys, key), keys.shape[0] - 1)
    valid &= keys[p] == key
    nrow = F.row_ptr[s + 1] - F.row_ptr[s]
    pos = F.value_ptr[s] + (j - F.first[s]) * nrow + (p - F.row_ptr[s])
    return np.where(valid, pos, -1)


@njit(cache=True, fastmath=FAST)
def _update(src, s0, lds, K, pivots, coefficients, r0, m, nc, dst, d0, ldd):
    """dst[i, j] -= sum_k src[r0 + i, k] pivots[k] src[r0 + j, k] for j < nc, j <= i < m: a rank-K
    update of a lower trapezoid; column-major blocks at s0 (leading dimension lds) and d0 (ldd).

    Four target columns at a time, each from row j of the first: the three entries above the
    diagonal that this adds to lie in unused storage.
    """
    j = 0
    while j + 4 <= nc:
        for k in range(K):  # rows j .. j + 3 of L D
            p = src[s0 + k * lds + r0 + j : s0 + k * lds + r0 + j + 4]
            d = pivots[k]
            coefficients[4 * k] = p[0] * d
            coefficients[4 * k + 1] = p[1] * d
            coefficients[4 * k + 2] = p[2] * d
            coefficients[4 * k + 3] = p[3] * d
        n = m - j
        t = d0 + j * ldd + j
        c0, c1, c2, c3 = (
            dst[t : t + n],
            dst[t + ldd : t + ldd + n],
            dst[t + 2 * ldd : t + 2 * ldd + n],
            dst[t + 3 * ldd : t + 3 * ldd + n],
        )
        k = 0
        while k + 4 <= K:
            a = s0 + k * lds + r0 + j
            a0, a1, a2, a3 = (
                src[a : a + n],
                src[a + lds : a + lds + n],
                src[a + 2 * lds : a + 2 * lds + n],
                src[a + 3 * lds : a + 3 * lds + n],
            )
            w = coefficients[4 * k : 4 * k + 16]
            w0, w1, w2, w3, w4, w5, w6, w7 = w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]
            w8, w9, w10, w11, w12, w13, w14, w15 = w[8], w[9], w[10], w[11], w[12], w[13], w[14], w[15]
            for i in range(n):
                x0, x1, x2, x3 = a0[i], a1[i], a2[i], a3[i]
                c0[i] -= x0 * w0 + x1 * w4 + x2 * w8 + x3 * w12
                c1[i] -= x0 * w1 + x1 * w5 + x2 * w9 + x3 * w13
                c2[i] -= x0 * w2 + x1 * w6 + x2 * w10 + x3 * w14
                c3[i] -= x0 * w3 + x1 * w7 + x2 * w11 + x3 * w15
            k += 4
        while k < K:
            a = s0 + k * lds + r0 + j
            a0 = src[a : a + n]
            w0, w1, w2, w3 = (
                coefficients[4 * k],
                coefficients[4 * k + 1],
                coefficients[4 * k + 2],
                coefficients[4 * k + 3],
            )
            for i in range(n):
                x0 = a0[i]
                c0[i] -= x0 * w0
                c1[i] -= x0 * w1
                c2[i] -= x0 * w2
                c3[i] -= x0 * w3
            k += 1
        j += 4
    while j < nc:  # the last columns one at a time
        for k in range(K):
            coefficients[k] = src[s0 + k * lds + r0 + j] * pivots[k]
        n = m - j
        t = d0 + j * ldd + j
        c0 = dst[t : t + n]
        k = 0
        while k + 4 <= K:
            a = s0 + k * lds + r0 + j
            a0, a1, a2, a3 = (
                src[a : a + n],
                src[a + lds : a + lds + n],
                src[a + 2 * lds : a + 2 * lds + n],
                src[a + 3 * lds : a + 3 * lds + n],
            )
            w0, w1, w2, w3 = coefficients[k], coefficients[k + 1], coefficients[k + 2], coefficients[k + 3]
            for i in range(n):
                c0[i] -= a0[i] * w0 + a1[i] * w1 + a2[i] * w2 + a3[i] * w3
            k += 4
        while k < K:
            a0 = src[s0 + k * lds + r0 + j : s0 + k * lds + r0 + j + n]
            w0 = coefficients[k]
            for i in range(n):
                c0[i] -= a0[i] * w0
            k += 1
        j += 1


@njit(cache=True)
def _block_scale(bits, off, nrow, ncol, row_max, scale):
    """row_max[:nrow]: the largest |entry| of each row of the nrow x ncol block at off (its lower
    trapezoid); scale[:ncol] raised to the largest of each column. On the bit patterns of the values
    (bits: viewed as int64), whose sign bit cleared orders like |x| (NaN above inf): LLVM vectorizes
    integer maxima, not floating-point ones."""
    row_max[:nrow] = 0
    for j in range(ncol):
        col = np.uint64(off + j * nrow)
        big = 0
        for i in range(np.uint64(j), np.uint64(nrow)):  # unsigned: no wraparound of negative indices
            a = bits[col + i] & ABS
            big = max(big, a)
            row_max[i] = max(row_max[i], a)
        scale[j] = max(scale[j], big)


@njit(cache=True, fastmath=FAST)
def _pivot(d, scale):
    """The pivot d, or TINY * scale with the sign of d if |d| is not above that (1 if scale is 0);
    NaN stays NaN."""
    bound = TINY * scale
    if not abs(d) <= bound:
        return d
    return (-bound if d < 0.0 else bound) if bound > 0.0 else 1.0


@njit(cache=True, fastmath=FAST)
def _columns4(values, a, lda, n, pivots, k, scale, g):
    """LDL^T of four columns already updated for those left of them: the n x 4 block at values[a]
    (leading dimension lda) from its diagonal down, its 4 x 4 diagonal block unrolled, then the rows
    below it in one pass; their pivots go to pivots[k:], their scales are scale[g:]. Returns the
    number of pivots perturbed, or -1 if one is not finite. (Offsets, not views: a view passed to a
    call costs two atomic reference counts.)"""
    a00, a10, a20, a30 = values[a], values[a + 1], values[a + 2], values[a + 3]
    a11, a21, a31 = values[a + lda + 1], values[a + lda + 2], values[a + lda + 3]
    a22, a32, a33 = values[a + 2 * lda + 2], values[a + 2 * lda + 3], values[a + 3 * lda + 3]
    d0 = _pivot(a00, scale[g])
    u0 = 1.0 / d0
    l10, l20, l30 = a10 * u0, a20 * u0, a30 * u0
    a11 -= l10 * a10
    a21 -= l20 * a10
    a31 -= l30 * a10
    d1 = _pivot(a11, scale[g + 1])
    u1 = 1.0 / d1
    l21, l31 = a21 * u1, a31 * u1
    a22 -= l20 * a20 + l21 * a21
    a32 -= l30 * a20 + l31 * a21
    d2 = _pivot(a22, scale[g + 2])
    u2 = 1.0 / d2
    l32 = a32 * u2
    a33 -= l30 * a30 + l31 * a31 + l32 * a32
    d3 = _pivot(a33, scale[g + 3])
    u3 = 1.0 / d3
    if not (abs(d0) < np.inf and abs(d1) < np.inf and abs(d2) < np.inf and abs(d3) < np.inf):
        return -1
    values[a], values[a + 1], values[a + 2], values[a + 3] = d0, l10, l20, l30
    values[a + lda + 1], values[a + lda + 2], values[a + lda + 3] = d1, l21, l31
    values[a + 2 * lda + 2], values[a + 2 * lda + 3], values[a + 3 * lda + 3] = d2, l32, d3
    pivots[k], pivots[k + 1], pivots[k + 2], pivots[k + 3] = d0, d1, d2, d3
    # each row below: a solve with the transposed L D of the diagonal block; unsigned offsets into
    # one array, which LLVM vectorizes (views of it here, it would not: too many to tell apart)
    c0, c1, c2, c3 = np.uint64(a + 4), np.uint64(a + lda + 4), np.uint64(a + 2 * lda + 4), np.uint64(a + 3 * lda + 4)
    for i in range(np.uint64(n - 4)):
        x0 = values[c0 + i] * u0
        x1 = (values[c1 + i] - x0 * a10) * u1
        x2 = (values[c2 + i] - x0 * a20 - x1 * a21) * u2
        values[c3 + i] = (values[c3 + i] - x0 * a30 - x1 * a31 - x2 * a32) * u3
        values[c0 + i] = x0
        values[c1 + i] = x1
        values[c2 + i] = x2
    return (d0 != a00) + (d1 != a11) + (d2 != a22) + (d3 != a33)


@njit(cache=True, fastmath=FAST)
def _columns(values, a, lda, n, w, pivots, first, scale, g):
    """_columns4 for w columns, by rank-1 updates; their pivots go to pivots[first:]."""
    perturbed = 0
    for k in range(w):
        ck = a + k * lda
        d = _pivot(values[ck + k], scale[g + k])
        if not abs(d) < np.inf:
            return -1
        perturbed += d != values[ck + k]
        values[ck + k] = pivots[first + k] = d
        inv = 1.0 / d
        for j in range(k + 1, w):
            ljk = values[ck + j] * inv
            cj = values[a + j * lda + j : a + j * lda + n]
            ck_j = values[ck + j : ck + n]
            for i in range(n - j):
                cj[i] -= ck_j[i] * ljk
        below = values[ck + k + 1 : ck + n]
        for i in range(n - k - 1):
            below[i] *= inv
    return perturbed


@njit(cache=True, fastmath=FAST)
def ldlt(F):
    """LDL^T in place of the matrix assembled in F.values (zeros where it has none), without
    pivoting; a pivot at most TINY times its row's and column's largest |entry| is replaced by that
    bound with its sign (by 1 if the row is empty). Returns (status, perturbed): status 1 if a pivot
    is not finite (NaN or inf in the matrix), else 0; perturbed, the number of pivots replaced."""
    values, stack, scale, rows, relative = F.values, F.stack, F.scale, F.rows, F.relative
    row_max, pivots, coefficients = F.row_max, F.pivots, F.coefficients
    bits, scale_bits = values.view(np.int64), scale.view(np.int64)
    scale[:] = 0.0
    perturbed = 0
    for s in range(F.first.shape[0] - 1):
        f = F.first[s]
        ncol = F.first[s + 1] - f
        r = F.row_ptr[s]
        nrow = F.row_ptr[s + 1] - r
        m = nrow - ncol
        off = F.value_ptr[s]
        cb = F.update_ptr[s]
        # the scale of the rows and columns from the matrix's entries, before any update comes in
        _block_scale(bits, off, nrow, ncol, row_max, scale_bits[f : f + ncol])
        for i in range(nrow):
            scale_bits[rows[r + i]] = max(scale_bits[rows[r + i]], row_max[i])
        # the children's update matrices added into the block and into this supernode's own
        stack[cb : cb + m * m] = 0.0
        for c in F.children[F.child_ptr[s] : F.child_ptr[s + 1]]:
            rel = F.row_ptr[c] + F.first[c + 1] - F.first[c]
            mc = F.row_ptr[c + 1] - rel
            q = F.update_ptr[c]
            for j in range(mc):
                t = relative[rel + j]
                if t < ncol:
                    target, start = values, off + t * nrow
                else:
                    target, start = stack, cb + (t - ncol) * m - ncol
                column = np.uint64(q + j * mc)
                for i in range(np.uint64(j), np.uint64(mc)):
                    target[np.uint64(start + relative[rel + i])] += stack[column + i]
        # the block, four columns at a time: the update from the columns left of them, then
        # their LDL^T
        for j0 in range(0, ncol, 4):
            j1 = min(j0 + 4, ncol)
            a = off + j0 * nrow + j0
            if j0 > 0:
                _update(values, off, nrow, j0, pivots, coefficients, j0, nrow - j0, j1 - j0, values, a, nrow)
            if j1 - j0 == 4:
                p = _columns4(values, a, nrow, nrow - j0, pivots, j0, scale, f + j0)
            else:
                p = _columns(values, a, nrow, nrow - j0, j1 - j0, pivots, j0, scale, f + j0)
            if p < 0:
                return 1, perturbed
            perturbed += p
        if m > 0:
            _update(values, off, nrow, ncol, pivots, coefficients, ncol, m, m, stack, cb, m)
    return 0, perturbed


@njit(cache=True, fastmath=FAST)
def ldlt_solve(F, b):
    """Solve L D L^T x = b in place with the factor of `ldlt`; b in the original numbering.

    The rows of a supernode below its columns are gathered into (forward: scattered from) a dense
    vector, which its columns multiply four at a time; unsigned offsets into the value array let
    LLVM vectorize those loops."""
    x, t, values, rows = F.work, F.gather, F.values, F.rows
    n = F.first.shape[0] - 1
    for k in range(F.N):
        x[k] = b[F.order[k]]
    for s in range(n):  # D L^T x = y: L y = b, the pivots divided out as each column is done
        f, ncol, r, off = F.first[s], F.first[s + 1] - F.first[s], F.row_ptr[s], F.value_ptr[s]
        nrow = F.row_ptr[s + 1] - r
        m = np.uint64(nrow - ncol)
        for j in range(ncol):
            xj = x[f + j]
            for i in range(j + 1, ncol):
                x[f + i] -= values[off + j * nrow + i] * xj
        t[:m] = 0.0
        j = 0
        while j < ncol:
            c0 = np.uint64(off + j * nrow + ncol)
            if j + 4 <= ncol:
                c1, c2, c3 = c0 + np.uint64(nrow), c0 + np.uint64(2 * nrow), c0 + np.uint64(3 * nrow)
                x0, x1, x2, x3 = x[f + j], x[f + j + 1], x[f + j + 2], x[f + j + 3]
                for i in range(m):
                    t[i] += values[c0 + i] * x0 + values[c1 + i] * x1 + values[c2 + i] * x2 + values[c3 + i] * x3
                j += 4
            else:
                x0 = x[f + j]
                for i in range(m):
                    t[i] += values[c0 + i] * x0
                j += 1
        for i in range(m):
            x[rows[r + ncol + i]] -= t[i]
        for j in range(ncol):
            x[f + j] /= values[off + j * nrow + j]
    for s in range(n - 1, -1, -1):  # L^T x = D^-1 y
        f, ncol, r, off = F.first[s], F.first[s + 1] - F.first[s], F.row_ptr[s], F.value_ptr[s]
        nrow = F.row_ptr[s + 1] - r
        m = np.uint64(nrow - ncol)
        for i in range(m):
            t[i] = x[rows[r + ncol + i]]
        j = 0
        while j < ncol:
            c0 = np.uint64(off + j * nrow + ncol)
            if j + 4 <= ncol:
                c1, c2, c3 = c0 + np.uint64(nrow), c0 + np.uint64(2 * nrow), c0 + np.uint64(3 * nrow)
                v0 = v1 = v2 = v3 = 0.0
                for i in range(m):
                    ti = t[i]
                    v0 += values[c0 + i] * ti
                    v1 += values[c1 + i] * ti
                    v2 += values[c2 + i] * ti
                    v3 += values[c3 + i] * ti
                x[f + j] -= v0
                x[f + j + 1] -= v1
                x[f + j + 2] -= v2
                x[f + j + 3] -= v3
                j += 4
            else:
                v0 = 0.0
                for i in range(m):
                    v0 += values[c0 + i] * t[i]
                x[f + j] -= v0
                j += 1
        for j in range(ncol - 1, -1, -1):
            v = 0.0
            for i in range(j + 1, ncol):
                v += values[off + j * nrow + i] * x[f + i]
            x[f + j] -= v
    for k in range(F.N):
        b[F.order[k]] = x[k]


@njit(cache=True, inline="always")
def _ldlt_status(F):
    status, perturbed = ldlt(F)
    if status != 0:
        return SINGULAR
    if perturbed:
        F.perturbed[0] += perturbed
        return PERTURBED
    return OK


@njit(cache=True, inline="always")
def _copy_and_solve(F, rhs, x):
    for i in range(x.shape[0]):  # a loop, not x[:] = rhs: a slice copy compiles its shape-error message
        x[i] = rhs[i]
    ldlt_solve(F, x)


@factor.register(SupernodalFactor)
def _factor(state):
    return _ldlt_status(state)


@factor_pivoting.register(SupernodalFactor)
def _factor_pivoting(state):
    return SINGULAR  # factor never asks for it


@solve.register(SupernodalFactor)
def _solve(state, rhs, x):
    _copy_and_solve(state, rhs, x)


class Sparse:
    """The supernodal solver for a pattern, its unknowns ordered by nested dissection of their
    groups (ancf.system.System.unknown_groups)."""

    name = "sparse"

    def __init__(self, pattern, groups: np.ndarray, last: np.ndarray | None = None):
        order = nested_dissection(pattern.indptr, pattern.indices, pattern.N, groups, last)
        self.symbolic = analyze(pattern.indptr, pattern.indices, order)
        self.size = self.symbolic.values.shape[0]
        self.nnz = self.symbolic.nnz
        self.flops = self.symbolic.flops
        self.supernodes = self.symbolic.first.shape[0] - 1

    def positions(self, rows, cols) -> np.ndarray:
        return positions(self.symbolic, rows, cols)

    def state(self) -> SupernodalFactor:
        """Fresh compiled state: the symbolic analysis shared, values and work arrays its own."""
        F = self.symbolic
        values = np.zeros_like(F.values)
        fresh = {name: np.zeros_like(getattr(F, name)) for name in ("stack", "scale", "work", "gather", "row_max")}
        fresh.update(pivots=np.zeros_like(F.pivots), coefficients=np.zeros_like(F.coefficients))
        return F._replace(values=values, storage=values, perturbed=np.zeros(1, dtype=np.int64), **fresh)

    def describe(self) -> str:
        return (
            f"sparse supernodal LDL^T, nested dissection (METIS): {self.supernodes} supernodes, {self.nnz} entries in L"
        )
