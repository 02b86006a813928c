"""Element groups in reduced coordinates, and their compiled assembly into forces and Newton's matrix.

Each element type's elements form a group (`ElementArrays`): for every element coordinate the
reduced coordinate it comes from, and for the few elements whose coordinates are not simply
``q[dofs]`` (at joints by the transformation method, at supports) a block-diagonal map
``e = maps @ q[dofs] + offsets``. The sparsity pattern and, for every element, where each entry
of its packed tangent goes in the matrix storage are built once; each assembly call runs
compiled loops that write into preallocated arrays, CHUNK elements at a time through the
element type's batch kernels.
"""

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numba import njit

from ancf.elements.base import CHUNK, ElementType, batch_energies, batch_forces, coordinates
from ancf.joints import CoordinateMap
from ancf.mesh import ElementGroup, Mesh


class ElementArrays(NamedTuple):
    """One element type's elements as compiled assembly sees them (c coordinates per element)."""

    dofs: np.ndarray  # (k, c) reduced coordinate of each element coordinate, -1 for none
    mapped: np.ndarray  # (k,) row of maps and offsets, -1 where e = q[dofs]
    maps: np.ndarray  # (mapped, c, c), block diagonal
    offsets: np.ndarray  # (mapped, c)
    block_start: np.ndarray  # (c,) first coordinate of each coordinate's block
    block_stop: np.ndarray  # (c,) one past its last
    blocks: np.ndarray  # (blocks per element, 2): first coordinate and size of each block
    rotated: np.ndarray  # (mapped, blocks per element): whether the block's map is not the identity
    pairs: np.ndarray  # (packed, 2) (i, j) of each packed tangent entry
    kpos: np.ndarray  # (sides, packed, k) where each packed entry goes in the matrix storage, -1 nowhere
    parameters: tuple  # the element type's kernel parameters (a NamedTuple of its module)
    work: np.ndarray  # (batch_rows * CHUNK,) the batch work array
    K: np.ndarray  # (packed, CHUNK) packed tangents of a batch
    scratch: np.ndarray  # (3, c, c)


def element_arrays(element_type: ElementType, group: ElementGroup, mesh: Mesh, cmap: CoordinateMap, integration):
    """The ElementArrays of one group, without matrix positions (with_positions adds them)."""
    t, els = element_type, group.elements
    members = mesh.structure.members
    member = mesh.element_member[els]
    properties = {p: np.array([getattr(m, p) for m in members], dtype=float)[member] for p in t.properties}
    parameters = t.parameters(mesh.element_length[els], properties, integration)
    c, nb = t.coordinates, len(t.blocks)
    sizes = np.array([b.size for b in t.blocks] * t.nodes)
    starts = np.concatenate([[0], np.cumsum(sizes)])
    blocks = (cmap.node_first_block[group.nodes][:, :, None] + np.arange(nb)).reshape(len(els), t.nodes * nb)
    dofs = np.zeros((len(els), c), dtype=np.int64)
    T = np.zeros((len(els), c, c))
    offsets = np.zeros((len(els), c))
    for i, size in enumerate(sizes):  # an empty group's blocks may be wider than the map's rows: nothing to copy
        s = slice(starts[i], starts[i + 1])
        if len(els):
            dofs[:, s] = cmap.dofs[blocks[:, i], :size]
            T[:, s, s] = cmap.T[blocks[:, i], :size, :size]
            offsets[:, s] = cmap.offset[blocks[:, i], :size]
    identity = np.all(dofs >= 0, axis=1) & np.all(T == np.eye(c), axis=(1, 2)) & np.all(offsets == 0, axis=1)
    mapped = np.where(identity, -1, np.cumsum(~identity) - 1)
    block_start = t.slot_block_start()
    eye = [np.eye(size) for size in sizes]
    rotated = np.stack(
        [
            ~np.all(T[~identity][:, s, s] == eye[i], axis=(1, 2))
            for i, s in enumerate(map(slice, starts[:-1], starts[1:]))
        ],
        axis=1,
    ).reshape(-1, len(sizes))
    return ElementArrays(
        dofs=np.ascontiguousarray(dofs),
        mapped=mapped.astype(np.int64),
        maps=np.ascontiguousarray(T[~identity]),
        offsets=np.ascontiguousarray(offsets[~identity]),
        block_start=block_start,
        block_stop=block_start + np.repeat(sizes, sizes),
        blocks=np.stack([starts[:-1], sizes], axis=1).astype(np.int64),
        rotated=rotated,
        pairs=t.upper_pairs(),
        kpos=-np.ones((1, t.packed, len(els)), dtype=np.int64),
        parameters=parameters,
        work=np.zeros(t.batch_rows * CHUNK),
        K=np.zeros((t.packed, CHUNK)),
        scratch=np.zeros((3, c, c)),
    )


