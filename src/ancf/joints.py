"""Joints and supports: how the member ends at a point are connected, as a constant linear map
from reduced coordinates plus, for method C, constraint rows.

Every mesh node has the coordinate blocks of its node type (ancf.elements.nodes). Each block is a
constant linear function of at most as many reduced coordinates as it has values,

    block = T @ q~[dofs] + offset,

which is the map ``q = B q~ + d`` stored block by block (docs/theory.md). The member ends at a
point always share the position (bars join by their position only). A joint method then relates
the orientation blocks (the slopes) of the beam ends there:

- "transformation" (method T): one joint orientation g; member i's is the node type's constant
  map of it (a slope: ``A^i g``, A^i the rotation between the members' axes). No constraint.
- "constraint" (method C): each end keeps its own orientation, and the node type's constraint
  kind keeps their relative orientation (in the plane, one angle per extra member).
- "hinge": each end keeps its own orientation: a pinned connection.

Supports act after the joint method: "pinned" fixes the position (offset only); "clamped" also
keeps every vector of the orientation blocks at the point in its direction (the node type's clamp).
"""

import warnings
from dataclasses import dataclass

import numpy as np

from ancf import geometry
from ancf.elements.nodes import Block, NodeType
from ancf.errors import ModelError, ObjectivityWarning
from ancf.mapping import block_values
from ancf.mesh import MemberEnd, Mesh
from ancf.model import JOINT_METHODS, Support


@dataclass(frozen=True)
class JointInfo:
    """A joint: its point, the method, and the member ends it joins."""

    point: int
    xy: tuple[float, ...]
    method: str
    ends: tuple[MemberEnd, ...]


@dataclass(frozen=True)
class CoordinateMap:
    """Reduced coordinates of a meshed structure, block by block, and the constraint rows between them."""

    block_node: np.ndarray  # (blocks,) mesh node of each block
    block_type: tuple[Block, ...]  # (blocks,) what each block is, of its node's type
    node_type: tuple[NodeType, ...]  # (nodes,)
    node_first_block: np.ndarray  # (nodes + 1,) block range of each node
    dofs: np.ndarray  # (blocks, width) reduced coordinates, -1 unused
    T: np.ndarray  # (blocks, width, width) block = T[:, :] @ q[dofs] + offset
    offset: np.ndarray  # (blocks, width)
    q0: np.ndarray  # (n,) reduced coordinates of the undeformed structure
    joints: tuple[JointInfo, ...]
    constraint_rows: tuple  # rows of constraint kinds (ancf.constraints), method C's

    @property
    def n(self) -> int:
        return self.q0.shape[0]

    def values(self, x: np.ndarray, blocks, rates: bool = False) -> np.ndarray:
        """The values (..., k, width) of blocks (k,) at reduced values x (..., n), zero-padded past a
        block's size (rates: velocities or accelerations, no offset)."""
        blocks = np.asarray(blocks, dtype=np.int64)
        return block_values(self.dofs[blocks], self.T[blocks], self.offset[blocks], x, rates)

    def node_values(self, x: np.ndarray, node: int, rates: bool = False) -> np.ndarray:
        """The coordinates of one mesh node at reduced values x (rates: no offset)."""
        blocks = range(self.node_first_block[node], self.node_first_block[node + 1])
        v = self.values(x, list(blocks), rates)
        return np.concatenate([v[..., i, : self.block_type[b].size] for i, b in enumerate(blocks)], axis=-1)

    def position_block(self, node: int) -> int:
        """The position block of a mesh node."""
        return int(self.node_first_block[node])

    def orientation_block(self, node: int) -> int | None:
        """The orientation block (a slope) of a mesh node, None for a point (a bar's node)."""
        t = self.node_type[node]
        return None if t.orientation is None else int(self.node_first_block[node]) + t.block_index(t.orientation)

    def distinct_orientations(self, nodes) -> list[int]:
        """The orientation blocks of these nodes, one of each set that shares its coordinates (so one
        where members meet rigidly by method T, one per beam at a hinge), in the order of the nodes."""
        out: list[int] = []
        for node in nodes:
            b = self.orientation_block(node)
            if b is not None and not any((self.dofs[b] == self.dofs[c]).all() for c in out):
                out.append(b)
        return out


