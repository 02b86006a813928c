"""Geometry in the plane (d = 2) and in space (d = 3): rotations, angles and frames of members,
the rate of turning vectors, and the tests for members that overlap or cross.

In the plane an angular velocity or a cross product is a number (its z component); in space, a
3-vector. Everything else takes vectors of d components and works out d from them.
"""

import numpy as np


def rotation(theta: float) -> np.ndarray:
    """The planar rotation matrix A(theta) (2 x 2), counter-clockwise."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def rotation_about(axis, angle: float) -> np.ndarray:
    """The rotation (3 x 3) by `angle` about `axis` (right-handed; any nonzero length), by Rodrigues' formula."""
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    K = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u x v over the last axis: its z component (...) for 2-vectors, a 3-vector (..., 3) in space."""
    if u.shape[-1] == 2:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return np.cross(u, v)


def angle_between(t_from: np.ndarray, t_to: np.ndarray) -> float:
    """The angle from direction t_from to t_to: in the plane signed (counter-clockwise positive),
    in (-pi, pi]; in space unsigned, in [0, pi]."""
    if len(t_from) == 2:
        return float(np.arctan2(t_from[0] * t_to[1] - t_from[1] * t_to[0], t_from @ t_to))
    return float(np.arctan2(np.linalg.norm(np.cross(t_from, t_to)), t_from @ t_to))


def rotation_between(t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
    """The rotation (d x d) that turns direction t_from into t_to: in space the one about their
    common normal t_from x t_to (the identity for collinear directions). ValueError for opposite
    directions in space, where no axis is singled out."""
    t_from, t_to = np.asarray(t_from, dtype=float), np.asarray(t_to, dtype=float)
    if t_from.shape[0] == 2:
        return rotation(angle_between(t_from, t_to))
    a, b = t_from / np.linalg.norm(t_from), t_to / np.linalg.norm(t_to)
    normal = np.cross(a, b)
    if np.linalg.norm(normal) <= 1e-12:
        if a @ b < 0.0:
            raise ValueError(f"the directions {tuple(t_from)} and {tuple(t_to)} are opposite: no rotation axis")
        return np.eye(3)
    return rotation_about(normal, angle_between(a, b))


def member_frame(direction: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
    """The orthonormal frame (d x d, columns) of a member along `direction`: its axis first. In the
    plane, the axis and its left normal; in space, the section's y axis is the part of `reference`
    normal to the axis and z = x x y. The default reference is global z x axis (so that a member in
    the x-y plane has the planar frame, and z out of the plane), global x x axis for a member along z.
    `direction` must be a unit vector (it is the frame's first column as given)."""
    t = np.asarray(direction, dtype=float)
    if t.shape[0] == 2:
        return np.array([[t[0], -t[1]], [t[1], t[0]]])
    if reference is None:
        reference = np.cross([0.0, 0.0, 1.0] if abs(t[2]) < 0.999 else [1.0, 0.0, 0.0], t)
    reference = np.asarray(reference, dtype=float)
    y = reference - (reference @ t) * t
    norm = np.linalg.norm(y)
    if norm <= 1e-9 * np.linalg.norm(reference):
        raise ValueError(f"the section's reference vector {tuple(reference)} lies along the member {tuple(t)}")
    y = y / norm
    return np.stack([t, y, np.cross(t, y)], axis=1)


def turned(omega, vectors: np.ndarray) -> np.ndarray:
    """omega x v for vectors v (..., d): their velocity when turning at angular velocity omega (a
    number in the plane, a 3-vector in space)."""
    if vectors.shape[-1] == 2:
        return omega * np.stack([-vectors[..., 1], vectors[..., 0]], axis=-1)
    return np.cross(np.broadcast_to(np.asarray(omega, dtype=float), vectors.shape), vectors)


def segment_pairs(start: np.ndarray, end: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of segments (i < j) whose bounding boxes (grown by tol) overlap: a sweep along the
    axis of the larger extent, so that a long row of segments costs about linear time."""
    lo, hi = np.minimum(start, end) - tol, np.maximum(start, end) + tol
    axis = int(np.argmax(np.ptp(np.concatenate([lo, hi]), axis=0)))
    order = np.argsort(lo[:, axis], kind="stable")
    lo, hi = lo[order], hi[order]
    last = np.searchsorted(lo[:, axis], hi[:, axis], side="right")  # segments k < last[i] start before i ends
    counts = np.maximum(last - np.arange(len(order)) - 1, 0)
    i = np.repeat(np.arange(len(order)), counts)
    j = i + 1 + np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    touch = np.ones(i.shape, dtype=bool)
    for other in range(start.shape[1]):
        if other != axis:
            touch &= (lo[j, other] <= hi[i, other]) & (lo[i, other] <= hi[j, other])
    a, b = order[i[touch]], order[j[touch]]
    return np.minimum(a, b), np.maximum(a, b)


def _off_line(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The distance of the points w (k, d) from the lines through the origin along the unit u (k, d)."""
    if u.shape[1] == 2:
        return np.abs(cross(u, w))
    return np.linalg.norm(np.cross(u, w), axis=1)


def collinear_overlaps(a0, da, b0, db, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """For segments a0 + s da and b0 + t db (k, d each): whether b lies on a's line (both ends within
    tol of it), and the length along which they overlap (<= 0: none)."""
    la = np.linalg.norm(da, axis=1)
    ua = da / la[:, None]
    offsets = np.maximum(_off_line(ua, b0 - a0), _off_line(ua, b0 + db - a0))
    along = np.sort([np.einsum("ij,ij->i", ua, b0 - a0), np.einsum("ij,ij->i", ua, b0 + db - a0)], axis=0)
    return offsets <= tol, np.minimum(la, along[1]) - np.maximum(0.0, along[0])


def crossings(a0, da, b0, db, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """For segments a0 + s da and b0 + t db (k, d each), s, t in [0, 1]: whether they meet (come
    within tol) away from a common end point, at a point of neither's end, and the points (k, d)
    where a comes closest to b. Parallel segments are left to collinear_overlaps."""
    la, lb = np.linalg.norm(da, axis=1), np.linalg.norm(db, axis=1)
    w = b0 - a0
    aa, bb, ab = (np.einsum("ij,ij->i", x, y) for x, y in ((da, da), (db, db), (da, db)))
    aw, bw = np.einsum("ij,ij->i", da, w), np.einsum("ij,ij->i", db, w)
    denominator = aa * bb - ab * ab  # |da x db|^2
    not_parallel = np.sqrt(np.maximum(denominator, 0.0)) > tol * (la + lb)
    with np.errstate(divide="ignore", invalid="ignore"):
        s, t = (aw * bb - bw * ab) / denominator, (aw * ab - bw * aa) / denominator
    closest = a0 + s[:, None] * da
    gap = np.linalg.norm(closest - (b0 + t[:, None] * db), axis=1)
    inside_a = (s >= -tol / la) & (s <= 1 + tol / la)
    inside_b = (t >= -tol / lb) & (t <= 1 + tol / lb)
    at_end_a = (np.abs(s) <= tol / la) | (np.abs(1 - s) <= tol / la)
    at_end_b = (np.abs(t) <= tol / lb) | (np.abs(1 - t) <= tol / lb)
    meet = not_parallel & (gap <= tol) & inside_a & inside_b & ~(at_end_a & at_end_b)
    return meet, closest