def with_positions(g: ElementArrays, positions) -> ElementArrays:
    """g with kpos: positions(rows, cols) gives the storage index of matrix entries (-1: not stored);
    both triangles are kept where both are stored, else the one that is."""
    i, j = g.pairs.T
    d = g.dofs
    upper = positions(d[:, i], d[:, j]).T
    lower = np.where((i != j)[:, None], positions(d[:, j], d[:, i]).T, -1)
    one_triangle = np.all((upper < 0) | (lower < 0))
    kpos = np.maximum(upper, lower)[None] if one_triangle else np.stack([upper, lower])
    return g._replace(kpos=np.ascontiguousarray(kpos))


def reduce_matrices(g: ElementArrays, matrices: np.ndarray) -> np.ndarray:
    """maps^T m maps of every mapped element's matrix (k, c, c); the others are unchanged."""
    out = matrices.copy()
    rows = np.flatnonzero(g.mapped >= 0)
    M = g.maps[g.mapped[rows]]
    out[rows] = np.einsum("eai,eab,ebj->eij", M, matrices[rows], M)
    return out


def reduce_vectors(g: ElementArrays, vectors: np.ndarray, n: int) -> np.ndarray:
    """B^T f: element vectors (k, c) summed into the reduced coordinates (n,)."""
    f = vectors.copy()
    rows = np.flatnonzero(g.mapped >= 0)
    f[rows] = np.einsum("eij,ei->ej", g.maps[g.mapped[rows]], vectors[rows])
    valid = g.dofs >= 0
    return np.bincount(g.dofs[valid], weights=f[valid], minlength=n)


def element_values(g: ElementArrays, x: np.ndarray, rates: bool = False, elements=None) -> np.ndarray:
    """Coordinates (..., k, c) of the group's elements (or those at the indices `elements`) at
    reduced coordinates x (..., n), for one state or many (rates: velocities or accelerations, no
    offsets)."""
    index = np.arange(g.dofs.shape[0]) if elements is None else np.asarray(elements)
    dofs, mapped = g.dofs[index], g.mapped[index]
    e = np.where(dofs >= 0, x[..., np.maximum(dofs, 0)], 0.0)
    rows = np.flatnonzero(mapped >= 0)
    if rows.size:
        e[..., rows, :] = np.einsum("eij,...ej->...ei", g.maps[mapped[rows]], e[..., rows, :])
        if not rates:
            e[..., rows, :] += g.offsets[mapped[rows]]
    return e


@njit(cache=True, inline="always")
def _gather_mapped(g, x, with_offsets, el, col, row, w):
    """Mapped element el's coordinates maps @ x[dofs] (+ offsets) into rows row .. row + c - 1,
    column col, of the batch w."""
    c = coordinates(g.parameters)
    k = g.mapped[el]
    for i in range(c):
        v = g.offsets[k, i] if with_offsets else 0.0
        for j in range(g.block_start[i], g.block_stop[i]):
            d = g.dofs[el, j]
            if d >= 0:
                v += g.maps[k, i, j] * x[d]
        w[(row + i) * CHUNK + col] = v


