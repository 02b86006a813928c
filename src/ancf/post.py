"""Strain, curvature and section forces along members and on each side of every joint.

Every function takes one state (q of shape (n,)) or many at once (shape (k, n), e.g. all output
instants of a trajectory), and then returns arrays with a leading axis of k.

Two joint strains are reported for every member end at a joint:
- kinematic: the element's own strain at its end (for a beam, (|r'|^2 - 1)/2 of the end node's slope);
- force balance: the axial component N of the force the member's end element exerts on the joint
  (elastic force plus inertia share minus load share), N/(EA) (docs/theory.md). This is the
  joint value to use: it is right whichever joint method made the motion.
"""

from dataclasses import dataclass

import numpy as np

from ancf.assembly import element_forces
from ancf.elements.base import CHUNK
from ancf.system import System


@dataclass(frozen=True)
class SectionValues:
    """Values at points s of a member (arrays (p,), or (k, p) for k states): Green-Lagrange strain,
    curvature, axial force EA eps, moment (the element type's section_moment), position and unit
    tangent (..., p, d). In the plane the curvature and moment are signed numbers; in space, for a
    cable, vectors (..., p, 3) along the axis of bending (EI kappa); for a frame, the section's
    rotation rates (twist, bending about y, about z) and the torque and both bending moments
    (GJ, EI_y, EI_z times them) in the section's axes."""

    s: np.ndarray
    strain: np.ndarray
    curvature: np.ndarray
    axial_force: np.ndarray
    moment: np.ndarray
    position: np.ndarray
    tangent: np.ndarray


@dataclass(frozen=True)
class JointSide:
    """One member's end at a joint: kinematic and force-balance values."""

    joint: int
    xy: tuple[float, ...]  # the joint's point
    method: str
    member: str
    end: str  # "start" or "end" of the member
    strain: float  # kinematic, from the element's own strain at its end
    curvature: float | tuple[float, ...]  # signed in the plane, a vector in space
    moment: float | tuple[float, ...]
    force_axial: float  # N from the joint's force balance, tension positive
    force_strain: float  # N / EA: the joint strain to use
    force: tuple[float, ...]  # f_j = Q_int + M a - Q_ext of the end element, position rows at the joint


@dataclass(frozen=True)
class JointSideTable:
    """Every side of every joint (j sides) over k states: labels (j,) and values (k, j)."""

    joint: np.ndarray
    xy: np.ndarray  # (j, d)
    method: list[str]
    member: list[str]
    end: list[str]
    strain: np.ndarray
    curvature: np.ndarray  # (k, j), or (k, j, 3) in space
    moment: np.ndarray  # as curvature
    force_axial: np.ndarray
    force_strain: np.ndarray
    force: np.ndarray  # (k, j, d)

    def __getitem__(self, i: int) -> list[JointSide]:
        return self.at(i)

    def at(self, i: int) -> list[JointSide]:
        """The sides at state i (also table[i])."""
        return [
            JointSide(
                int(self.joint[j]),
                tuple(float(x) for x in self.xy[j]),
                self.method[j],
                self.member[j],
                self.end[j],
                float(self.strain[i, j]),
                _number_or_vector(self.curvature[i, j]),
                _number_or_vector(self.moment[i, j]),
                float(self.force_axial[i, j]),
                float(self.force_strain[i, j]),
                tuple(float(f) for f in self.force[i, j]),
            )  # fmt: skip
            for j in range(len(self.member))
        ]


def _number_or_vector(x: np.ndarray) -> float | tuple[float, ...]:
    return float(x) if x.ndim == 0 else tuple(float(v) for v in x)


def _member_index(system: System, member: str) -> int:
    system.structure.member(member)  # a clear error for an unknown name
    return [m.name for m in system.structure.members].index(member)


def member_values(system: System, q: np.ndarray, member: str, s) -> SectionValues:
    """Strain, curvature and section forces at arc lengths s (scalar or array) of a member, for one
    state q (n,) or many (k, n)."""
    mesh = system.mesh
    mi = _member_index(system, member)
    m = system.structure.members[mi]
    s = np.atleast_1d(np.asarray(s, dtype=float))
    els, xi = mesh.member_elements_at(mi, s)
    e = system.element_values(q, int(mesh.element_group[els[0]]), mesh.element_in_group[els])  # (..., p, c)
    t = m.element_type
    v = t.section_values(e, mesh.element_length[els], xi)
    moment = t.section_moment(v.curvature, {p: np.full(s.size, float(getattr(m, p))) for p in t.properties})
    return SectionValues(s, v.strain, v.curvature, m.EA * v.strain, moment, v.position, v.tangent)


def along_member(system: System, q: np.ndarray, member: str, points_per_element: int = 8) -> SectionValues:
    """Values at evenly spaced points of every element of a member, both element ends included.

    Between the element's own sample points (sample_points) the axial strain of the cubic beam is
    polluted by bending: use these points for the shape, the curvature and the moment."""
    m = system.structure.member(member)
    s = np.linspace(0.0, m.length, m.elements * points_per_element + 1)
    return member_values(system, q, member, s)


def sample_points(system: System, member: str) -> np.ndarray:
    """Arc lengths along a member where its element type's axial strain is meaningful: the element
    ends and the points of the axial rule."""
    m = system.structure.member(member)
    xi = m.element_type.sample_points(system.integration)
    s = (np.arange(m.elements)[:, None] + xi[None, :]) * (m.length / m.elements)
    return np.unique(np.round(np.clip(s, 0.0, m.length), 12))


