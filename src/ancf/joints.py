"""Slope-discontinuity methods and supports as a constant linear map plus nonlinear constraints.

The mesh gives every member its own nodes. Each mesh node has two blocks of two coordinates,
position and slope. The solver works with reduced coordinates `q~`; every block of a mesh
node is a constant linear function of at most two of them,

    block = T @ q~[idx] + offset,        (T: 2 x 2, idx: 2, unused entries -1)

which is the map ``q = B q~ + d`` of PHYSICS.md section 2 stored block by block.

- Method T (transformation): all member ends at a joint share the joint position and one
  joint slope g; member i's slope is ``A^i g`` with A^i the constant rotation by its angle.
- Method C (constraint): the ends share the position, each keeps its own slope, and one
  nonlinear constraint per extra member, ``r'_k x (A(theta) r'_j) = 0``, fixes the angle.
- Pinned: position fixed (offset only). Clamped: position fixed and every slope at the
  point keeps its direction, ``r' = s t0`` with one coordinate s.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from ancf.errors import ModelError
from ancf.mesh import MemberEnd, Mesh

POSITION, SLOPE = 0, 1


def rotation(theta: float) -> np.ndarray:
    """The 2x2 rotation matrix A(theta)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def angle_between(t_from: np.ndarray, t_to: np.ndarray) -> float:
    """Counter-clockwise angle from direction t_from to direction t_to, in (-pi, pi]."""
    return float(np.arctan2(t_from[0] * t_to[1] - t_from[1] * t_to[0], t_from @ t_to))


@dataclass(frozen=True)
class JointInfo:
    """A joint: its point, the method, and the member ends it joins."""

    point: int
    xy: tuple[float, float]
    method: str
    ends: tuple[MemberEnd, ...]


@dataclass(frozen=True)
class SlopeConstraints:
    """Constraints r'_k x (A(theta) r'_j) = 0 between slope blocks of mesh nodes j and k."""

    node_j: np.ndarray  # (m,)
    node_k: np.ndarray  # (m,)
    cos_theta: np.ndarray
    sin_theta: np.ndarray
    joint: np.ndarray  # (m,) index into CoordinateMap.joints

    @property
    def count(self) -> int:
        return self.node_j.shape[0]