@njit(cache=True, inline="always")
def _gather(g, x, y, with_y, col0, nb, w):
    """Elements col0 .. col0 + nb - 1: their coordinates from x into rows [0, c) of the batch w and,
    with_y, their rates from y (velocities or accelerations, no offsets) into rows [c, 2c). The
    arrays are bound to locals once: each access of a named tuple's array costs a reference count."""
    c = coordinates(g.parameters)
    dofs, mapped = g.dofs, g.mapped
    for col in range(nb):
        el = col0 + col
        if mapped[el] < 0:
            for i in range(c):
                d = dofs[el, i]
                w[i * CHUNK + col] = x[d]
                if with_y:
                    w[(c + i) * CHUNK + col] = y[d]
        else:
            _gather_mapped(g, x, True, el, col, 0, w)
            if with_y:
                _gather_mapped(g, y, False, el, col, c, w)


@njit(cache=True, inline="always")
def _reduce_packed(g, k, col):
    """Column col of the packed tangents K: the element's k -> maps^T k maps (mapped element k),
    block by block, only for the blocks whose map is not the identity."""
    c = coordinates(g.parameters)
    full = g.scratch[0]
    for u in range(g.pairs.shape[0]):
        v = g.K[u, col]
        full[g.pairs[u, 0], g.pairs[u, 1]] = v
        full[g.pairs[u, 1], g.pairs[u, 0]] = v
    for blk in range(g.blocks.shape[0]):
        if not g.rotated[k, blk]:
            continue
        b0, size = g.blocks[blk, 0], g.blocks[blk, 1]
        row = g.scratch[1, 0]
        for j in range(c):  # rows of the block: maps^T k
            for a in range(size):
                v = 0.0
                for x in range(size):
                    v += g.maps[k, b0 + x, b0 + a] * full[b0 + x, j]
                row[a] = v
            for a in range(size):
                full[b0 + a, j] = row[a]
        for i in range(c):  # its columns: (maps^T k) maps
            for a in range(size):
                v = 0.0
                for x in range(size):
                    v += full[i, b0 + x] * g.maps[k, b0 + x, b0 + a]
                row[a] = v
            for a in range(size):
                full[i, b0 + a] = row[a]
    for u in range(g.pairs.shape[0]):
        g.K[u, col] = full[g.pairs[u, 0], g.pairs[u, 1]]


@njit(cache=True)
def assemble_group(g, q, a, F, data, with_tangent, with_inertia):
    """Add the group's elastic forces at q and, with_inertia, inertia forces M a to F; with_tangent,
    add the elastic tangents to data at the positions kpos. (Not to be inlined into a literal_unroll
    loop over groups: Numba's inlining there can mix up the unrolled iterations.)"""
    c = coordinates(g.parameters)
    dofs, mapped, maps, K, kpos, w = g.dofs, g.mapped, g.maps, g.K, g.kpos, g.work
    n_el = dofs.shape[0]
    packed = g.pairs.shape[0]
    for start in range(0, n_el, CHUNK):
        nb = min(CHUNK, n_el - start)
        _gather(g, q, a, with_inertia, start, nb, w)
        batch_forces(g.parameters, start, nb, w, K, with_tangent, with_inertia)
        for col in range(nb):
            el = start + col
            k = mapped[el]
            if k < 0:
                for i in range(c):
                    F[dofs[el, i]] += w[(2 * c + i) * CHUNK + col]
                continue
            for j in range(c):
                d = dofs[el, j]
                if d >= 0:
                    v = 0.0
                    for i in range(g.block_start[j], g.block_stop[j]):
                        v += maps[k, i, j] * w[(2 * c + i) * CHUNK + col]
                    F[d] += v
            if with_tangent:
                _reduce_packed(g, k, col)
        if with_tangent:  # entry by entry: K and kpos are read in order
            for side in range(kpos.shape[0]):
                for u in range(packed):
                    ku, pu = K[u], kpos[side, u]
                    for col in range(nb):
                        p = pu[start + col]
                        if p >= 0:
                            data[p] += ku[col]


