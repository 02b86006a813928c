"""The equations a solver sees: M q'' + C_q^T lam = F_ext - F_int(q), C(q) = 0, in reduced coordinates.

Unknowns are x = [q (n), lam (m)]. Matrices share one CSR pattern of size n + m, so a solver
combines mass, stiffness and constraint entries by adding data arrays.
"""

import numpy as np
from numba import njit

from ancf.assembly import Assembler, Pattern, assemble_elements, total_energies, work_arrays
from ancf.elements import cable2d
from ancf.errors import ModelError
from ancf.joints import (
    POSITION,
    CoordinateMap,
    assemble_slope_constraints,
    build_coordinate_map,
    constraint_dofs,
    free_members,
)
from ancf.mesh import Mesh, build_mesh
from ancf.model import Structure


@njit(cache=True)
def evaluate(args, q, a, lam, scale, mass_factor, R, data, with_matrix):
    """R = [M a + F_int(q) - F_ext + scale C_q^T lam, scale C(q)]; data = mass_factor M + K + constraint terms.

    args is System.kernel_args: every constant array of the system, for compiled solvers (F_ext,
    mass_data, the element arrays, the tangent positions, work arrays, the constraints, M in CSR).
    """
    F_ext, mass_data, elements, kpos, work, constraints, _ = args
    idx, T = elements[0], elements[1]
    n = F_ext.shape[0]
    R[:] = 0.0
    for i in range(n):
        R[i] = -F_ext[i]
    if with_matrix:
        for p in range(data.shape[0]):
            data[p] = mass_factor * mass_data[p]
    assemble_elements(q, a, elements, kpos, R, data, with_matrix, work)
    nj, nk, ct, st, jac_pos, hess_pos = constraints
    assemble_slope_constraints(q, lam, scale, idx, T, nj, nk, ct, st, n, R, data, jac_pos, hess_pos, with_matrix)


@njit(cache=True)
def energies(args, q, v):
    """Kinetic, strain, and potential energy (gravity and constant loads) at q, v."""
    F_ext, elements, work = args[0], args[2], args[4]
    kinetic, strain = total_energies(q, v, elements, work)
    potential = 0.0
    for i in range(q.shape[0]):
        potential -= F_ext[i] * q[i]
    return kinetic, strain, potential


