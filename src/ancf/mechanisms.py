"""Free motions found before solving: the parts of a structure that can move without deforming.

A structure with a free motion (a mechanism: a chain of hinges, a square of bars, a bar's inner
node, or a whole structure turning about a single pin) has a singular tangent at its reference
state, so statics cannot start, while dynamics can run it. `free_motion` looks for one in the
static Newton matrix at the reference, constraints included: inverse iteration with a slightly
regularized factorization of the equilibrated matrix gives its softest motion. A stiff matrix
proves there is none; a soft one may also be a fine mesh of a slender member (the condition grows
with the elements and the slenderness), so the motion found counts as free only if it moves every
element rigidly: no element's axial strain or curvature changes by more than RIGID of its turn.
`FreeMotion` names the members it moves and the hinges they turn about.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg

from ancf.elements.base import SectionSample
from ancf.joints import free_members
from ancf.system import System, evaluate

REGULARIZATION = 1e-15  # of the equilibrated matrix's unit entries: the shift that makes it factorable
STIFF = 1e-9  # |A v| of the equilibrated matrix above this for its softest motion, |v| = 1: no free motion
RIGID = 1e-6  # strain and curvature times length, over the turn of the axis: an element moved rigidly
MOVES = 1e-3  # a member moves in a free motion when a node of it moves by this of the largest motion
ITERATIONS = 6  # of inverse iteration (with REGULARIZATION: a hinge between members of 2048 elements, L/h = 1e4, found)


@dataclass(frozen=True)
class FreeMotion:
    """A motion of the reference structure that costs no strain energy and meets every constraint:
    the members it moves, the hinges among them, and the motion (reduced coordinates, largest 1)."""

    members: tuple[str, ...]
    hinges: tuple[tuple[float, ...], ...]
    shape: np.ndarray

    def describe(self) -> str:
        """One sentence: which members move, and about which hinges."""
        names = ", ".join(repr(name) for name in self.members)
        text = f"member {names} moves" if len(self.members) == 1 else f"members {names} move"
        text += " without deforming (a free motion: a mechanism)"
        if self.hinges:
            points = ", ".join(f"({', '.join(f'{x:g}' for x in p)})" for p in self.hinges)
            text += f", turning about the hinge{'s' if len(self.hinges) > 1 else ''} at {points}"
        return text


def free_motion(system: System) -> FreeMotion | None:
    """A free motion of the structure at its reference state, or None if it has none."""
    n = system.n
    if n == 0:
        return None
    _, k_typical = system.typical_mass_and_stiffness()
    data, R = np.zeros(system.pattern.nnz), np.zeros(system.N)
    q0 = system.q0
    evaluate(system.equations(), q0, q0, np.zeros(system.m), k_typical, 0.0, 0.0, 0.0, R, data, True, False)
    A = system.csr(data)
    d = 1.0 / np.sqrt(np.maximum(abs(A).max(axis=1).toarray().ravel(), 1e-300))  # equilibration
    B = sp.diags(d) @ A @ sp.diags(d)
    sign = np.where(np.arange(system.N) < n, 1.0, -1.0)  # a saddle point: coordinates +, multipliers -
    lu = scipy.sparse.linalg.splu((B + sp.diags(REGULARIZATION * sign)).tocsc())
    x = np.random.default_rng(0).standard_normal(system.N)
    for _ in range(ITERATIONS):
        x = lu.solve(x)
        x /= np.linalg.norm(x)
    if np.linalg.norm(B @ x) > STIFF:
        return None
    motion = d[:n] * x[:n]
    if not np.abs(motion).max() > 0 or _deformation(system, motion) > RIGID:  # dependent constraints, or soft
        return None
    return _named(system, motion / np.abs(motion).max())


def mechanism(system: System) -> FreeMotion | None:
    """A free motion that is more than the rigid motion of a part the supports leave free (a
    pendulum on one pin, a structure in free flight: free_members), or None: what a dynamic or modal
    analysis warns of. A part that swings rigidly and has a mechanism inside (a square of bars on one
    pin) gives a motion that mixes both, which is not rigid: it is warned of."""
    motion = free_motion(system)
    if motion is None:
        return None
    names = [m.name for m in system.structure.members]
    groups = [{names.index(name) for name in group} for group in free_members(system.mesh)]
    moving = {names.index(name) for name in motion.members}
    swings = moving <= set().union(*groups) and all(_rigid(system, motion.shape, g) for g in groups if g & moving)
    return None if swings else motion


def _rigid(system: System, motion: np.ndarray, members: set[int]) -> bool:
    """Whether the motion moves the nodes of these members as one rigid body, u = a + w x r (least
    squares; in the plane w along z): a pendulum's swing, not a mechanism within it."""
    mesh, cmap = system.mesh, system.cmap
    nodes = [i for i in range(mesh.n_nodes) if mesh.node_member[i] in members]
    u = cmap.values(motion, [cmap.position_block(i) for i in nodes], rates=True)[:, : mesh.dimension]
    r = mesh.node_position[nodes]
    if mesh.dimension == 2:  # u = a + w (-y, x)
        A = np.zeros((2 * len(nodes), 3))
        A[0::2, 0], A[1::2, 1], A[0::2, 2], A[1::2, 2] = 1.0, 1.0, -r[:, 1], r[:, 0]
    else:  # u = a + w x r = a - [r] w
        A = np.zeros((3 * len(nodes), 6))
        for c in range(3):
            A[c::3, c] = 1.0
        A[0::3, 4], A[0::3, 5] = r[:, 2], -r[:, 1]
        A[1::3, 3], A[1::3, 5] = -r[:, 2], r[:, 0]
        A[2::3, 3], A[2::3, 4] = r[:, 1], -r[:, 0]
    fit = np.linalg.lstsq(A, u.ravel(), rcond=None)[0]
    return np.abs(A @ fit - u.ravel()).max() <= RIGID * np.abs(u).max()


