"""Global mass, forces and tangents in reduced coordinates, by compiled loops over all elements.

The sparsity pattern and, for every element, the position of each of its 8x8 reduced entries in
the CSR data array are built once; each assembly call only runs compiled loops that write into
preallocated arrays.
"""

import numpy as np
import scipy.sparse as sp
from numba import njit

from ancf.elements import cable2d
from ancf.joints import CoordinateMap
from ancf.mesh import Mesh


def work_arrays() -> tuple[np.ndarray, np.ndarray]:
    """The work arrays of assemble_elements and total_energies: the kernels' batch array (with
    room for one element's tangent before and after its transformation) and tangents."""
    w, K = cable2d.batch_arrays()
    return np.concatenate([w, np.zeros(128)]), K


@njit(cache=True, inline="always")
def _gather(q, idx, T, offset, node_a, node_b, E, col):
    """Element coordinates (8,) from reduced coordinates q into column col of E (offset None: rates)."""
    for a in range(2):
        node = node_a if a == 0 else node_b
        for blk in range(2):
            for c in range(2):
                v = 0.0 if offset is None else offset[node, blk, c]
                for j in range(2):
                    d = idx[node, blk, j]
                    if d >= 0:
                        v += T[node, blk, c, j] * q[d]
                E[4 * a + 2 * blk + c, col] = v