class System:
    """A structure meshed, with its joints and supports, ready for a solver."""

    def __init__(self, structure: Structure, integration: str = "lobatto"):
        self.structure = structure
        self.integration = cable2d.integration(integration)
        self.mesh: Mesh = build_mesh(structure)
        self.cmap: CoordinateMap = build_coordinate_map(self.mesh)
        self.assembler = Assembler(self.mesh, self.cmap, self.integration)
        self.n = self.cmap.n
        self.m = self.cmap.constraints.count
        self.N = self.n + self.m
        dofs = constraint_dofs(self.cmap)
        lam_rows = np.broadcast_to(self.n + np.arange(self.m)[:, None], dofs.shape)
        self.pattern = Pattern(
            self.N,
            [
                self.assembler.element_entries(),
                (lam_rows, dofs),
                (dofs, lam_rows),
                (np.broadcast_to(dofs[:, :, None], (self.m, 4, 4)), np.broadcast_to(dofs[:, None, :], (self.m, 4, 4))),
            ],
        )
        self.assembler.bind(self.pattern)
        self.mass_data = self.assembler.mass_data
        self._jac_pos = np.stack(
            [self.pattern.positions(lam_rows, dofs), self.pattern.positions(dofs, lam_rows)], axis=1
        )
        self._hess_pos = self.pattern.positions(
            np.broadcast_to(dofs[:, :, None], (self.m, 4, 4)), np.broadcast_to(dofs[:, None, :], (self.m, 4, 4))
        )
        self.element_loads = self._element_loads()
        self.external_force = self.assembler.reduce_vector(self.element_loads) + self._point_loads()
        self.mass = self.pattern.csr(self.mass_data)[: self.n, : self.n]  # M alone, for products M a
        self.mass.eliminate_zeros()
        self.kernel_args = self._kernel_args(self.mass_data, self.assembler.kpos, self._jac_pos, self._hess_pos)

    def _kernel_args(self, mass_data, kpos, jac_pos, hess_pos) -> tuple:
        """The arguments of `evaluate` with Newton's matrix stored as mass_data and the positions say."""
        cons = self.cmap.constraints
        constraints = (cons.node_j, cons.node_k, cons.cos_theta, cons.sin_theta, jac_pos, hess_pos)
        mass = (self.mass.indptr, self.mass.indices, self.mass.data)
        return (self.external_force, mass_data, self.assembler.elements, kpos, work_arrays(), constraints, mass)

    def kernel_args_for(self, positions: np.ndarray, size: int) -> tuple:
        """kernel_args for a matrix stored elsewhere: the entry at data[p] of the CSR pattern goes
        to position positions[p] of an array of `size` (dropped where -1), e.g. a band solver's."""

        def moved(pos):
            return np.where(pos >= 0, positions[pos], -1)

        mass = np.zeros(size)
        keep = positions >= 0
        mass[positions[keep]] = self.mass_data[keep]
        kpos = moved(self.assembler.kpos)
        if np.all((kpos[0] < 0) | (kpos[1] < 0)):  # one triangle: one position per entry
            kpos = kpos.max(axis=0, keepdims=True)
        return self._kernel_args(mass, kpos, moved(self._jac_pos), moved(self._hess_pos))

    @property
    def q0(self) -> np.ndarray:
        """Reduced coordinates of the undeformed structure."""
        return self.cmap.q0.copy()

    def _element_loads(self) -> np.ndarray:
        """Gravity and distributed loads of every element as element vectors (elements, 8)."""
        s, mesh = self.structure, self.mesh
        gravity = np.array(s.gravity)[None, :] * mesh.element_rho_A[:, None]
        loads = cable2d.load_vectors(mesh.element_length, gravity)
        names = [m.name for m in s.members]
        for load in s.distributed_loads:
            if load.member not in names:
                raise ModelError(f"distributed load: no member called {load.member!r}; members are {names}")
            mi = names.index(load.member)
            els = slice(mesh.member_first_element[mi], mesh.member_first_element[mi + 1])
            w = np.broadcast_to(np.asarray(load.force_per_length, dtype=float), (mesh.element_length[els].size, 2))
            loads[els] += cable2d.load_vectors(mesh.element_length[els], w)
        return loads

    def _point_loads(self) -> np.ndarray:
        """Point loads on the reduced position coordinates of their nodes."""
        F = np.zeros(self.n)
        for load in self.structure.point_loads:
            nodes = self.mesh.find_nodes(load.point)
            if not nodes:
                raise ModelError(f"point load at {load.point}: no mesh node there (loads act at nodes)")
            for c in range(2):
                d = self.cmap.idx[nodes[0], POSITION, c]
                if d >= 0:  # a load on a fixed position goes straight into the support
                    F[d] += load.force[c]
        return F

    def check_supported(self) -> None:
        """Raise a ModelError naming the members that the supports leave free to move rigidly."""
        free = free_members(self.mesh)
        if free:
            groups = "; ".join(", ".join(repr(n) for n in g) for g in free)
            raise ModelError(
                f"the structure is not supported against rigid motion (members {groups}): "
                "add a clamped support, or pinned supports at two different points"
            )

    def evaluate(self, q, a, lam, scale: float, mass_factor: float, R: np.ndarray, data: np.ndarray | None) -> None:
        """Residual of M a + F_int + C_q^T lam = F_ext, C = 0 into R, and Newton's matrix into data unless None."""
        with_matrix = data is not None
        evaluate(self.kernel_args, q, a, lam, scale, mass_factor, R, data if with_matrix else R[:0], with_matrix)

    def elastic(self, q: np.ndarray, F: np.ndarray, K_data: np.ndarray | None) -> None:
        """Add the elastic force to F[:n] and, unless K_data is None, the stiffness to K_data."""
        self.assembler.elastic(q, F, K_data)

    def constraints(self, q, lam, scale: float, R: np.ndarray, data: np.ndarray | None) -> None:
        """Add scale C_q^T lam to R[:n], write scale C(q) to R[n:]; tangent terms into data unless None."""
        c = self.cmap.constraints
        with_tangent = data is not None
        assemble_slope_constraints(
            q,
            lam,
            scale,
            self.cmap.idx,
            self.cmap.T,
            c.node_j,
            c.node_k,
            c.cos_theta,
            c.sin_theta,
            self.n,
            R,
            data if with_tangent else np.empty(0),
            self._jac_pos,
            self._hess_pos,
            with_tangent,
        )

    def strain_energy(self, q: np.ndarray) -> float:
        return self.assembler.strain_energy(q)

    def describe(self, i: int) -> str:
        """Where unknown i of x = [q, lam] lives, in the user's terms."""
        if i >= self.n:
            joint = self.cmap.joints[self.cmap.constraints.joint[i - self.n]]
            return f"slope constraint of the joint at {joint.xy}"
        node, block, _ = (int(v[0]) for v in np.nonzero(self.cmap.idx == i))
        member = int(np.searchsorted(self.mesh.member_first_node, node, side="right") - 1)
        local = node - self.mesh.member_first_node[member]
        what = "position" if block == POSITION else "slope"
        return f"{what} of node {local} of member {self.structure.members[member].name!r}"

    def csr(self, data: np.ndarray):
        """The N x N sparse matrix with this system's pattern and the given data."""
        return self.pattern.csr(data)
