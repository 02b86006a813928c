"""The equations a solver sees: M q'' + C_q^T lam = F_ext(q, t) - F_int(q), C(q, t) = 0, in reduced coordinates.

Unknowns are x = [q (n), lam (m)]. A solver asks for the equations with Newton's matrix in its own
storage (`System.equations`), and evaluates them by the compiled `evaluate`; it needs nothing
else from the system but its sizes, scales and the linear solver chosen for its pattern.
"""

from typing import NamedTuple

import numpy as np
from numba import literal_unroll, njit

from ancf import constraints as cons
from ancf import loads as applied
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
from ancf.constraints import constraint_terms, constraint_work
from ancf.drives import DRIVE_KINDS, drive_rows
from ancf.elements import ELEMENT_TYPES
from ancf.errors import ModelError
from ancf.joints import CoordinateMap, build_coordinate_map, free_members
from ancf.linalg import LinearSolver, choose_solver
from ancf.loads.build import build_loads
from ancf.mesh import Mesh, build_mesh
from ancf.model import Structure


class MassCSR(NamedTuple):
    """The mass matrix alone, coordinate rows only, in CSR: for products M a."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray


class Equations(NamedTuple):
    """Every constant array of a system's equations, with Newton's matrix in one storage layout."""

    loads: applied.Loads
    mass: np.ndarray  # the mass matrix in the storage layout
    elements: tuple  # ElementArrays of every element type
    constraints: tuple  # every constraint kind
    mass_csr: MassCSR


@njit(cache=True)
def evaluate(eq, q, a, lam, scale, mass_factor, load_factor, t, R, data, with_matrix, with_inertia):
    """R = [M a + F_int(q) - load_factor F_ext(q, t) + scale C_q^T lam, scale C(q, t)] (without M a
    unless with_inertia); with_matrix, data = mass_factor M + K + the loads' and constraints' terms."""
    R[:] = 0.0
    if with_matrix:
        for p in range(data.shape[0]):
            data[p] = mass_factor * eq.mass[p]
    applied.apply_loads(eq.loads, q, t, load_factor, R, data, with_matrix)
    for g in literal_unroll(eq.elements):
        assemble_group(g, q, a, R, data, with_matrix, with_inertia)
    for c in literal_unroll(eq.constraints):  # a kind of no constraint costs no call
        if c.index.shape[0]:
            constraint_terms(c, q, t, lam, scale, R, data, with_matrix)  # a call: never inlined


@njit(cache=True)
def constraint_rows(eq, q, t, lam, scale, R, data):
    """The constraints' terms alone: their residual into R and their matrix entries into data."""
    for c in literal_unroll(eq.constraints):
        if c.index.shape[0]:
            constraint_terms(c, q, t, lam, scale, R, data, True)


@njit(cache=True)
def energies(eq, q, v):
    """Kinetic, strain, and potential energy (of gravity and the constant forces) at q, v."""
    kinetic = strain = 0.0
    for g in literal_unroll(eq.elements):
        T, U = group_energies(g, q, v)
        kinetic += T
        strain += U
    return kinetic, strain, applied.potential(eq.loads, q)


@njit(cache=True)
def drive_work(eq, q0, q1, t0, t1, lam0, lam1):
    """The work that constraints moving in time (drives) do on the structure over a step."""
    total = 0.0
    for c in literal_unroll(eq.constraints):
        if c.index.shape[0]:
            total += constraint_work(c, q0, q1, t0, t1, lam0, lam1)
    return total


@njit(cache=True)
def reaction_scale(eq, q, t, lam, stiffness):
    """|C_q^T lam| + stiffness |C(q, t)|: the size of the constraints' reactions at q, and of the
    forces that a drive needs to move q to where it prescribes at t (the force scale of a structure
    that only a drive loads)."""
    n = q.shape[0]
    R = np.zeros(n + lam.shape[0])
    for c in literal_unroll(eq.constraints):
        if c.index.shape[0]:
            constraint_terms(c, q, t, lam, 1.0, R, R[:0], False)
    return np.sqrt(np.sum(R[:n] * R[:n])) + stiffness * np.sqrt(np.sum(R[n:] * R[n:]))