@njit(cache=True, inline="always")
def _reduce_matrix(k, T, node_a, node_b, kr):
    """kr = T_e^T k T_e for the block-diagonal element map T_e."""
    for r in range(8):
        na = node_a if r < 4 else node_b
        br = (r // 2) % 2
        jr = r % 2
        base_r = r - jr
        for s in range(8):
            nb = node_a if s < 4 else node_b
            bs = (s // 2) % 2
            js = s % 2
            base_s = s - js
            v = 0.0
            for c in range(2):
                tc = T[na, br, c, jr]
                if tc != 0.0:
                    for d in range(2):
                        v += tc * k[base_r + c, base_s + d] * T[nb, bs, d, js]
            kr[r, s] = v


@njit(cache=True, inline="always")
def _load_chunk(q, rate, elements, start, nb, batch):
    """Coordinates q and rates (velocities or accelerations; None: not needed) of elements
    start .. start + nb - 1, and their properties, into the rows of the batch array."""
    idx, T, offset, element_nodes, L, EA, EI, rho_A, element_dofs, identity = elements[:10]
    E, A = batch[cable2d.ROW_E : cable2d.ROW_E + 8], batch[cable2d.ROW_A : cable2d.ROW_A + 8]
    for col in range(nb):
        el = start + col
        if identity[el]:
            for i in range(8):
                E[i, col] = q[element_dofs[el, i]]
                if rate is not None:
                    A[i, col] = rate[element_dofs[el, i]]
        else:
            _gather(q, idx, T, offset, element_nodes[el, 0], element_nodes[el, 1], E, col)
            if rate is not None:
                _gather(rate, idx, T, None, element_nodes[el, 0], element_nodes[el, 1], A, col)
        batch[cable2d.ROW_L, col], batch[cable2d.ROW_EA, col] = L[el], EA[el]
        batch[cable2d.ROW_EI, col], batch[cable2d.ROW_RA, col] = EI[el], rho_A[el]


@njit(cache=True)
def assemble_elements(q, a, elements, kpos, F, K_data, with_tangent, work):
    """Add the elastic force at q and, unless a is None, the inertia force M a to F (n,); if
    with_tangent, add the elastic tangent to K_data.

    elements is Assembler.elements. The elements go through the kernels CHUNK at a time.
    kpos (sides, 36, elements): where each entry of an element's packed tangent goes in K_data,
    for one or both triangles (-1: nowhere). identity[el] says the element's coordinates are the
    reduced coordinates element_dofs[el] (no transformation, none fixed): most elements, which
    take a shortcut. work is work_arrays().
    """
    idx, T, offset, element_nodes, L, EA, EI, rho_A, element_dofs, identity, ax_xi, ax_w, bd_xi, bd_w = elements
    work, Ke = work
    CHUNK = cable2d.CHUNK
    batch = work[: cable2d.BATCH_ROWS * CHUNK].reshape(cable2d.BATCH_ROWS, CHUNK)
    Fe = batch[cable2d.ROW_F : cable2d.ROW_F + 8]
    k = work[-128:-64].reshape(8, 8)
    kr = work[-64:].reshape(8, 8)
    n_el = element_nodes.shape[0]
    for start in range(0, n_el, CHUNK):
        nb = min(CHUNK, n_el - start)
        _load_chunk(q, a, elements, start, nb, batch)
        cable2d.elastic_forces(nb, work, Ke, ax_xi, ax_w, bd_xi, bd_w, with_tangent)
        if a is not None:
            cable2d.inertia_forces(nb, work)
        for col in range(nb):
            el = start + col
            na, nb_ = element_nodes[el, 0], element_nodes[el, 1]
            if identity[el]:
                for i in range(8):
                    F[element_dofs[el, i]] += Fe[i, col]
            else:
                for a_ in range(2):
                    node = na if a_ == 0 else nb_
                    for blk in range(2):
                        r = 4 * a_ + 2 * blk
                        for j in range(2):
                            d = idx[node, blk, j]
                            if d >= 0:
                                F[d] += T[node, blk, 0, j] * Fe[r, col] + T[node, blk, 1, j] * Fe[r + 1, col]
            if with_tangent and not identity[el]:  # transform the element's tangent: unpack, T_e^T k T_e, pack
                for r in range(8):
                    for s in range(8):
                        k[r, s] = Ke[cable2d.UPPER[r, s], col]
                _reduce_matrix(k, T, na, nb_, kr)
                for r in range(8):
                    for s in range(r, 8):
                        Ke[cable2d.UPPER[r, s], col] = kr[r, s]
        if with_tangent:  # entry by entry: Ke and kpos are read in order
            for side in range(kpos.shape[0]):
                for u in range(cable2d.PACKED):
                    ku, pu = Ke[u], kpos[side, u]
                    for col in range(nb):
                        p = pu[start + col]
                        if p >= 0:
                            K_data[p] += ku[col]


@njit(cache=True)
def total_energies(q, v, elements, work):
    """Kinetic and strain energy of all elements at coordinates q and velocities v."""
    ax_xi, ax_w, bd_xi, bd_w = elements[10:]
    w = work[0]
    batch = w[: cable2d.BATCH_ROWS * cable2d.CHUNK].reshape(cable2d.BATCH_ROWS, cable2d.CHUNK)
    kinetic = strain = 0.0
    n_el = elements[3].shape[0]
    for start in range(0, n_el, cable2d.CHUNK):
        nb = min(cable2d.CHUNK, n_el - start)
        _load_chunk(q, v, elements, start, nb, batch)
        T, U = cable2d.element_energies(nb, w, ax_xi, ax_w, bd_xi, bd_w)
        kinetic += T
        strain += U
    return kinetic, strain


class Assembler:
    """Assembles the elements of a mesh into reduced coordinates.

    `bind(pattern)` fixes the CSR pattern (which may hold more than the elements' entries, such as
    constraint rows) and where each element entry goes in its data array; after that every call
    only runs compiled loops into preallocated arrays.
    """

    def __init__(self, mesh: Mesh, cmap: CoordinateMap, integration: cable2d.Integration):
        self.mesh = mesh
        self.cmap = cmap
        self.integration = integration
        self.n = cmap.n
        # the 8 local reduced coordinates of every element (slot 4a + 2 block + j), -1 if fixed
        self.element_dofs = cmap.idx[mesh.element_nodes].reshape(mesh.n_elements, 8)
        self._rules = (
            integration.axial.points,
            integration.axial.weights,
            integration.bending.points,
            integration.bending.weights,
        )
        self._work = work_arrays()
        T = cmap.T[mesh.element_nodes].reshape(mesh.n_elements, 4, 2, 2)
        offset = cmap.offset[mesh.element_nodes]
        self.identity = (
            np.all(self.element_dofs >= 0, axis=1)
            & np.all(T == np.eye(2), axis=(1, 2, 3))
            & np.all(offset == 0, axis=(1, 2, 3))
        )

    def element_entries(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows and columns (el, 8, 8) of the elements' matrix entries, -1 where fixed."""
        d = self.element_dofs
        valid = (d[:, :, None] >= 0) & (d[:, None, :] >= 0)
        rows = np.where(valid, d[:, :, None], -1)
        cols = np.where(valid, d[:, None, :], -1)
        return rows, cols

    def bind(self, pattern: "Pattern") -> None:
        """Locate every element entry in the data array of `pattern`; assemble the mass there."""
        self.pattern = pattern
        positions = pattern.positions(*self.element_entries())  # (el, 8, 8)
        i, j = cable2d.UPPER_PAIRS.T
        self.kpos = np.ascontiguousarray(np.stack([positions[:, i, j].T, np.where(i != j, positions[:, j, i], -1).T]))
        masses = cable2d.mass_matrices(self.mesh.element_length, self.mesh.element_rho_A)
        kr = np.empty((8, 8))
        for el in np.flatnonzero(~self.identity):  # transformed elements: T_e^T M_e T_e
            na, nb = self.mesh.element_nodes[el]
            _reduce_matrix(masses[el], self.cmap.T, na, nb, kr)
            masses[el] = kr
        valid = positions >= 0
        self.mass_data = np.bincount(positions[valid], weights=masses[valid], minlength=pattern.nnz)

    @property
    def elements(self) -> tuple:
        """The element arrays of assemble_elements and total_energies."""
        c, m = self.cmap, self.mesh
        return (
            c.idx, c.T, c.offset, m.element_nodes, m.element_length, m.element_EA, m.element_EI, m.element_rho_A,
            self.element_dofs, self.identity, *self._rules,
        )  # fmt: skip

    def elastic(self, q: np.ndarray, F: np.ndarray, K_data: np.ndarray | None) -> None:
        """Add the elastic force at q to F and, unless K_data is None, the tangent to K_data."""
        with_tangent = K_data is not None
        assemble_elements(
            q, None, self.elements, self.kpos, F, np.empty(0) if K_data is None else K_data, with_tangent, self._work
        )

    def strain_energy(self, q: np.ndarray) -> float:
        return total_energies(q, np.zeros_like(q), self.elements, self._work)[1]

    def reduce_vector(self, element_vectors) -> np.ndarray:
        """B^T f of one element vector f (8,) per element (position-independent loads)."""
        out = np.zeros(self.n)
        T = self.cmap.T[self.mesh.element_nodes]  # (el, 2 nodes, 2 blocks, 2 c, 2 j)
        contrib = np.einsum("eabcj,eabc->eabj", T, np.asarray(element_vectors).reshape(-1, 2, 2, 2))
        contrib = contrib.reshape(-1, 8)
        valid = self.element_dofs >= 0
        np.add.at(out, self.element_dofs[valid], contrib[valid])
        return out


class Pattern:
    """A fixed CSR sparsity pattern of an N x N matrix, and where each (row, col) sits in its data."""

    def __init__(self, N: int, rows_cols: list[tuple[np.ndarray, np.ndarray]]):
        self.N = N
        keys = [r[(r >= 0) & (c >= 0)] * N + c[(r >= 0) & (c >= 0)] for r, c in rows_cols]
        self.keys = np.unique(np.concatenate(keys)) if keys else np.zeros(0, dtype=np.int64)
        rows, self.indices = np.divmod(self.keys, N)
        self.indptr = np.searchsorted(rows, np.arange(N + 1))

    @property
    def nnz(self) -> int:
        return self.keys.shape[0]

    def positions(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Index into the data array of each (row, col); -1 where row or col is -1."""
        valid = (rows >= 0) & (cols >= 0)
        pos = np.searchsorted(self.keys, np.where(valid, rows * self.N + cols, 0))
        return np.where(valid, pos, -1).astype(np.int64)

    def csr(self, data: np.ndarray) -> sp.csr_matrix:
        """The CSR matrix of this pattern holding `data`."""
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.N, self.N))


@njit(cache=True)
def csr_matvec_add(indptr, indices, data, x, out, rows):
    """out[:rows] += A[:rows] @ x for the CSR matrix (indptr, indices, data); its columns index x."""
    for i in range(rows):
        v = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            v += data[p] * x[indices[p]]
        out[i] += v