class _Builder:
    """Hands out reduced coordinates and fills the block tables. Coordinates get provisional
    numbers here; `numbered` renumbers them in the order in which mesh nodes first use them."""

    def __init__(self, mesh: Mesh):
        members = mesh.structure.members
        self.node_type = tuple(members[m].element_type.node_type for m in mesh.node_member)
        blocks_per_node = np.array([len(t.blocks) for t in self.node_type])
        self.node_first_block = np.concatenate([[0], np.cumsum(blocks_per_node)])
        self.block_node = np.repeat(np.arange(mesh.n_nodes), blocks_per_node)
        self.block_type = tuple(block for t in self.node_type for block in t.blocks)
        self.block_size = np.array([block.size for block in self.block_type], dtype=np.int64)
        width = int(self.block_size.max())
        B = self.block_node.shape[0]
        # every block starts with coordinates of its own: the reference value, identity map
        self.dofs = -np.ones((B, width), dtype=np.int64)
        first = np.concatenate([[0], np.cumsum(self.block_size)])
        for j in range(width):
            has = self.block_size > j
            self.dofs[has, j] = first[:-1][has] + j
        self.T = np.zeros((B, width, width))
        self.T[:, np.arange(width), np.arange(width)] = 1.0
        self.offset = np.zeros((B, width))
        reference = np.zeros((B, width))  # the node types' reference values: positions, member frames
        frames = mesh.member_frame[mesh.node_member]
        for t in dict.fromkeys(self.node_type):
            nodes = np.flatnonzero([nt is t for nt in self.node_type])
            for i, value in enumerate(t.reference(mesh.node_position[nodes], frames[nodes])):
                reference[self.node_first_block[nodes] + i, : value.shape[1]] = value
        self.q0 = reference[self.dofs >= 0].tolist()  # provisional numbers run block by block

    def new(self, values) -> np.ndarray:
        first = len(self.q0)
        self.q0.extend(float(v) for v in values)
        return np.arange(first, len(self.q0))

    def set_block(self, b: int, dofs, T, offset=None) -> None:
        self.dofs[b] = -1
        self.T[b] = 0.0
        self.dofs[b, : len(dofs)] = dofs
        self.T[b, : T.shape[0], : T.shape[1]] = T
        self.offset[b] = 0.0
        if offset is not None:  # a position's offset is shorter than a row when a node has a larger block
            self.offset[b, : len(offset)] = offset

    def share(self, blocks: list[int], maps: list[np.ndarray], values) -> None:
        """Blocks b_i = maps[i] @ g for new coordinates g of reference value `values`."""
        g = self.new(values)
        for b, A in zip(blocks, maps):
            self.set_block(b, g, A)

    def fix(self, b: int, value: np.ndarray) -> None:
        """Block b fixed at `value`: no coordinates, an offset."""
        self.set_block(b, [], np.zeros((len(value), 0)), value)

    def add_block(self, beside: int, value: float, meaning: str) -> int:
        """A new block of one coordinate of a joint's own (an invariant number: a length ratio),
        numbered beside block `beside`'s node, of reference value `value`; its index."""
        (d,) = self.new([value])
        b = self.block_node.shape[0]
        self.block_node = np.append(self.block_node, self.block_node[beside])
        self.block_type = (*self.block_type, Block("joint", 1, meaning, invariant=True))
        self.dofs = np.vstack([self.dofs, np.full((1, self.dofs.shape[1]), -1)])
        self.dofs[b, 0] = d
        self.T = np.concatenate([self.T, np.zeros((1,) + self.T.shape[1:])])
        self.T[b, 0, 0] = 1.0
        self.offset = np.vstack([self.offset, np.zeros((1, self.offset.shape[1]))])
        return b

    def numbered(self) -> tuple[np.ndarray, np.ndarray]:
        """The dofs table renumbered in the order of first use by mesh node (a joint's own
        coordinates after those of the node they are beside), and the new q0."""
        by_node = self.dofs[np.argsort(self.block_node, kind="stable")]
        used = by_node[by_node >= 0]
        _, first = np.unique(used, return_index=True)
        old = used[np.sort(first)]
        new_of_old = -np.ones(len(self.q0), dtype=np.int64)
        new_of_old[old] = np.arange(old.size)
        dofs = np.where(self.dofs >= 0, new_of_old[np.maximum(self.dofs, 0)], -1)
        return dofs, np.asarray(self.q0)[old]


@dataclass(frozen=True)
class _Orientations:
    """The orientation blocks of the beam ends at a joint, with their node type and member frames."""

    node_type: NodeType
    blocks: list[int]
    frames: list[np.ndarray]
    label: str  # where, in the user's terms
    point: tuple[float, ...]


