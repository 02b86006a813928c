"""Node types: what the coordinates of a node mean.

A node's coordinates come in blocks. The first is always its position; the others hold vectors
that turn with the material at the node: one slope ``r' = dr/ds`` (a gradient-deficient beam),
or the gradient matrix of a fully parameterized node as one block, because a joint's rotation
mixes its columns. The node type owns everything that reads them, so that joints, supports,
loads, drives, initial conditions and post-processing ask it and never a block's name:

- the reference values of its blocks from a position and the member's frame;
- the action of a rigid motion (a rotation, or a velocity with an angular velocity);
- the clamp rule (each vector keeps its direction, and only its length is free);
- the map of method T (a joint's shared orientation to a member's, constant);
- its orientation measure (the slope's angle in the plane);
- the constraint kind of method C and the load kind by which a concentrated moment acts on it.
"""

from dataclasses import dataclass

import numpy as np

from ancf import geometry
from ancf.constraints.gradient_frames import GradientFrames
from ancf.constraints.slope_angle import SlopeAngle
from ancf.constraints.slope_directions import SlopeDirections
from ancf.loads.gradient_moments import GradientMoments
from ancf.loads.moments import PlanarMoments
from ancf.loads.space_moments import SpaceMoments


@dataclass(frozen=True)
class Block:
    """A block of a node's coordinates: a position (vectors = 0) or `vectors` vectors of the node's
    dimension that turn with the material (a slope: 1); `meaning` names it for messages. An
    `invariant` block holds numbers that no rigid motion changes (a joint's own coordinates, such as
    the length ratio of two collinear slopes); it belongs to no node type."""

    name: str
    size: int
    meaning: str
    vectors: int = 0
    invariant: bool = False

    @property
    def is_position(self) -> bool:
        return self.vectors == 0 and not self.invariant