@dataclass(frozen=True)
class CoordinateMap:
    """Reduced coordinates of a meshed structure and the constraints between them."""

    idx: np.ndarray  # (nodes, 2 blocks, 2) reduced coordinate index or -1
    T: np.ndarray  # (nodes, 2 blocks, 2 components, 2 reduced) coefficients
    offset: np.ndarray  # (nodes, 2 blocks, 2)
    q0: np.ndarray  # (n,) reduced coordinates of the undeformed structure
    joints: tuple[JointInfo, ...]
    constraints: SlopeConstraints
    point_position: np.ndarray  # (points, 2) reduced indices of each point's position or -1

    @property
    def n(self) -> int:
        return self.q0.shape[0]

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Mesh-node coordinates (nodes, 4) from reduced coordinates q."""
        vals = np.where(self.idx >= 0, q[np.maximum(self.idx, 0)], 0.0)
        full = np.einsum("nbcj,nbj->nbc", self.T, vals) + self.offset
        return full.reshape(-1, 4)

    def expand_rate(self, v: np.ndarray) -> np.ndarray:
        """Mesh-node velocities or accelerations (nodes, 4) from reduced ones (no offset)."""
        vals = np.where(self.idx >= 0, v[np.maximum(self.idx, 0)], 0.0)
        return np.einsum("nbcj,nbj->nbc", self.T, vals).reshape(-1, 4)


class _Builder:
    """Hands out reduced coordinates and fills the block tables."""

    def __init__(self, n_nodes: int):
        self.idx = -np.ones((n_nodes, 2, 2), dtype=np.int64)
        self.T = np.zeros((n_nodes, 2, 2, 2))
        self.offset = np.zeros((n_nodes, 2, 2))
        self.q0: list[float] = []

    def new(self, initial_values) -> list[int]:
        first = len(self.q0)
        self.q0.extend(float(v) for v in initial_values)
        return list(range(first, len(self.q0)))

    def set_block(self, node: int, block: int, dofs: list[int], T: np.ndarray, offset=(0.0, 0.0)):
        self.idx[node, block, : len(dofs)] = dofs
        self.T[node, block, :, : len(dofs)] = T
        self.offset[node, block] = offset


def _resolve_joints(mesh: Mesh) -> dict[int, str]:
    """Method of every point where two or more member ends meet; checks explicit joints."""
    structure = mesh.structure
    names = [m.name for m in structure.members]
    methods = {p: structure.joint_method for p, ends in enumerate(mesh.point_ends) if len(ends) > 1}
    for joint in structure.joints:
        where = f"joint at {joint.point}"
        p = mesh.find_point(joint.point)
        if joint.members is not None:
            for name in joint.members:
                if name not in names:
                    raise ModelError(f"{where}: no member called {name!r}")
                m = structure.members[names.index(name)]
                if p is None or all(e.member != names.index(name) for e in mesh.point_ends[p]):
                    raise ModelError(
                        f"{where}: member {name!r} does not end there (its ends are {m.start} and {m.end}); "
                        "the members of a joint must meet at the joint point"
                    )
            if len(set(joint.members)) < 2:
                raise ModelError(f"{where}: a joint needs at least two different members")
            others = {names[e.member] for e in mesh.point_ends[p]} - set(joint.members)
            if others:
                raise ModelError(f"{where}: members {sorted(others)} also end there; list every member of the joint")
        if p is None or len(mesh.point_ends[p]) < 2:
            found = "no member ends" if p is None else f"only member {names[mesh.point_ends[p][0].member]!r} ends"
            raise ModelError(f"{where}: {found} there, so there are no members to join")
        methods[p] = joint.method
    return methods


def _support_kinds(mesh: Mesh) -> dict[int, str]:
    """Support kind at every supported mesh node (all nodes at a joint point share it)."""
    kinds: dict[int, str] = {}
    for support in mesh.structure.supports:
        nodes = mesh.find_nodes(support.point)
        if not nodes:
            raise ModelError(f"{support.kind} support at {support.point}: no mesh node there")
        for node in nodes:
            if node in kinds:
                raise ModelError(f"support at {support.point}: the point is supported twice")
            kinds[node] = support.kind
    return kinds


def build_coordinate_map(mesh: Mesh) -> CoordinateMap:
    """Reduced coordinates of the meshed structure for its joints and supports."""
    methods = _resolve_joints(mesh)
    supports = _support_kinds(mesh)
    b = _Builder(mesh.n_nodes)
    point_of_node = {e.node: p for p, ends in enumerate(mesh.point_ends) for e in ends}
    point_position = -np.ones((len(mesh.point_ends), 2), dtype=np.int64)
    joints: list[JointInfo] = []
    constraints: list[tuple[int, int, float, int]] = []

    def position_block(nodes: list[int]) -> list[int]:
        xy = mesh.node_xy[nodes[0]]
        if supports.get(nodes[0]) is None:
            dofs = b.new(xy)
            for node in nodes:
                b.set_block(node, POSITION, dofs, np.eye(2))
            return dofs
        for node in nodes:
            b.set_block(node, POSITION, [], np.zeros((2, 0)), xy)
        return [-1, -1]

    def slope_group(nodes: list[int]) -> None:
        """One slope for all `nodes`, each rotated by its constant angle to the first."""
        t_ref = mesh.node_slope[nodes[0]]
        if supports.get(nodes[0]) == "clamped":
            dofs, basis = b.new([1.0]), t_ref.reshape(2, 1)
        else:
            dofs, basis = b.new(t_ref), np.eye(2)
        for node in nodes:
            A = rotation(angle_between(t_ref, mesh.node_slope[node]))
            b.set_block(node, SLOPE, dofs, A @ basis)

    # number the coordinates in mesh-node order, a whole joint when its first node comes up,
    # so that a chain of members gives a banded matrix
    done_points: set[int] = set()
    for node in range(mesh.n_nodes):
        p = point_of_node.get(node)
        if p is None:
            position_block([node])
            slope_group([node])
            continue
        if p in done_points:
            continue
        done_points.add(p)
        ends = mesh.point_ends[p]
        nodes = [e.node for e in ends]
        point_position[p] = position_block(nodes)
        method = methods.get(p)
        if method is None or method == "transformation":
            slope_group(nodes)
        else:
            for k, end_node in enumerate(nodes):
                slope_group([end_node])
                if k > 0 and supports.get(end_node) != "clamped":
                    theta = angle_between(mesh.node_slope[nodes[0]], mesh.node_slope[end_node])
                    constraints.append((nodes[0], end_node, theta, len(joints)))
        if method is not None:
            joints.append(JointInfo(p, tuple(mesh.points[p]), method, ends))

    cons = np.array(constraints, dtype=float).reshape(-1, 4)
    return CoordinateMap(
        idx=b.idx,
        T=b.T,
        offset=b.offset,
        q0=np.array(b.q0),
        joints=tuple(joints),
        constraints=SlopeConstraints(
            node_j=cons[:, 0].astype(np.int64),
            node_k=cons[:, 1].astype(np.int64),
            cos_theta=np.cos(cons[:, 2]),
            sin_theta=np.sin(cons[:, 2]),
            joint=cons[:, 3].astype(np.int64),
        ),
        point_position=point_position,
    )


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
    for support in structure.supports:
        for node in mesh.find_nodes(support.point):
            member = int(np.searchsorted(mesh.member_first_node, node, side="right") - 1)
            held.setdefault(root(member), []).append(support)
    free = []
    for r in sorted({root(i) for i in range(len(parent))}):
        s = held.get(r, [])
        points = {sup.point for sup in s}
        if not (any(sup.kind == "clamped" for sup in s) or len(points) >= 2):
            free.append([m.name for i, m in enumerate(structure.members) if root(i) == r])
    return free


def constraint_dofs(cmap: CoordinateMap) -> np.ndarray:
    """(m, 4) reduced coordinates of each slope constraint: slope of node j, then of node k."""
    c = cmap.constraints
    return np.concatenate([cmap.idx[c.node_j, SLOPE], cmap.idx[c.node_k, SLOPE]], axis=1)


@njit(cache=True)
def assemble_slope_constraints(
    q, lam, scale, idx, T, node_j, node_k, cos_t, sin_t, n, R, data, jac_pos, hess_pos, with_tangent
):
    """Constraints C_i = r'_k x (A(theta_i) r'_j) scaled by `scale`.

    Adds scale * C_q^T lam to R[:n] and writes scale * C into R[n:]; if with_tangent, adds
    scale * C_q to rows n + i and columns n + i (jac_pos (m, 2, 4): row entries, column entries)
    and scale * lam_i * C_qq to the coordinate block (hess_pos (m, 4, 4)).
    """
    g = np.empty(4)
    for i in range(node_j.shape[0]):
        nj, nk = node_j[i], node_k[i]
        c, s = cos_t[i], sin_t[i]
        # slopes (slope blocks carry no offset)
        rj0 = rj1 = rk0 = rk1 = 0.0
        for a in range(2):
            dj, dk = idx[nj, 1, a], idx[nk, 1, a]
            if dj >= 0:
                rj0 += T[nj, 1, 0, a] * q[dj]
                rj1 += T[nj, 1, 1, a] * q[dj]
            if dk >= 0:
                rk0 += T[nk, 1, 0, a] * q[dk]
                rk1 += T[nk, 1, 1, a] * q[dk]
        w0 = c * rj0 - s * rj1  # w = A r'_j
        w1 = s * rj0 + c * rj1
        R[n + i] = scale * (rk0 * w1 - rk1 * w0)
        # dC/dr'_k = J w = (w1, -w0); dC/dr'_j = -A^T J r'_k, J r'_k = (rk1, -rk0)
        gk0, gk1 = w1, -w0
        gj0 = -(c * rk1 + s * (-rk0))
        gj1 = -(-s * rk1 + c * (-rk0))
        for a in range(2):
            g[a] = T[nj, 1, 0, a] * gj0 + T[nj, 1, 1, a] * gj1
            g[2 + a] = T[nk, 1, 0, a] * gk0 + T[nk, 1, 1, a] * gk1
        for a in range(2):
            dj, dk = idx[nj, 1, a], idx[nk, 1, a]
            if dj >= 0:
                R[dj] += scale * lam[i] * g[a]
            if dk >= 0:
                R[dk] += scale * lam[i] * g[2 + a]
        if with_tangent:
            for a in range(4):
                for side in range(2):  # each of the pair may be -1 (a fixed coordinate, or storage of one triangle)
                    if jac_pos[i, side, a] >= 0:
                        data[jac_pos[i, side, a]] += scale * g[a]
            # d2C/(dr'_k dr'_j) = J A = [[s, c], [-c, s]]; in reduced slots T_k^T J A T_j
            for a in range(2):
                for b in range(2):
                    v = 0.0
                    for x in range(2):
                        tk = T[nk, 1, x, a]
                        v += tk * ((s if x == 0 else -c) * T[nj, 1, 0, b] + (c if x == 0 else s) * T[nj, 1, 1, b])
                    v *= scale * lam[i]
                    for p in (hess_pos[i, 2 + a, b], hess_pos[i, b, 2 + a]):
                        if p >= 0:
                            data[p] += v


def slope_constraint_values(cmap: CoordinateMap, q: np.ndarray) -> np.ndarray:
    """C(q), unscaled, of every slope constraint."""
    c = cmap.constraints
    full = cmap.expand(q)
    rj, rk = full[c.node_j, 2:], full[c.node_k, 2:]
    w = np.stack([c.cos_theta * rj[:, 0] - c.sin_theta * rj[:, 1], c.sin_theta * rj[:, 0] + c.cos_theta * rj[:, 1]], 1)
    return rk[:, 0] * w[:, 1] - rk[:, 1] * w[:, 0]
