"""The structure's loads on a system's reduced coordinates: forces grouped by amplitude, and the
moments of each node type's moment kind."""

import warnings

import numpy as np

from ancf.errors import ModelError
from ancf.loads import Loads
from ancf.loads.forces import Forces
from ancf.loads.moments import MomentRow
from ancf.time_functions import TimeFunction, time_functions


def build_loads(system) -> tuple[Loads, dict[int, np.ndarray]]:
    """The structure's loads on the system's reduced coordinates (ModelError for a load that does not
    fit), and the forces per length (members, d) of gravity and the distributed loads by amplitude."""
    structure, mesh, cmap, n = system.structure, system.mesh, system.cmap, system.n
    d = structure.dimension
    functions: list[TimeFunction] = [TimeFunction.constant(1.0)]

    def function_of(amplitude: TimeFunction | None) -> int:
        if amplitude is None:
            return 0
        if amplitude not in functions:
            functions.append(amplitude)
        return functions.index(amplitude)

    index = {m.name: i for i, m in enumerate(structure.members)}
    for load in structure.distributed_loads:
        if load.member not in index:
            raise ModelError(f"distributed load: no member called {load.member!r}; members are {list(index)}")
    patterns: dict[int, np.ndarray] = {0: np.zeros(n)}

    def add(function: int, force: np.ndarray) -> None:
        patterns[function] = patterns.get(function, np.zeros(n)) + force

    for load in structure.point_loads:
        nodes = mesh.find_nodes(load.point)
        if not nodes:
            raise ModelError(f"point load at {load.point}: no mesh node there (loads act at nodes)")
        add(function_of(load.amplitude), _on_block(cmap, cmap.position_block(nodes[0]), load.force, n))
    rho_A = np.array([m.rho_A for m in structure.members])
    per_length: dict[int, np.ndarray] = {0: np.zeros((len(structure.members), d))}
    if any(structure.gravity):
        f = function_of(structure.gravity_amplitude)
        per_length[f] = per_length.get(f, 0.0) + rho_A[:, None] * np.array(structure.gravity)
    for load in structure.distributed_loads:
        f = function_of(load.amplitude)
        per_length.setdefault(f, np.zeros((len(structure.members), d)))[index[load.member]] += load.force_per_length
    for f, values in per_length.items():
        add(f, system.distributed_force(values))
    by_kind: dict[type, list[MomentRow]] = {}
    for load in structure.moments:
        kind, row = _moment(system, load, function_of(load.amplitude))
        by_kind.setdefault(kind, []).append(row)
    forces = np.zeros((len(functions), n))
    for f, force in patterns.items():
        forces[f] = force
    compiled = time_functions(functions)
    moments = tuple(kind.from_rows(rows, cmap, compiled) for kind, rows in by_kind.items())
    return Loads(Forces(forces, compiled), moments), per_length


def _on_block(cmap, b: int, force, n: int) -> np.ndarray:
    """A force on block b's values as a force on the reduced coordinates (none on fixed ones: the support takes it)."""
    F = np.zeros(n)
    for c, d in enumerate(cmap.dofs[b]):
        if d >= 0:
            F[d] += cmap.T[b, : len(force), c] @ np.asarray(force, dtype=float)  # rows beyond the block's are 0
    return F


def _moment(system, load, function: int) -> tuple[type, MomentRow]:
    """The kind and row of a moment load at its node's orientation."""
    mesh, cmap, members = system.mesh, system.cmap, system.structure.members
    where = f"moment at {load.point}"
    nodes = mesh.find_nodes(load.point)
    if not nodes:
        raise ModelError(f"{where}: no mesh node there (a moment acts at a node: a member end or an element boundary)")
    nodes = [i for i in nodes if cmap.orientation_block(i) is not None]
    if load.member is not None:
        nodes = [i for i in nodes if members[mesh.node_member[i]].name == load.member]
        if not nodes:
            raise ModelError(f"{where}: member {load.member!r} is no beam with a node there")
    if not nodes:
        raise ModelError(f"{where}: only bars meet there, and a bar takes no moment (it has no slope)")
    blocks = cmap.distinct_orientations(nodes)
    if len(blocks) > 1 and load.member is None and system.is_hinge(load.point):
        names = sorted({members[mesh.node_member[i]].name for i in nodes})
        raise ModelError(f"{where}: the members {names} meet in a hinge there: name the one it acts on (member = ...)")
    node_type = cmap.node_type[nodes[0]]
    if node_type.dimension == 3 and node_type.orientation.vectors == 1:
        _tell_axial_part(load, cmap.values(system.q0, [blocks[0]])[0, :3], where)
    return node_type.moments, MomentRow(load.moment, function, blocks[0])


def _tell_axial_part(load, slope: np.ndarray, where: str) -> None:
    """Warn of a moment's part along a cable's axis at the reference: it does no work (no torsion)."""
    M = np.asarray(load.moment, dtype=float)
    axial = abs(M @ slope) / np.linalg.norm(slope)
    if axial > 1e-9 * np.linalg.norm(M):
        warnings.warn(
            f"{where}: its part {axial:.4g} N m along the member's axis does no work (a cable carries no "
            "torsion); only the part normal to the axis turns it",
            stacklevel=4,
        )