@dataclass(frozen=True)
class NodeType:
    """The coordinates of a node: its blocks, position first, and the kinds that act on its
    orientation block (None for a node without one)."""

    name: str
    dimension: int
    blocks: tuple[Block, ...]
    rigid_joint: type | None = None  # the constraint kind of method C between two nodes' orientations
    moments: type | None = None  # the load kind of concentrated moments on the orientation

    @property
    def objective_joint_maps(self) -> bool:
        """Whether method T's maps (joint_map) commute with every rigid rotation: in the plane, where
        all rotations share one axis, and for gradient matrices (J Q^i); not for single slopes in
        space (A^i R g differs from R A^i g unless R turns about A^i's axis)."""
        return self.dimension == 2 or self.orientation is None or self.orientation.vectors > 1

    def __post_init__(self):
        assert self.blocks[0].is_position and all(not b.is_position for b in self.blocks[1:])
        assert all(b.size == self.dimension * max(b.vectors, 1) for b in self.blocks)

    @property
    def size(self) -> int:
        """Coordinates per node."""
        return sum(b.size for b in self.blocks)

    @property
    def position(self) -> Block:
        return self.blocks[0]

    @property
    def orientation(self) -> Block | None:
        """The block of vectors that turn with the node (None: a point, such as a bar's node)."""
        return self.blocks[1] if len(self.blocks) > 1 else None

    def block_index(self, block: Block) -> int:
        return self.blocks.index(block)

    def reference(self, positions: np.ndarray, frames: np.ndarray) -> list[np.ndarray]:
        """The values (k, size) of every block at k points (k, d) of members with frames (k, d, d),
        axis first: the position, and the first columns of the frame for each block of vectors."""
        return [positions if b.is_position else _columns(frames, b.vectors) for b in self.blocks]

    def orientation_reference(self, frame: np.ndarray) -> np.ndarray:
        """The orientation block's value (size,) on a member with this frame (d x d)."""
        return _columns(frame[None], self.orientation.vectors)[0]

    def rates(self, block: Block, values: np.ndarray, velocity, angular_velocity, about) -> np.ndarray:
        """The rates (k, size) of a block's values (k, size) under the rigid motion v(r) = velocity +
        angular_velocity x (r - about): positions move so, vectors turn."""
        if block.invariant:
            return np.zeros_like(values)
        d = self.dimension
        turned = geometry.turned(angular_velocity, values.reshape(values.shape[0], -1, d)).reshape(values.shape)
        if not block.is_position:
            return turned
        return turned + (np.asarray(velocity, dtype=float) - geometry.turned(angular_velocity, np.asarray(about)))

    def rotated(self, block: Block, R: np.ndarray) -> np.ndarray:
        """The map of a block's values under the rigid rotation R about the origin (size x size)."""
        if block.invariant:
            return np.eye(block.size)
        return np.kron(np.eye(max(block.vectors, 1)), R)

    def clamp_map(self, reference: np.ndarray) -> np.ndarray:
        """The clamp of an orientation block of this reference value: each vector keeps its direction
        and gets one coordinate, its length (reference 1): values = map @ lengths, map (size, vectors)."""
        block = self.orientation
        vectors = reference.reshape(block.vectors, self.dimension)
        columns = [np.zeros(block.size) for _ in vectors]
        for k, v in enumerate(vectors):
            columns[k][k * self.dimension : (k + 1) * self.dimension] = v
        return np.stack(columns, axis=1)

    def joint_map(self, frame_joint: np.ndarray, frame_member: np.ndarray) -> np.ndarray:
        """Method T's constant map from a joint's orientation coordinates to a member's, for the
        frames (d x d) of the member whose orientation the joint takes and of this member.

        A single slope is turned, ``r'_i = A^i g`` with A^i the rotation between the members' axes
        (-I for members on one line that point apart, which turns with anything);
        a gradient matrix is multiplied from the right, ``J_i = J Q^i`` with ``Q^i = F_joint^T F_i``,
        which a rigid rotation of the joint (J -> R J) carries along."""
        block = self.orientation
        if block.vectors == 1:
            if frame_joint[:, 0] @ frame_member[:, 0] < -1.0 + 1e-12:  # on one line, pointing apart
                return -np.eye(self.dimension)
            return geometry.rotation_between(frame_joint[:, 0], frame_member[:, 0])
        Q = frame_joint.T @ frame_member
        return np.kron(Q.T, np.eye(self.dimension))

    def angle(self, values: np.ndarray) -> np.ndarray:
        """The orientation measure of a planar slope: its angle from +x, (...,) for values (..., 2)."""
        if self.dimension != 2 or self.orientation is None or self.orientation.vectors != 1:
            raise NotImplementedError(f"node type {self.name!r} has no planar slope angle")
        return np.arctan2(values[..., 1], values[..., 0])


def _columns(frames: np.ndarray, count: int) -> np.ndarray:
    """The first `count` columns of frames (k, d, d), one after the other: (k, count d)."""
    return np.ascontiguousarray(np.swapaxes(frames[:, :, :count], 1, 2)).reshape(frames.shape[0], -1)


POINT_2D = NodeType("point (planar)", 2, (Block("r", 2, "position"),))
"""A planar point: a bar's node."""

POINT_SLOPE_2D = NodeType(
    "point and slope (planar)",
    2,
    (Block("r", 2, "position"), Block("r_s", 2, "slope", vectors=1)),
    rigid_joint=SlopeAngle,
    moments=PlanarMoments,
)
"""A planar point with its slope r' = dr/ds: a node of the planar gradient-deficient beam."""

POINT_3D = NodeType("point (in space)", 3, (Block("r", 3, "position"),))
"""A point in space: a bar's node."""

POINT_SLOPE_3D = NodeType(
    "point and slope (in space)",
    3,
    (Block("r", 3, "position"), Block("r_s", 3, "slope", vectors=1)),
    rigid_joint=SlopeDirections,
    moments=SpaceMoments,
)
"""A point in space with its slope r' = dr/ds: a node of the gradient-deficient beam in space (the cable)."""

POINT_GRADIENTS_3D = NodeType(
    "point and gradients (in space)",
    3,
    (Block("r", 3, "position"), Block("r_xyz", 9, "gradients", vectors=3)),
    rigid_joint=GradientFrames,
    moments=GradientMoments,
)
"""A point in space with the gradient matrix [r_x r_y r_z] of the position field, one block of three
vectors: a node of a fully parameterized beam, whose section turns and deforms with the node."""
