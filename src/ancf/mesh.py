"""Members to elements and nodes: every member gets its own chain of nodes, joint ends included."""

from dataclasses import dataclass

import numpy as np

from ancf.errors import ModelError
from ancf.model import Structure


@dataclass(frozen=True)
class MemberEnd:
    """One member's end at a structure point: which node and element, and the outward direction sign."""

    member: int
    at_start: bool
    node: int
    element: int
    local_node: int  # 0: node A of the element, 1: node B

    @property
    def outward_sign(self) -> float:
        """+1 if the slope r' points out of the member at this end, -1 if it points in."""
        return -1.0 if self.at_start else 1.0


@dataclass(frozen=True)
class Mesh:
    """Nodes (4 coordinates each: position, slope) and elements of all members.

    Node arrays are indexed by *mesh node*; a joint point has one mesh node per member end.
    """

    structure: Structure
    node_xy: np.ndarray  # (nodes, 2) undeformed positions
    node_slope: np.ndarray  # (nodes, 2) undeformed unit slopes (member direction)
    element_nodes: np.ndarray  # (elements, 2) mesh nodes A and B
    element_member: np.ndarray  # (elements,) member index
    element_length: np.ndarray  # (elements,)
    element_EA: np.ndarray
    element_EI: np.ndarray
    element_rho_A: np.ndarray
    member_first_element: np.ndarray  # (members + 1,) element range of each member
    member_first_node: np.ndarray  # (members + 1,) node range of each member
    points: np.ndarray  # (points, 2) distinct member end points
    point_ends: tuple[tuple[MemberEnd, ...], ...]  # member ends at each point

    @property
    def n_nodes(self) -> int:
        return self.node_xy.shape[0]

    @property
    def n_elements(self) -> int:
        return self.element_nodes.shape[0]

    def find_point(self, xy) -> int | None:
        """Index of the member end point at xy, or None."""
        d = np.linalg.norm(self.points - np.asarray(xy), axis=1)
        i = int(np.argmin(d)) if len(d) else -1
        return i if i >= 0 and d[i] <= self.structure.tolerance else None

    def find_nodes(self, xy) -> list[int]:
        """All mesh nodes at xy (several at a joint, one inside a member, none elsewhere)."""
        d = np.linalg.norm(self.node_xy - np.asarray(xy), axis=1)
        return [int(i) for i in np.flatnonzero(d <= self.structure.tolerance)]

    def member_element_at(self, member: int, s: float) -> tuple[int, float]:
        """Element index and xi in [0, 1] at arc length s of a member."""
        first, last = self.member_first_element[member], self.member_first_element[member + 1]
        m = self.structure.members[member]
        if not -1e-12 * m.length <= s <= m.length * (1 + 1e-12):
            raise ModelError(f"member {m.name!r}: arc length {s} outside [0, {m.length}]")
        x = np.clip(s / m.length, 0.0, 1.0) * (last - first)
        k = min(int(x), last - first - 1)
        return int(first + k), float(x - k)


def build_mesh(structure: Structure) -> Mesh:
    """Discretize every member into its elements and find the points where member ends meet."""
    if not structure.members:
        raise ModelError("the structure has no members")
    xy, slope, enodes, emember, elen = [], [], [], [], []
    ea, ei, rho_a = [], [], []
    first_el, first_node = [0], [0]
    points: list[np.ndarray] = []
    ends: list[list[MemberEnd]] = []
    tol = structure.tolerance
    for mi, m in enumerate(structure.members):
        n0 = first_node[-1]
        e0 = first_el[-1]
        t = m.direction
        for k in range(m.elements + 1):
            xy.append(np.array(m.start) + (k / m.elements) * (np.array(m.end) - np.array(m.start)))
            slope.append(t)
        for k in range(m.elements):
            enodes.append((n0 + k, n0 + k + 1))
            emember.append(mi)
            elen.append(m.length / m.elements)
            ea.append(m.EA)
            ei.append(m.EI)
            rho_a.append(m.rho_A)
        first_el.append(e0 + m.elements)
        first_node.append(n0 + m.elements + 1)
        for at_start, p, node, el, local in (
            (True, m.start, n0, e0, 0),
            (False, m.end, n0 + m.elements, e0 + m.elements - 1, 1),
        ):
            end = MemberEnd(mi, at_start, node, el, local)
            for pi, q in enumerate(points):
                if np.linalg.norm(q - np.array(p)) <= tol:
                    ends[pi].append(end)
                    break
            else:
                points.append(np.array(p))
                ends.append([end])
    return Mesh(
        structure=structure,
        node_xy=np.array(xy),
        node_slope=np.array(slope),
        element_nodes=np.array(enodes, dtype=np.int64),
        element_member=np.array(emember, dtype=np.int64),
        element_length=np.array(elen),
        element_EA=np.array(ea),
        element_EI=np.array(ei),
        element_rho_A=np.array(rho_a),
        member_first_element=np.array(first_el, dtype=np.int64),
        member_first_node=np.array(first_node, dtype=np.int64),
        points=np.array(points),
        point_ends=tuple(tuple(e) for e in ends),
    )
