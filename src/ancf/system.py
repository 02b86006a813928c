"""The equations a solver sees: M q'' + C_q^T lam = F_ext - F_int(q), C(q) = 0, in reduced coordinates.

Unknowns are x = [q (n), lam (m)]. A solver asks for the equations with Newton's matrix in its own
storage (`System.equations`), and evaluates them by the compiled `evaluate`; it needs nothing
else from the system but its sizes, scales and the linear solver chosen for its pattern.
"""

from typing import NamedTuple

import numpy as np
from numba import literal_unroll, njit

from ancf import constraints as cons
from ancf.assembly import (
    ElementArrays,
    Pattern,
    assemble_group,
    element_arrays,
    element_values,
    group_energies,
    reduce_matrices,
    reduce_vectors,
    with_positions,
)
from ancf.constraints import constraint_terms
from ancf.elements import ELEMENT_TYPES
from ancf.errors import ModelError
from ancf.joints import POSITION, CoordinateMap, build_coordinate_map, free_members
from ancf.linalg import LinearSolver, choose_solver
from ancf.mesh import Mesh, build_mesh
from ancf.model import Structure


class MassCSR(NamedTuple):
    """The mass matrix alone, coordinate rows only, in CSR: for products M a."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray


class Equations(NamedTuple):
    """Every constant array of a system's equations, with Newton's matrix in one storage layout."""

    external_force: np.ndarray  # (n,)
    mass: np.ndarray  # the mass matrix in the storage layout
    elements: tuple  # ElementArrays of every element type
    constraints: tuple  # every constraint kind
    mass_csr: MassCSR


@njit(cache=True)
def evaluate(eq, q, a, lam, scale, mass_factor, load_factor, R, data, with_matrix, with_inertia):
    """R = [M a + F_int(q) - load_factor F_ext + scale C_q^T lam, scale C(q)] (without M a unless
    with_inertia); with_matrix, data = mass_factor M + K + the constraints' terms."""
    n = q.shape[0]
    R[:] = 0.0
    for i in range(n):
        R[i] = -load_factor * eq.external_force[i]
    if with_matrix:
        for p in range(data.shape[0]):
            data[p] = mass_factor * eq.mass[p]
    for g in literal_unroll(eq.elements):
        assemble_group(g, q, a, R, data, with_matrix, with_inertia)
    for c in literal_unroll(eq.constraints):  # a kind of no constraint costs no call
        if c.index.shape[0]:
            constraint_terms(c, q, lam, scale, R, data, with_matrix)  # a call: never inlined


@njit(cache=True)
def constraint_rows(eq, q, lam, scale, R, data):
    """The constraints' terms alone: their residual into R and their matrix entries into data."""
    for c in literal_unroll(eq.constraints):
        if c.index.shape[0]:
            constraint_terms(c, q, lam, scale, R, data, True)


@njit(cache=True)
def energies(eq, q, v):
    """Kinetic, strain, and potential energy (of gravity and the constant loads) at q, v."""
    kinetic = strain = 0.0
    for g in literal_unroll(eq.elements):
        T, U = group_energies(g, q, v)
        kinetic += T
        strain += U
    potential = 0.0
    for i in range(q.shape[0]):
        potential -= eq.external_force[i] * q[i]
    return kinetic, strain, potential


