"""Members to elements and nodes: every member gets its own chain of nodes, its ends included.

Elements are numbered member by member; the elements of each element type of the structure's
dimension form a group, in the order of ancf.elements.ELEMENT_TYPES (an empty group for a type the
structure does not use), so that compiled code sees the same groups for every structure.
"""

import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ancf import geometry
from ancf.elements import ELEMENT_TYPES
from ancf.elements.base import ElementType
from ancf.errors import ModelError
from ancf.model import Structure

ROUND_OFF_LIMIT = 1e-7  # largest round-off of the coordinates, relative to the shortest element
SHORTEST_MEMBER = 1e-6  # shortest member, relative to the structure's extent


class GeometryWarning(UserWarning):
    """Geometry that is allowed but may not be what was meant (members crossing without a joint)."""


@dataclass(frozen=True)
class MemberEnd:
    """One member's end at a structure point: which node and element, and the outward direction sign."""

    member: int
    at_start: bool
    node: int
    element: int
    local_node: int  # the node's place in the element: 0 at the member's start, nodes - 1 at its end

    @property
    def outward_sign(self) -> float:
        """+1 if the member's direction points out of the member at this end, -1 if it points in."""
        return -1.0 if self.at_start else 1.0


@dataclass(frozen=True)
class ElementGroup:
    """The elements of one element type: their global indices and mesh nodes."""

    element_type: ElementType
    elements: np.ndarray  # (k,)
    nodes: np.ndarray  # (k, nodes per element)


@dataclass(frozen=True)
class Mesh:
    """Nodes and elements of all members, and the points where member ends meet.

    Node arrays are indexed by mesh node; a point where members meet has one mesh node per member end.
    """

    structure: Structure
    tolerance: float  # distance below which two points are one
    node_position: np.ndarray  # (nodes, d) undeformed positions
    node_direction: np.ndarray  # (nodes, d) unit direction of the node's member
    member_frame: np.ndarray  # (members, d, d) each member's frame, its direction first (ancf.geometry.member_frame)
    node_member: np.ndarray  # (nodes,)
    element_member: np.ndarray  # (elements,)
    element_length: np.ndarray  # (elements,)
    element_group: np.ndarray  # (elements,) index into groups
    element_in_group: np.ndarray  # (elements,) place in its group
    member_first_element: np.ndarray  # (members + 1,) element range of each member
    member_first_node: np.ndarray  # (members + 1,) node range of each member
    groups: tuple[ElementGroup, ...]
    points: np.ndarray  # (points, d) distinct member end points
    point_ends: tuple[tuple[MemberEnd, ...], ...]  # member ends at each point

    @property
    def dimension(self) -> int:
        return self.node_position.shape[1]

    @property
    def n_nodes(self) -> int:
        return self.node_position.shape[0]

    @property
    def n_elements(self) -> int:
        return self.element_member.shape[0]

    @cached_property
    def _point_tree(self) -> cKDTree:
        return cKDTree(self.points)

    @cached_property
    def _node_tree(self) -> cKDTree:
        return cKDTree(self.node_position)

    @cached_property
    def _box(self) -> tuple[np.ndarray, np.ndarray]:
        return self.node_position.min(axis=0) - self.tolerance, self.node_position.max(axis=0) + self.tolerance

    def _near(self, xy: np.ndarray) -> bool:
        """Whether xy lies in the mesh's bounding box (the trees' distances overflow for points far off)."""
        low, high = self._box
        return bool(np.all((low <= xy) & (xy <= high)))

    def find_point(self, xy) -> int | None:
        """Index of the member end point at xy, or None."""
        xy = np.asarray(xy, dtype=float)
        if not self._near(xy):
            return None
        d, i = self._point_tree.query(xy)
        return int(i) if d <= self.tolerance else None

    def find_nodes(self, xy) -> list[int]:
        """All mesh nodes at xy (several at a joint, one inside a member, none elsewhere)."""
        xy = np.asarray(xy, dtype=float)
        if not self._near(xy):
            return []
        return sorted(int(i) for i in self._node_tree.query_ball_point(xy, self.tolerance))

    def member_elements_at(self, member: int, s) -> tuple[np.ndarray, np.ndarray]:
        """Element indices and xi in [0, 1] at arc lengths s (array) of a member."""
        first, last = self.member_first_element[member], self.member_first_element[member + 1]
        m = self.structure.members[member]
        s = np.atleast_1d(np.asarray(s, dtype=float))
        outside = (s < -1e-12 * m.length) | (s > m.length * (1 + 1e-12))
        if np.any(outside):
            raise ModelError(f"member {m.name!r}: arc length {s[outside][0]} outside [0, {m.length}]")
        x = np.clip(s / m.length, 0.0, 1.0) * (last - first)
        k = np.minimum(x.astype(np.int64), last - first - 1)
        return first + k, x - k