def member_nodes(system: System, x: np.ndarray, member: str, rates: bool = False) -> np.ndarray:
    """The coordinates (..., nodes, coordinates per node) of a member's mesh nodes at reduced x
    (n,) or (k, n) (rates: velocities or accelerations, no offsets)."""
    mesh, cmap = system.mesh, system.cmap
    mi = _member_index(system, member)
    first, last = mesh.member_first_node[mi], mesh.member_first_node[mi + 1]
    values = cmap.values(x, np.arange(cmap.node_first_block[first], cmap.node_first_block[last]), rates)
    sizes = [b.size for b in system.structure.members[mi].element_type.blocks]
    per_node = values.reshape(values.shape[:-2] + (last - first, len(sizes), values.shape[-1]))
    return np.concatenate([per_node[..., b, :size] for b, size in enumerate(sizes)], axis=-1)


def point_position(system: System, q: np.ndarray, xy) -> np.ndarray:
    """Position at q of the mesh node at the undeformed point xy."""
    if len(xy) != system.structure.dimension:
        raise ValueError(
            f"the point {tuple(xy)} has {len(xy)} coordinates; the structure has dimension {system.structure.dimension}"
        )
    nodes = system.mesh.find_nodes(xy)
    if not nodes:
        raise ValueError(f"no mesh node at {tuple(xy)}")
    cmap = system.cmap
    return cmap.values(q, [cmap.position_block(nodes[0])])[..., 0, : system.structure.dimension]


def joint_side_table(system: System, q: np.ndarray, a: np.ndarray | None = None, times=0.0) -> JointSideTable:
    """Values on every side of every joint at states q (k, n) with accelerations a (k, n) (None:
    statics) at the times (k,) (of the loads' amplitudes), in one pass over the joints' end elements."""
    mesh, structure = system.mesh, system.structure
    q = np.atleast_2d(q)
    k = q.shape[0]
    ends = [(j, end) for j, joint in enumerate(system.cmap.joints) for end in joint.ends]
    count = len(ends)
    values = {name: np.zeros((k, count)) for name in ("strain", "force_axial", "force_strain")}
    bending = mesh.dimension == 3  # the curvature is a vector in space, a signed number in the plane
    values |= {name: np.zeros((k, count, 3) if bending else (k, count)) for name in ("curvature", "moment")}
    force = np.zeros((k, count, mesh.dimension))
    for g, group in enumerate(mesh.groups):
        mine = [i for i, (_, end) in enumerate(ends) if mesh.element_group[end.element] == g]
        if not mine:
            continue
        t = group.element_type
        els = np.array([ends[i][1].element for i in mine])
        local = mesh.element_in_group[els]
        members = [structure.members[ends[i][1].member] for i in mine]
        properties = {p: np.array([getattr(m, p) for m in members], dtype=float) for p in t.properties}
        parameters = t.parameters(
            np.tile(mesh.element_length[els], k), {p: np.tile(v, k) for p, v in properties.items()}, system.integration
        )
        E = system.element_values(q, g, local)  # (k, sides, c)
        A = np.zeros_like(E) if a is None else system.element_values(np.atleast_2d(a), g, local, rates=True)
        F = np.empty((k * len(mine), E.shape[-1]))
        work, K = np.zeros(t.batch_rows * CHUNK), np.zeros((t.packed, CHUNK))
        element_forces(parameters, work, K, E.reshape(F.shape), A.reshape(F.shape), False, a is not None, F, F[:0])
        F = F.reshape(E.shape) - system.element_loads(g, local, np.broadcast_to(times, (k,)))
        local_node = np.array([ends[i][1].local_node for i in mine])
        v = t.section_values(E, mesh.element_length[els], local_node / (t.nodes - 1))
        tangent = v.tangent
        sign = np.array([ends[i][1].outward_sign for i in mine])
        for c, i in enumerate(mine):
            rows = t.block_slice(int(local_node[c]), t.node_type.position)
            f = F[:, c, rows]
            force[:, i] = f
            N = np.einsum("kd,kd->k", f, sign[c] * tangent[:, c])
            m = members[c]
            values["force_axial"][:, i] = N
            values["force_strain"][:, i] = N / m.EA
        values["strain"][:, mine] = v.strain
        values["curvature"][:, mine] = v.curvature
        values["moment"][:, mine] = t.section_moment(v.curvature, properties)
    joints = system.cmap.joints
    return JointSideTable(
        joint=np.array([j for j, _ in ends], dtype=np.int64),
        xy=np.array([joints[j].xy for j, _ in ends], dtype=float).reshape(-1, mesh.dimension),
        method=[joints[j].method for j, _ in ends],
        member=[structure.members[end.member].name for _, end in ends],
        end=["start" if end.at_start else "end" for _, end in ends],
        force=force,
        **values,
    )


def joint_sides(system: System, q: np.ndarray, a: np.ndarray | None = None, t: float = 0.0) -> list[JointSide]:
    """Values on every side of every joint at coordinates q and accelerations a (None: statics) at time t."""
    return joint_side_table(system, q[None], None if a is None else a[None], t).at(0)