class System:
    """A structure meshed, with its joints and supports, ready for a solver."""

    def __init__(self, structure: Structure, integration: str = "lobatto"):
        self.structure = structure
        offered = {i for (_, d), t in ELEMENT_TYPES.items() if d == structure.dimension for i in t.integrations}
        if integration not in offered:
            raise ValueError(f"unknown integration {integration!r}; choose one of {sorted(offered)}")
        self.integration = integration
        self.mesh: Mesh = build_mesh(structure)
        self.cmap: CoordinateMap = build_coordinate_map(self.mesh)
        self.n = self.cmap.n
        self.groups: tuple[ElementArrays, ...] = tuple(
            element_arrays(g.element_type, g, self.mesh, self.cmap, integration) for g in self.mesh.groups
        )
        rows, self._drive_rows = drive_rows(self)
        self.constraints, self.constraint_labels = self._constraint_kinds([*self.cmap.constraint_rows, *rows])
        self.m = len(self.constraint_labels)
        self.N = self.n + self.m
        self.loads, per_length = build_loads(self)
        # element vectors of gravity and the distributed loads, by amplitude (the joints' force balance)
        self._element_load_patterns = {f: self.element_vectors(values) for f, values in per_length.items()}
        cliques = [g.dofs for g in self.groups] + [cons.clique(kind, self.n) for kind in self.constraints]
        self.pattern = Pattern(self.N, cliques + [kind.clique() for kind in self.loads.moments])
        self.mass_data = self._mass_data()
        self._solvers: dict[str, LinearSolver] = {}
        self._equations: dict[int, Equations] = {}
        self._scales: tuple[float, float] | None = None
        coordinates = np.arange(self.pattern.N) < self.n
        rows = np.repeat(np.arange(self.N), np.diff(self.pattern.indptr))
        keep = coordinates[rows] & coordinates[self.pattern.indices] & (self.mass_data != 0)
        counts = np.bincount(rows[keep], minlength=self.n)
        self.mass = MassCSR(np.concatenate([[0], np.cumsum(counts)]), self.pattern.indices[keep], self.mass_data[keep])

    def _constraint_kinds(self, rows: list) -> tuple[tuple, list[str]]:
        """The constraint kinds of these rows (each row's class names its kind), multipliers numbered
        kind by kind in the order the kinds first appear, and every multiplier's label."""
        by_kind: dict[type, list] = {}
        for row in rows:
            by_kind.setdefault(row.constraint_kind, []).append(row)
        kinds, labels = [], []
        for kind, kind_rows in by_kind.items():
            kinds.append(kind.from_rows(kind_rows, self.cmap, len(labels)))
            labels += [row.label for row in kind_rows]
        return tuple(kinds), labels

    def constraint_kind(self, kind: type):
        """The system's constraints of a kind (a kind without rows if it has none)."""
        found = [k for k in self.constraints if isinstance(k, kind)]
        return found[0] if found else kind.from_rows([], self.cmap, self.m)

    @property
    def drives(self):
        """The drives' rows: a DriveConstraint in the plane, a SpaceDrive in space."""
        return self.constraint_kind(DRIVE_KINDS[self.structure.dimension])

    @property
    def drive_rows(self) -> list[np.ndarray]:
        """For each drive of the structure, the places of its rows among the multipliers."""
        first = self.drives.index[0] if len(self.drives.index) else 0
        return [first + rows for rows in self._drive_rows]

    @property
    def driven(self) -> bool:
        """Whether constraints move in time (drives)."""
        return bool(self.drives.index.size)

    @property
    def loads_vary(self) -> bool:
        """Whether loads do work beyond the potential of the constant forces (amplitudes, moments)."""
        return self.loads.forces.forces.shape[0] > 1 or any(m.value.size for m in self.loads.moments)

    def is_hinge(self, xy) -> bool:
        """Whether members meet in a hinge at the point xy."""
        point = self.mesh.find_point(xy)
        return point is not None and any(j.point == point and j.method == "hinge" for j in self.cmap.joints)

    def _mass_data(self) -> np.ndarray:
        """Mass matrix entries in the CSR pattern's data."""
        data = np.zeros(self.pattern.nnz)
        for g, group in zip(self.groups, self.mesh.groups):
            if not len(group.elements):
                continue
            masses = reduce_matrices(g, group.element_type.mass_matrices(g.parameters))
            self.pattern.add(g.dofs, masses, data)
        return data

    @property
    def external_force(self) -> np.ndarray:
        """The constant forces (gravity and the loads without an amplitude) on the reduced coordinates."""
        return self.loads.forces.forces[0]

    def element_vectors(self, per_length: np.ndarray) -> list[np.ndarray]:
        """Forces per undeformed length (members, d) [N/m], constant along each member, as every
        group's element vectors (k, c)."""
        mesh = self.mesh
        return [
            group.element_type.load_vectors(g.parameters, per_length[mesh.element_member[group.elements]])
            for g, group in zip(self.groups, mesh.groups)
        ]

    def distributed_force(self, per_length: np.ndarray) -> np.ndarray:
        """Forces per undeformed length (members, d) [N/m] on the reduced coordinates."""
        vectors = self.element_vectors(per_length)
        return sum((reduce_vectors(g, f, self.n) for g, f in zip(self.groups, vectors)), np.zeros(self.n))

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
        # the kinds the structure uses (compiled code is specialized to them), or none of them
        kinds = tuple(cons.with_positions(kind, positions, self.n) for kind in self.constraints)
        loads = self.loads._replace(moments=tuple(kind.with_positions(positions) for kind in self.loads.moments))
        return Equations(
            loads=loads,
            mass=mass,
            # the element types the structure uses: an empty group would still cost every pass
            # the reference counting of its arrays (about 0.6 us; compiled code is specialized
            # to the types present)
            elements=tuple(with_positions(g, positions) for g in self.groups if g.dofs.shape[0]),
            constraints=kinds or (cons.NoConstraints.none(),),
            mass_csr=self.mass,
        )

    def linear_solver(self, kind: str = "auto") -> LinearSolver:
        """The direct solver for Newton's matrix: "banded", "sparse", or by default the one that an
        estimate of their cost prefers. Chosen (ordering and symbolic analysis) once per kind.
        A ModelError if the structure has no free coordinate: there is nothing to solve for."""
        if self.n == 0:
            names = ", ".join(repr(m.name) for m in self.structure.members)
            members = f"member {names}" if len(self.structure.members) == 1 else f"members {names}"
            raise ModelError(
                f"the supports hold every node of the {members}: nothing can move or deform, so there is "
                "nothing to solve"
            )
        if kind not in self._solvers:
            groups = self.unknown_groups()
            self._solvers[kind] = choose_solver(self.pattern, groups, self.element_dofs(), self.constraint_dofs(), kind)
        return self._solvers[kind]

    @property
    def q0(self) -> np.ndarray:
        """Reduced coordinates of the undeformed structure."""
        return self.cmap.q0.copy()

    def element_loads(self, group: int, elements, t=0.0) -> np.ndarray:
        """Gravity and distributed loads (..., elements, c) on the elements at the indices `elements`
        of a group, as element vectors at the times t (a number, or (...) for as many states)."""
        t = np.asarray(t, dtype=float)
        total = np.zeros(t.shape + self._element_load_patterns[0][group][elements].shape)
        amplitudes = applied.amplitudes(self.loads, t.ravel())
        for f, vectors in self._element_load_patterns.items():
            total += amplitudes[:, f].reshape(t.shape)[..., None, None] * vectors[group][elements]
        return total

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
            evaluate(self.equations(), self.q0, self.q0, np.zeros(self.m), 0.0, 0.0, 0.0, 0.0, R, K, True, False)
            dofs = np.unique(self.constraint_dofs())
            dofs = dofs[dofs >= 0] if dofs.size else np.arange(self.n)
            diagonal = self.pattern.positions(dofs, dofs)
            self._scales = float(np.abs(self.mass_data[diagonal]).mean()), float(np.abs(K[diagonal]).mean())
        return self._scales

    @property
    def size(self) -> float:
        """The structure's extent [m]: the largest span of its nodes along an axis."""
        return float(np.ptp(self.mesh.node_position, axis=0).max())

    def energies(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float, float]:
        """Kinetic, strain and potential energy (of gravity and the constant loads) at q, v."""
        return energies(self.equations(), q, v)

    def constraint_violation(self, q: np.ndarray, t: float = 0.0) -> float:
        """max |C(q, t)| over the constraints (0 without)."""
        values = [kind.values(q, t) for kind in self.constraints]
        return float(np.abs(np.concatenate([np.zeros(0), *values])).max(initial=0.0))

    def tangent_and_jacobian(self, q: np.ndarray, lam: np.ndarray, t: float = 0.0, load_factor: float = 0.0):
        """The tangent stiffness K(q, t) + lam C_qq (n x n, sparse), with the loads' stiffness times
        load_factor (the moments'), and the constraint Jacobian C_q (m x n) at q, lam (unscaled) and time t."""
        n = self.n
        data, R = np.zeros(self.pattern.nnz), np.zeros(self.N)
        evaluate(self.equations(), q, q, lam, 1.0, 0.0, load_factor, t, R, data, True, False)
        full = self.csr(data)
        return full[:n, :n], full[n:, :n]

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
        """(m, w) reduced coordinates each constraint couples, -1 for none (padded to the widest kind)."""
        width = max([kind.dofs.shape[1] for kind in self.constraints], default=0)
        out = -np.ones((self.m, width), dtype=np.int64)
        for kind in self.constraints:
            out[kind.index, : kind.dofs.shape[1]] = kind.dofs
        return out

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
        d = self.constraint_dofs()
        first = d[np.arange(self.m), np.argmax(d >= 0, axis=1)] if self.m else np.zeros(0, dtype=np.int64)
        label[self.n :] = label[first]
        return np.unique(label, return_inverse=True)[1].astype(np.int64)

    def describe_unknown(self, i: int) -> str:
        """Where unknown i of x = [q, lam] lives, in the user's terms."""
        if i >= self.n:
            return self.constraint_labels[i - self.n]
        b = int(np.argwhere(self.cmap.dofs == i)[0, 0])
        if self.cmap.block_type[b].invariant:  # a joint's own coordinate: its meaning says where
            return self.cmap.block_type[b].meaning
        node = int(self.cmap.block_node[b])
        member = int(self.mesh.node_member[node])
        local = node - self.mesh.member_first_node[member]
        return f"{self.cmap.block_type[b].meaning} of node {local} of member {self.structure.members[member].name!r}"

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