def _tolerance(structure: Structure) -> float:
    """Distance below which two member ends are one point: 1e-9 of the structure's extent, and at least
    a few units in the last place of its coordinates, so that a frame far from the origin (at survey
    coordinates, say) joins exactly as at the origin."""
    ends = np.array([m.start + m.end for m in structure.members]).reshape(-1, structure.dimension)
    return max(1e-9 * np.ptp(ends, axis=0).max(), 16 * float(np.spacing(np.abs(ends).max())))


def _check_scales(structure: Structure) -> None:
    """Refuse members too short for the structure they are in, and coordinates too far from the
    origin for its elements: the equations are then lost in round-off."""
    members = structure.members
    ends = np.array([m.start + m.end for m in members]).reshape(-1, structure.dimension)
    far = float(np.abs(ends).max())
    shortest = min(members, key=lambda m: m.length / m.elements)
    if np.spacing(far) > ROUND_OFF_LIMIT * shortest.length / shortest.elements:
        raise ModelError(
            f"coordinates up to {far:g} m carry a round-off of {np.spacing(far):.2g} m, too coarse for the "
            f"{shortest.length / shortest.elements:.3g} m elements of member {shortest.name!r}: "
            "put the origin near the structure"
        )
    extent = float(np.ptp(ends, axis=0).max())
    for m in members:
        if m.length < SHORTEST_MEMBER * extent:
            raise ModelError(
                f"member {m.name!r} is {m.length:.3g} m long, under {SHORTEST_MEMBER:g} of the structure's "
                f"extent ({extent:.3g} m): too short to be solved with the rest"
            )


def _check_overlaps(structure: Structure, tol: float) -> None:
    """Refuse identical and overlapping collinear members; warn of members that cross or touch away
    from their ends, where nothing joins them (a crossing may be intended: a bridge over a member)."""
    members = structure.members
    start = np.array([m.start for m in members], dtype=float)
    end = np.array([m.end for m in members], dtype=float)
    i, j = geometry.segment_pairs(start, end, tol)
    a0, b0, da, db = start[i], start[j], end[i] - start[i], end[j] - start[j]
    la, lb = np.linalg.norm(da, axis=1), np.linalg.norm(db, axis=1)
    collinear, overlap = geometry.collinear_overlaps(a0, da, b0, db, tol)
    for k in np.flatnonzero(collinear & (overlap > tol)):
        first, second = members[i[k]], members[j[k]]
        same = abs(overlap[k] - la[k]) <= tol and abs(la[k] - lb[k]) <= tol
        what = "are the same member twice" if same else f"overlap along {overlap[k]:.3g} m"
        raise ModelError(f"members {first.name!r} and {second.name!r} {what}: each stretch of a frame is one member")
    meet, where = geometry.crossings(a0, da, b0, db, tol)
    for k in np.flatnonzero(meet):
        point = ", ".join(f"{x:.6g}" for x in where[k])
        warnings.warn(
            f"members {members[i[k]].name!r} and {members[j[k]].name!r} cross at ({point}), "
            "where they are not joined (a joint needs both to end there)",
            GeometryWarning,
            stacklevel=4,
        )