def _deformation(system: System, motion: np.ndarray) -> float:
    """The largest rate of axial strain and of curvature (times the element length) that the motion
    gives an element, over the largest rate at which it turns an element's axis or moves it (over
    the structure's size): 0 for a rigid motion of every element."""
    deformation, movement = 0.0, 0.0
    for g, group in enumerate(system.mesh.groups):
        if group.elements.size:
            rate, L = _section_rates(system, g, motion)
            curvature = np.abs(rate.curvature).reshape(L.size, -1).max(axis=1)
            deformation = max(deformation, np.abs(rate.strain).max(), (curvature * L).max())
            turn = np.linalg.norm(rate.tangent, axis=-1).max()
            movement = max(movement, turn, np.linalg.norm(rate.position, axis=-1).max() / system.size)
    return deformation / movement


def _section_rates(system: System, group: int, motion: np.ndarray) -> tuple[SectionSample, np.ndarray]:
    """The rates of strain, curvature, position and tangent that the motion gives the group's elements
    at their sample points (central differences: exact for the linear part), a row per point, and
    each point's element length."""
    mesh_group = system.mesh.groups[group]
    etype, elements = mesh_group.element_type, mesh_group.elements
    points = etype.sample_points(system.integration)
    e0 = np.repeat(system.element_values(system.q0, group), points.size, axis=0)
    de = np.repeat(system.element_values(motion, group, rates=True), points.size, axis=0)
    L, xi = np.repeat(system.mesh.element_length[elements], points.size), np.tile(points, elements.size)
    h = 1e-6 / np.abs(motion).max()
    ahead, behind = (etype.section_values(e0 + sign * h * de, L, xi) for sign in (1.0, -1.0))
    fields = ("strain", "curvature", "position", "tangent")
    return SectionSample(*((getattr(ahead, f) - getattr(behind, f)) / (2.0 * h) for f in fields)), L


def _named(system: System, motion: np.ndarray) -> FreeMotion:
    """The members whose nodes the motion moves, and the hinges where they meet."""
    mesh, cmap, structure = system.mesh, system.cmap, system.structure
    nodes = np.arange(mesh.n_nodes)
    moved = np.linalg.norm(cmap.values(motion, [cmap.position_block(i) for i in nodes], rates=True), axis=-1)
    if not moved.max() > 0:  # only orientations turn: name the members by every coordinate
        moved = np.array([np.abs(cmap.node_values(motion, i, rates=True)).max() for i in nodes])
    moving = np.unique(mesh.node_member[moved >= MOVES * moved.max()])
    names = tuple(structure.members[i].name for i in moving)
    hinges = tuple(
        tuple(float(x) for x in mesh.points[joint.point])
        for joint in cmap.joints
        if joint.method == "hinge" and any(end.member in moving for end in mesh.point_ends[joint.point])
    )
    return FreeMotion(names, hinges, motion)