class System:
    """A structure meshed, with its joints and supports, ready for a solver."""

    def __init__(self, structure: Structure, integration: str = "lobatto"):
        self.structure = structure
        beam = ELEMENT_TYPES["beam"]
        if integration not in beam.integrations:
            raise ValueError(f"unknown integration {integration!r}; choose one of {beam.integrations}")
        self.integration = integration
        self.mesh: Mesh = build_mesh(structure)
        self.cmap: CoordinateMap = build_coordinate_map(self.mesh)
        self.n = self.cmap.n
        self.groups: tuple[ElementArrays, ...] = tuple(
            element_arrays(g.element_type, g, self.mesh, self.cmap, integration) for g in self.mesh.groups
        )
        self.constraints = self._slope_constraints()
        self.m = len(self.constraints.index)
        self.N = self.n + self.m
        self.pattern = Pattern(self.N, [g.dofs for g in self.groups] + [cons.clique(self.constraints, self.n)])
        self.mass_data = self._mass_data()
        self._solvers: dict[str, LinearSolver] = {}
        self._equations: dict[int, Equations] = {}
        self._scales: tuple[float, float] | None = None
        self.element_loads = self._element_loads()
        self.external_force = self._point_loads() + sum(
            reduce_vectors(g, f, self.n) for g, f in zip(self.groups, self.element_loads)
        )
        coordinates = np.arange(self.pattern.N) < self.n
        rows = np.repeat(np.arange(self.N), np.diff(self.pattern.indptr))
        keep = coordinates[rows] & coordinates[self.pattern.indices] & (self.mass_data != 0)
        counts = np.bincount(rows[keep], minlength=self.n)
        self.mass = MassCSR(np.concatenate([[0], np.cumsum(counts)]), self.pattern.indices[keep], self.mass_data[keep])

    def _slope_constraints(self) -> cons.SlopeAngle:
        """The slope-angle constraints of the method-C joints, in reduced coordinates."""
        pairs, c = self.cmap.slope_pairs, self.cmap
        dofs = [np.concatenate([c.dofs[p.block_j], c.dofs[p.block_k]]) for p in pairs]
        T = [np.stack([c.T[p.block_j], c.T[p.block_k]]) for p in pairs]
        return cons.slope_angle(np.arange(len(pairs)), dofs, T, [p.theta for p in pairs])

    def _mass_data(self) -> np.ndarray:
        """Mass matrix entries in the CSR pattern's data."""
        data = np.zeros(self.pattern.nnz)
        for g, group in zip(self.groups, self.mesh.groups):
            if not len(group.elements):
                continue
            t = group.element_type
            els = group.elements
            rho_A = np.array([m.rho_A for m in self.structure.members])[self.mesh.element_member[els]]
            masses = reduce_matrices(g, t.mass_matrices(self.mesh.element_length[els], rho_A, g.parameters))
            self.pattern.add(g.dofs, masses, data)
        return data

    def equations(self, solver: LinearSolver | None = None) -> Equations:
        """The equations with Newton's matrix in the storage of `solver` (None: the CSR pattern's
        data array), made once per solver. They share their work arrays: one solve at a time."""
        key = id(solver)
        if key not in self._equations:
            if solver is None:
                self._equations[key] = self._equations_in(self.pattern.positions, self.pattern.nnz)
            else:
                self._equations[key] = self._equations_in(solver.positions, solver.size)
        return self._equations[key]

    def _equations_in(self, positions, size: int) -> Equations:
        """The equations with Newton's matrix in a storage where positions(rows, cols) gives the
        index of each entry (-1: not stored) in an array of `size`."""
        rows = np.repeat(np.arange(self.N), np.diff(self.pattern.indptr))
        where = positions(rows, self.pattern.indices)
        mass = np.zeros(size)
        np.add.at(mass, where[where >= 0], self.mass_data[where >= 0])
        jac, hess = cons.entries(self.constraints, self.n)
        constraints = self.constraints._replace(
            jac_pos=np.stack([positions(*jac[0]), positions(*jac[1])], axis=1), hess_pos=positions(*hess)
        )
        return Equations(
            external_force=self.external_force,
            mass=mass,
            # the element types the structure uses: an empty group would still cost every pass
            # the reference counting of its arrays (about 0.6 us; compiled code is specialized
            # to the types present)
            elements=tuple(with_positions(g, positions) for g in self.groups if g.dofs.shape[0]),
            constraints=(constraints,),
            mass_csr=self.mass,
        )

    def linear_solver(self, kind: str = "auto") -> LinearSolver:
        """The direct solver for Newton's matrix: "banded", "sparse", or by default the one that an
        estimate of their cost prefers. Chosen (ordering and symbolic analysis) once per kind."""
        if kind not in self._solvers:
            groups = self.unknown_groups()
            self._solvers[kind] = choose_solver(self.pattern, groups, self.element_dofs(), self.constraint_dofs(), kind)
        return self._solvers[kind]

    @property
    def q0(self) -> np.ndarray:
        """Reduced coordinates of the undeformed structure."""
        return self.cmap.q0.copy()

    def _element_loads(self) -> list[np.ndarray]:
        """Gravity and distributed loads of every group's elements as element vectors (k, c)."""
        s, mesh = self.structure, self.mesh
        index = {m.name: i for i, m in enumerate(s.members)}
        for load in s.distributed_loads:
            if load.member not in index:
                raise ModelError(f"distributed load: no member called {load.member!r}; members are {list(index)}")
        per_length = np.zeros((len(s.members), 2))
        for load in s.distributed_loads:
            per_length[index[load.member]] += load.force_per_length
        rho_A = np.array([m.rho_A for m in s.members])
        per_length += rho_A[:, None] * np.array(s.gravity)[None, :]
        loads = []
        for group in mesh.groups:
            member = mesh.element_member[group.elements]
            loads.append(group.element_type.load_vectors(mesh.element_length[group.elements], per_length[member]))
        return loads

    def _point_loads(self) -> np.ndarray:
        """Point loads on the reduced position coordinates of their nodes."""
        F = np.zeros(self.n)
        for load in self.structure.point_loads:
            nodes = self.mesh.find_nodes(load.point)
            if not nodes:
                raise ModelError(f"point load at {load.point}: no mesh node there (loads act at nodes)")
            b = self.cmap.block_of(nodes[0], POSITION)
            for c, d in enumerate(self.cmap.dofs[b]):
                if d >= 0:  # a load on a fixed position goes straight into the support
                    F[d] += self.cmap.T[b, :, c] @ load.force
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

    def typical_mass_and_stiffness(self) -> tuple[float, float]:
        """Mean |diagonal| of mass and stiffness (at q0) over the coordinates the constraints couple
        (all coordinates without constraints): the scale of the constraint rows and multipliers."""
        if self._scales is None:
            R, K = np.zeros(self.N), np.zeros(self.pattern.nnz)
            evaluate(self.equations(), self.q0, self.q0, np.zeros(self.m), 0.0, 0.0, 0.0, R, K, True, False)
            dofs = np.unique(self.constraints.dofs)
            dofs = dofs[dofs >= 0] if dofs.size else np.arange(self.n)
            diagonal = self.pattern.positions(dofs, dofs)
            self._scales = float(np.abs(self.mass_data[diagonal]).mean()), float(np.abs(K[diagonal]).mean())
        return self._scales

    @property
    def size(self) -> float:
        """The structure's extent [m]: the largest span of its nodes in x or y."""
        return float(np.ptp(self.mesh.node_xy, axis=0).max())

    def energies(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float, float]:
        """Kinetic, strain and potential energy (of gravity and the constant loads) at q, v."""
        return energies(self.equations(), q, v)

    def constraint_violation(self, q: np.ndarray) -> float:
        """max |C(q)| over the constraints (0 without)."""
        return float(np.abs(cons.values(self.constraints, q)).max(initial=0.0))

    def element_values(self, q: np.ndarray, group: int, elements=None, rates: bool = False) -> np.ndarray:
        """Element coordinates (..., k, c) of a group's elements (all, or those at the indices
        `elements` of the group) at reduced coordinates q (..., n) (rates: no offsets)."""
        return element_values(self.groups[group], q, rates, elements)

    def element_dofs(self) -> np.ndarray:
        """(elements, c) reduced coordinates of every element in mesh order, -1 padded to the widest type."""
        width = max(g.dofs.shape[1] for g in self.groups)
        out = -np.ones((self.mesh.n_elements, width), dtype=np.int64)
        for g, group in zip(self.groups, self.mesh.groups):
            out[group.elements, : g.dofs.shape[1]] = g.dofs
        return out

    def constraint_dofs(self) -> np.ndarray:
        """(m, k) reduced coordinates each constraint couples, -1 for none."""
        return self.constraints.dofs

    def unknown_groups(self) -> np.ndarray:
        """(N,) a label per unknown: the coordinates of one mesh node, or of all the nodes at one
        point where members meet, with that point's multipliers, share a label (for orderings)."""
        mesh, cmap = self.mesh, self.cmap
        point_of_node = np.arange(mesh.n_nodes) + len(mesh.point_ends)
        for p, ends in enumerate(mesh.point_ends):
            for e in ends:
                point_of_node[e.node] = p
        label = np.zeros(self.N, dtype=np.int64)
        valid = cmap.dofs >= 0
        label[cmap.dofs[valid]] = np.broadcast_to(point_of_node[cmap.block_node][:, None], cmap.dofs.shape)[valid]
        d = self.constraints.dofs
        first = d[np.arange(self.m), np.argmax(d >= 0, axis=1)] if self.m else np.zeros(0, dtype=np.int64)
        label[self.n :] = label[first]
        return np.unique(label, return_inverse=True)[1].astype(np.int64)

    def describe_unknown(self, i: int) -> str:
        """Where unknown i of x = [q, lam] lives, in the user's terms."""
        if i >= self.n:
            pair = self.cmap.slope_pairs[i - self.n]
            return f"slope constraint of the joint at {self.cmap.joints[pair.joint].xy}"
        b = int(np.argwhere(self.cmap.dofs == i)[0, 0])
        node = int(self.cmap.block_node[b])
        member = int(self.mesh.node_member[node])
        local = node - self.mesh.member_first_node[member]
        what = "position" if self.cmap.block_name[b] == POSITION else "slope"
        return f"{what} of node {local} of member {self.structure.members[member].name!r}"

    def describe(self) -> str:
        """The system's size and the linear solver chosen for it, with the reason."""
        counts = ", ".join(f"{len(g.elements)} {g.element_type.name}" for g in self.mesh.groups if len(g.elements))
        return (
            f"{len(self.structure.members)} members, elements: {counts}; {self.n} coordinates, {self.m} constraints; "
            f"linear solver: {self.linear_solver().describe()} ({self.linear_solver().reason})"
        )

    def csr(self, data: np.ndarray):
        """The N x N sparse matrix with this system's pattern and the given data."""
        return self.pattern.csr(data)