@njit(cache=True)
def group_energies(g, q, v):
    """Kinetic and strain energy of the group's elements at coordinates q and velocities v."""
    n_el = g.dofs.shape[0]
    w = g.work
    kinetic = strain = 0.0
    for start in range(0, n_el, CHUNK):
        nb = min(CHUNK, n_el - start)
        _gather(g, q, v, True, start, nb, w)
        T, U = batch_energies(g.parameters, start, nb, w)
        kinetic += T
        strain += U
    return kinetic, strain


class Pattern:
    """A fixed CSR sparsity pattern of an N x N matrix, and where each (row, col) sits in its data.

    It is given as cliques (k, w): the unknowns of each row (-1: none) couple all to all, as the
    coordinates of an element or those a constraint ties with its multiplier. Built with NumPy
    (set-up work, once per system: nothing to compile)."""

    def __init__(self, N: int, cliques: list[np.ndarray]):
        self.N = N
        keys = [np.zeros(0, dtype=np.int64)]
        for c in (np.asarray(c, dtype=np.int64) for c in cliques if len(c)):
            pairs = (c[:, :, None] >= 0) & (c[:, None, :] >= 0)
            keys.append((c[:, :, None] * N + c[:, None, :])[pairs])
        self._keys = np.unique(np.concatenate(keys))  # row * N + col, sorted: row by row, columns ascending
        rows, self.indices = np.divmod(self._keys, N)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=N))]).astype(np.int64)

    @property
    def nnz(self) -> int:
        return self.indices.shape[0]

    def positions(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Index into the data array of each (row, col); -1 where row or col is -1."""
        rows, cols = np.broadcast_arrays(np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64))
        where = np.searchsorted(self._keys, rows * self.N + cols)
        return np.where((rows < 0) | (cols < 0), -1, where).astype(np.int64)

    def add(self, cliques: np.ndarray, values: np.ndarray, data: np.ndarray) -> None:
        """data += the values (k, w, w) of the cliques' entries (-1: none), in this pattern."""
        cliques = np.asarray(cliques, dtype=np.int64)
        where = self.positions(cliques[:, :, None], cliques[:, None, :])
        np.add.at(data, where[where >= 0], np.asarray(values)[where >= 0])

    def csr(self, data: np.ndarray) -> sp.csr_matrix:
        """The CSR matrix of this pattern holding `data`."""
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.N, self.N))


@njit(cache=True)
def csr_matvec_add(indptr, indices, data, x, out):
    """out += A @ x for the CSR matrix (indptr, indices, data) with as many rows as out."""
    for i in range(out.shape[0]):
        v = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            v += data[p] * x[indices[p]]
        out[i] += v


@njit(cache=True)
def element_forces(parameters, w, K, E, A, with_tangent, with_inertia, F, tangents):
    """Forces F (k, c) in element coordinates, and with_tangent packed tangents (k, packed), of
    elements with coordinates E (k, c) and, with_inertia, accelerations A, whose kernel parameters
    cover exactly these k elements (post-processing and tests call the kernels through this)."""
    k, c = E.shape
    for start in range(0, k, CHUNK):
        nb = min(CHUNK, k - start)
        for col in range(nb):
            for i in range(c):
                w[i * CHUNK + col] = E[start + col, i]
                w[(c + i) * CHUNK + col] = A[start + col, i]
        batch_forces(parameters, start, nb, w, K, with_tangent, with_inertia)
        for col in range(nb):
            for i in range(c):
                F[start + col, i] = w[(2 * c + i) * CHUNK + col]
            if with_tangent:
                for u in range(K.shape[0]):
                    tangents[start + col, u] = K[u, col]


@njit(cache=True)
def element_energies(parameters, w, E, V):
    """Kinetic and strain energy summed over elements with coordinates E (k, c) and velocities V."""
    k, c = E.shape
    kinetic = strain = 0.0
    for start in range(0, k, CHUNK):
        nb = min(CHUNK, k - start)
        for col in range(nb):
            for i in range(c):
                w[i * CHUNK + col] = E[start + col, i]
                w[(c + i) * CHUNK + col] = V[start + col, i]
        T, U = batch_energies(parameters, start, nb, w)
        kinetic += T
        strain += U
    return kinetic, strain
