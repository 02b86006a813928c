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


@njit(cache=True, inline="always")
def _gather(q, idx, T, offset, node_a, node_b, e):
    """Element coordinates e (8,) from reduced coordinates q."""
    for a in range(2):
        node = node_a if a == 0 else node_b
        for blk in range(2):
            for c in range(2):
                v = offset[node, blk, c]
                for j in range(2):
                    d = idx[node, blk, j]
                    if d >= 0:
                        v += T[node, blk, c, j] * q[d]
                e[4 * a + 2 * blk + c] = v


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


@njit(cache=True)
def assemble_elastic(
    q, idx, T, offset, element_nodes, L, EA, EI, ax_xi, ax_w, bd_xi, bd_w, kpos, identity, F, K_data, with_tangent, work
):
    """Add the elastic force to F (n,) and, if with_tangent, the tangent to K_data (CSR data).

    identity[el] says the element's coordinates are reduced coordinates (no transformation).
    work is a (22, 8) work array: element coordinates, force, kernel scratch, tangents.
    """
    e = work[0]
    f = work[1]
    scratch = work[2:6]
    k = work[6:14]
    kr = work[14:22]
    for el in range(element_nodes.shape[0]):
        na = element_nodes[el, 0]
        nb = element_nodes[el, 1]
        _gather(q, idx, T, offset, na, nb, e)
        cable2d.elastic_force(e, L[el], EA[el], EI[el], ax_xi, ax_w, bd_xi, bd_w, f, k, with_tangent, scratch)
        for a in range(2):
            node = na if a == 0 else nb
            for blk in range(2):
                for j in range(2):
                    d = idx[node, blk, j]
                    if d >= 0:
                        F[d] += T[node, blk, 0, j] * f[4 * a + 2 * blk] + T[node, blk, 1, j] * f[4 * a + 2 * blk + 1]
        if with_tangent:
            if identity[el]:
                kr[:, :] = k
            else:
                _reduce_matrix(k, T, na, nb, kr)
            for r in range(8):
                for s in range(8):
                    p = kpos[el, r, s]
                    if p >= 0:
                        K_data[p] += kr[r, s]


@njit(cache=True)
def total_elastic_energy(q, idx, T, offset, element_nodes, L, EA, EI, ax_xi, ax_w, bd_xi, bd_w, work):
    """Strain energy of all elements."""
    e = work[0]
    scratch = work[2:6, :4]
    U = 0.0
    for el in range(element_nodes.shape[0]):
        _gather(q, idx, T, offset, element_nodes[el, 0], element_nodes[el, 1], e)
        U += cable2d.elastic_energy(e, L[el], EA[el], EI[el], ax_xi, ax_w, bd_xi, bd_w, scratch)
    return U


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
        self._work = np.zeros((22, 8))
        T = cmap.T[mesh.element_nodes].reshape(mesh.n_elements, 4, 2, 2)
        self.identity = np.all(self.element_dofs >= 0, axis=1) & np.all(T == np.eye(2), axis=(1, 2, 3))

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
        self.kpos = pattern.positions(*self.element_entries())
        self.mass_data = np.zeros(pattern.nnz)
        kr = np.empty((8, 8))
        for el in range(self.mesh.n_elements):
            L, rho_a = self.mesh.element_length[el], self.mesh.element_rho_A[el]
            na, nb = self.mesh.element_nodes[el]
            _reduce_matrix(cable2d.mass_matrix(L, rho_a), self.cmap.T, na, nb, kr)
            p = self.kpos[el]
            np.add.at(self.mass_data, p[p >= 0], kr[p >= 0])

    def _args(self):
        c, m = self.cmap, self.mesh
        return (c.idx, c.T, c.offset, m.element_nodes, m.element_length, m.element_EA, m.element_EI, *self._rules)

    def elastic(self, q: np.ndarray, F: np.ndarray, K_data: np.ndarray | None) -> None:
        """Add the elastic force at q to F and, unless K_data is None, the tangent to K_data."""
        with_tangent = K_data is not None
        if K_data is None:
            K_data = np.empty(0)
        assemble_elastic(q, *self._args(), self.kpos, self.identity, F, K_data, with_tangent, self._work)

    def strain_energy(self, q: np.ndarray) -> float:
        return total_elastic_energy(q, *self._args(), self._work)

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