def _meet(end_xy: np.ndarray, tol: float, order: np.ndarray) -> np.ndarray:
    """Point index of every member end: ends within tol of each other (transitively) are one point,
    numbered in the order of their first end by `order`."""
    pairs = cKDTree(end_xy).query_pairs(tol, output_type="ndarray")
    n = end_xy.shape[0]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    first = np.full(label.max() + 1, n)
    np.minimum.at(first, label, order)
    renumber = np.empty_like(first)
    renumber[np.argsort(first)] = np.arange(first.size)
    return renumber[label]


def build_mesh(structure: Structure) -> Mesh:
    """Discretize every member into its elements and find the points where member ends meet."""
    members = structure.members
    if not members:
        raise ModelError("the structure has no members")
    _check_scales(structure)
    tol = _tolerance(structure)
    _check_overlaps(structure, tol)
    types = list(dict.fromkeys(t for (_, d), t in ELEMENT_TYPES.items() if d == structure.dimension))
    per_node = np.array([m.element_type.nodes - 1 for m in members])  # nodes added per element
    elements = np.array([m.elements for m in members])
    nodes = elements * per_node + 1
    first_el = np.concatenate([[0], np.cumsum(elements)])
    first_node = np.concatenate([[0], np.cumsum(nodes)])
    start = np.array([m.start for m in members], dtype=float)
    end = np.array([m.end for m in members], dtype=float)
    lengths = np.linalg.norm(end - start, axis=1)
    direction = (end - start) / lengths[:, None]

    node_member = np.repeat(np.arange(len(members)), nodes)
    fraction = (np.arange(first_node[-1]) - first_node[node_member]) / (nodes - 1)[node_member]
    node_position = start[node_member] + fraction[:, None] * (end - start)[node_member]
    node_position[first_node[1:] - 1] = end  # member ends exactly where the user put them
    element_member = np.repeat(np.arange(len(members)), elements)
    element_length = (lengths / elements)[element_member]
    local = np.arange(first_el[-1]) - first_el[element_member]

    type_index = np.array([types.index(m.element_type) for m in members])
    element_group = type_index[element_member]
    element_in_group = np.empty(first_el[-1], dtype=np.int64)
    groups = []
    for t, etype in enumerate(types):
        els = np.flatnonzero(element_group == t)
        element_in_group[els] = np.arange(els.size)
        base = first_node[element_member[els]] + local[els] * (etype.nodes - 1)
        groups.append(ElementGroup(etype, els, base[:, None] + np.arange(etype.nodes)[None, :]))

    end_xy = np.concatenate([start, end])  # member i's start at i, its end at members + i
    member_order = np.concatenate([2 * np.arange(len(members)), 2 * np.arange(len(members)) + 1])
    label = _meet(end_xy, tol, member_order)
    ends: list[list[MemberEnd]] = [[] for _ in range(label.max() + 1)]
    for i in np.lexsort((member_order, label)):  # at each point: by member, a start before an end
        mi, at_start = (int(i), True) if i < len(members) else (int(i) - len(members), False)
        nodes_per_element = members[mi].element_type.nodes
        node = first_node[mi] if at_start else first_node[mi + 1] - 1
        element = first_el[mi] if at_start else first_el[mi + 1] - 1
        ends[label[i]].append(
            MemberEnd(mi, at_start, int(node), int(element), 0 if at_start else nodes_per_element - 1)
        )
    points = np.zeros((len(ends), structure.dimension))
    points[label] = end_xy
    return Mesh(
        structure=structure,
        tolerance=tol,
        node_position=node_position,
        node_direction=direction[node_member],
        member_frame=np.array([geometry.member_frame(t, m.section_y) for t, m in zip(direction, members)]),
        node_member=node_member,
        element_member=element_member,
        element_length=element_length,
        element_group=element_group,
        element_in_group=element_in_group,
        member_first_element=first_el,
        member_first_node=first_node,
        groups=tuple(groups),
        points=points,
        point_ends=tuple(tuple(e) for e in ends),
    )
