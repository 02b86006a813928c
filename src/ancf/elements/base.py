"""What an element type declares, and the compiled entry points through which assembly calls its kernels.

An element type is a declaration (`ElementType`: its node type, which owns the nodal coordinate
blocks and the dimension, the nodes per element, the member properties it needs, its quadrature
options) plus kernels that work on a batch of up to CHUNK elements at once. Assembly, joints,
post-processing and output read the declaration; none of them knows how many coordinates an
element has.

The batch work array of every element type has ``batch_rows`` rows of CHUNK values, one value
per element of the batch: rows ``[0, c)`` hold the element coordinates E, ``[c, 2c)`` their
velocities or accelerations A and ``[2c, 3c)`` the element forces F (c = coordinates per
element); the element's own rows (parameters, scratch) follow. Packed upper triangles of the
element tangents go to a separate array K of shape (packed, CHUNK).

Compiled code reaches an element type's kernels through the generic functions below
(ancf.dispatch), resolved at compile time from the type of the element's parameters, a
NamedTuple class of the element module, which registers its kernels for it.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ancf.dispatch import generic
from ancf.elements.nodes import Block, NodeType

CHUNK = 64


@dataclass(frozen=True)
class ElementType:
    """The declaration of an element type: what the rest of ancf may know about it."""

    name: str
    node_type: NodeType
    nodes: int  # per element
    properties: tuple[str, ...]  # member properties each element needs (ancf.model.Member), e.g. ("EA", "EI", "rho_A")
    integrations: tuple[str, ...]  # quadrature options, the default first
    batch_rows: int  # rows of the batch work array
    parameters: Callable  # (lengths, {property: values}, integration) -> the kernels' parameters
    mass_matrices: Callable  # (parameters) -> (elements, c, c)
    load_vectors: Callable  # (parameters, force per length (elements, dimension)) -> (elements, c)
    section_values: Callable  # (e (..., p, c), lengths (p,), xi (p,)) -> SectionSample of arrays (..., p)
    sample_points: Callable  # (integration) -> xi in [0, 1] where the axial strain is meaningful
    section_moment: Callable  # (curvature of a SectionSample, {property: (p,)}) -> the moment, as the curvature

    @property
    def dimension(self) -> int:
        return self.node_type.dimension

    @property
    def blocks(self) -> tuple[Block, ...]:
        return self.node_type.blocks

    @property
    def node_coordinates(self) -> int:
        return self.node_type.size

    @property
    def coordinates(self) -> int:
        return self.nodes * self.node_coordinates

    @property
    def packed(self) -> int:
        """Entries of the packed upper triangle of an element matrix."""
        return self.coordinates * (self.coordinates + 1) // 2

    def block_slice(self, node: int, block: Block) -> slice:
        """Where `block` of the element's node `node` (0 .. nodes - 1) sits in its coordinates."""
        start = node * self.node_coordinates + sum(b.size for b in self.blocks[: self.node_type.block_index(block)])
        return slice(start, start + block.size)

    def slot_block_start(self) -> np.ndarray:
        """For every element coordinate, the index of the first coordinate of its block."""
        starts = []
        for node in range(self.nodes):
            start = node * self.node_coordinates
            for block in self.blocks:
                starts += [start] * block.size
                start += block.size
        return np.array(starts, dtype=np.int64)

    def upper_pairs(self) -> np.ndarray:
        """(packed, 2): the (i, j), i <= j, of each entry of a packed upper triangle, row by row."""
        c = self.coordinates
        return np.array([(i, j) for i in range(c) for j in range(i, c)], dtype=np.int64)

    def unpack(self, packed: np.ndarray) -> np.ndarray:
        """The symmetric (c, c) matrix of a packed upper triangle."""
        i, j = self.upper_pairs().T
        k = np.empty((self.coordinates, self.coordinates))
        k[i, j] = packed
        k[j, i] = packed
        return k


@dataclass(frozen=True)
class SectionSample:
    """Values at points of elements: axial strain, curvature (0 for bars), position (k, dimension),
    unit tangent of the axis (k, dimension)."""

    strain: np.ndarray
    curvature: np.ndarray
    position: np.ndarray
    tangent: np.ndarray


@generic(inline="always")
def batch_forces(parameters, start, nb, w, K, with_tangent, with_inertia):
    """Elastic forces (and, with_inertia, inertia forces M_e a_e) of elements start .. start + nb - 1
    from rows E (and A) of w into rows F; with_tangent, their packed tangents into K[:, :nb]."""


@generic(inline="always")
def batch_energies(parameters, start, nb, w):
    """(kinetic, strain) energy summed over the batch (velocities in rows A, coordinates in rows E)."""


@generic(inline="always")
def coordinates(parameters):
    """The element type's coordinates per element, a compile-time constant (loops over them unroll)."""