def _transformation(b: _Builder, ends: _Orientations) -> list:
    """Method T: one joint orientation (the first member's), each member's a constant map of it."""
    t, first = ends.node_type, ends.frames[0]
    maps = [t.joint_map(first, frame) for frame in ends.frames]
    turning = [A for A in maps if not np.allclose(np.abs(A), np.eye(A.shape[0]), atol=1e-12)]  # not +-I
    if not t.objective_joint_maps and turning:
        message = (
            f"{ends.label}: method T ('transformation') of slopes in space is not objective where members "
            "meet at an angle: a rigid rotation of the structure by a small angle phi about an axis out of "
            "the members' plane leaves a member's joint slope up to 2 sin(theta / 2) phi off its turned "
            "direction (theta: its angle to the first member), which strains its end element (length l) "
            "with 2 EI (that angle)^2 / l. Use method C ('constraint') where the joint can turn out of "
            "that plane"
        )
        warnings.warn(ObjectivityWarning(message, ends.point), stacklevel=2)
    b.share(ends.blocks, maps, t.orientation_reference(first))
    return []


def _constraint(b: _Builder, ends: _Orientations) -> list:
    """Method C: own orientations, kept relative to the first member's by the node type's constraint kind."""
    return ends.node_type.rigid_joint.joint_rows(ends.blocks, ends.frames, ends.label, b.add_block)


RIGID = {"transformation": _transformation, "constraint": _constraint}  # a hinge relates no orientations
assert (*RIGID, "hinge") == JOINT_METHODS


def _resolve_joints(mesh: Mesh) -> dict[int, str]:
    """Method of every point where two or more member ends meet; checks explicit joints."""
    structure = mesh.structure
    index = {m.name: i for i, m in enumerate(structure.members)}
    methods = {p: structure.joint_method for p, ends in enumerate(mesh.point_ends) if len(ends) > 1}
    for joint in structure.joints:
        where = f"joint at {joint.point}"
        p = mesh.find_point(joint.point)
        if joint.members is not None:
            for name in joint.members:
                if name not in index:
                    raise ModelError(f"{where}: no member called {name!r}")
                m = structure.members[index[name]]
                if p is None or all(e.member != index[name] for e in mesh.point_ends[p]):
                    raise ModelError(
                        f"{where}: member {name!r} does not end there (its ends are {m.start} and {m.end}); "
                        "the members of a joint must meet at the joint point"
                    )
            if len(set(joint.members)) < 2:
                raise ModelError(f"{where}: a joint needs at least two different members")
            others = {structure.members[e.member].name for e in mesh.point_ends[p]} - set(joint.members)
            if others:
                raise ModelError(f"{where}: members {sorted(others)} also end there; list every member of the joint")
        if p is None or len(mesh.point_ends[p]) < 2:
            found = (
                "no member ends"
                if p is None
                else f"only member {structure.members[mesh.point_ends[p][0].member].name!r} ends"
            )
            raise ModelError(f"{where}: {found} there, so there are no members to join")
        methods[p] = joint.method
    return methods


def _support_kinds(mesh: Mesh) -> dict[int, Support]:
    """The support at every supported point where member ends meet, or at an inner node's own point."""
    held: dict[int, Support] = {}
    for support in mesh.structure.supports:
        nodes = mesh.find_nodes(support.point)
        if not nodes:
            raise ModelError(f"{support.kind} support at {support.point}: no mesh node there")
        for node in nodes:
            if node in held:
                raise ModelError(f"support at {support.point}: the point is supported twice")
            held[node] = support
    return held


def _hold(b: _Builder, positions: list[int], support: Support, point) -> None:
    """Hold the position blocks (all one point's): fixed, or for a roller, sliding on the line or
    plane normal to its normal, by new coordinates along an orthonormal basis of it (reference 0)."""
    if support.kind != "roller":
        for pos in positions:
            b.fix(pos, point)
        return
    basis = geometry.member_frame(np.asarray(support.normal))[:, 1:]  # normal to the roller's normal
    slide = b.new([0.0] * basis.shape[1])
    for pos in positions:
        b.set_block(pos, slide, basis, point)


def _clamp(b: _Builder, blocks: list[int]) -> None:
    """Keep the orientations in their directions: every set of orientation blocks that shares
    coordinates gets the node type's clamp of them (in the plane one coordinate s, each slope A t0 s)."""
    groups: dict[tuple, list[int]] = {}
    for s in blocks:
        groups.setdefault(tuple(b.dofs[s]), []).append(s)
    for members in groups.values():
        d = b.dofs[members[0]].copy()  # (set_block below replaces the row it would view)
        g0 = np.array([b.q0[i] for i in d[d >= 0]])  # the shared coordinates' reference value
        clamp = b.node_type[b.block_node[members[0]]].clamp_map(g0)
        lengths = b.new([1.0] * clamp.shape[1])
        for s in members:
            b.set_block(s, lengths, b.T[s][:, d >= 0] @ clamp)


def _orientations(b: _Builder, mesh: Mesh, nodes: list[int], point: tuple[float, ...]) -> _Orientations | None:
    """The orientation blocks of the beam ends among these nodes at the point (None if fewer than two)."""
    where = f"the joint at {point}"
    with_orientation = [n for n in nodes if b.node_type[n].orientation is not None]
    if len(with_orientation) < 2:
        return None
    types = {b.node_type[n] for n in with_orientation}
    if len(types) > 1:
        raise ModelError(
            f"{where}: members of different node types ({sorted(t.name for t in types)}) meet there, and a rigid "
            "joint between them is not offered yet: join them by a hinge (their positions shared)"
        )
    frames = [mesh.member_frame[mesh.node_member[n]] for n in with_orientation]
    return _Orientations(types.pop(), _orientation_blocks(b, with_orientation), frames, where, point)


def build_coordinate_map(mesh: Mesh) -> CoordinateMap:
    """Reduced coordinates of the meshed structure for its joints and supports."""
    methods = _resolve_joints(mesh)
    supports = _support_kinds(mesh)
    b = _Builder(mesh)
    joints: list[JointInfo] = []
    rows: list = []
    point_nodes = [[e.node for e in ends] for ends in mesh.point_ends]
    at_points = {node for nodes in point_nodes for node in nodes}
    for p, nodes in enumerate(point_nodes):
        point = mesh.points[p]
        positions = [int(b.node_first_block[n]) for n in nodes]
        if len(nodes) > 1:
            b.share(positions, [np.eye(len(point))] * len(nodes), point)
        support = supports.get(nodes[0])
        kind = None if support is None else support.kind
        method = methods.get(p)
        if method is not None:
            rigid = method in RIGID and not (kind == "clamped" and method == "constraint")  # a clamp holds them all
            ends = _orientations(b, mesh, nodes, tuple(float(x) for x in point)) if rigid else None
            if ends is not None:
                rows += RIGID[method](b, ends)
            joints.append(JointInfo(p, tuple(point), method, mesh.point_ends[p]))
        if support is not None:
            _hold(b, positions, support, point)
            if kind == "clamped":
                _clamp(b, _orientation_blocks(b, nodes))
    for node, support in supports.items():  # supports inside members
        if node not in at_points:
            _hold(b, [int(b.node_first_block[node])], support, mesh.node_position[node])
            if support.kind == "clamped":
                _clamp(b, _orientation_blocks(b, [node]))
    dofs, q0 = b.numbered()
    return CoordinateMap(
        block_node=b.block_node,
        block_type=b.block_type,
        node_type=b.node_type,
        node_first_block=b.node_first_block,
        dofs=dofs,
        T=b.T,
        offset=b.offset,
        q0=q0,
        joints=tuple(joints),
        constraint_rows=tuple(rows),
    )


def _orientation_blocks(b: _Builder, nodes: list[int]) -> list[int]:
    """The orientation blocks of those of the nodes that have one."""
    out = []
    for n in nodes:
        t = b.node_type[n]
        if t.orientation is not None:
            out.append(int(b.node_first_block[n]) + t.block_index(t.orientation))
    return out


def free_members(mesh: Mesh) -> list[list[str]]:
    """Groups of connected members that their supports do not hold against rigid motion."""
    structure = mesh.structure
    parent = list(range(len(structure.members)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for ends in mesh.point_ends:
        for e in ends[1:]:
            parent[root(e.member)] = root(ends[0].member)
    held: dict[int, list] = {}
    clamps: set[int] = set()  # groups a clamp holds against rotation: it grips a slope there
    for support in [*structure.supports, *structure.drives]:  # a drive is a moving support
        for node in mesh.find_nodes(support.point):
            member = int(mesh.node_member[node])
            held.setdefault(root(member), []).append(support)
            if support.kind == "clamped" and structure.members[member].element_type.node_type.orientation is not None:
                clamps.add(root(member))
    free = []
    for r in sorted({root(i) for i in range(len(parent))}):
        points = {sup.point for sup in held.get(r, [])}
        if not (r in clamps or len(points) >= 2):
            free.append([m.name for i, m in enumerate(structure.members) if root(i) == r])
    return free
