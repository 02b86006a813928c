"""Strain, curvature and section forces along members and on each side of every joint.

Two joint strains are reported for every member end at a joint:
- kinematic: the Green-Lagrange strain (|r'|^2 - 1)/2 of the end node's slope;
- force balance (PHYSICS.md section 2, method R): the axial component N of the force the member's
  end element exerts on the joint (elastic force plus inertia share minus load share), N/(EA).
"""

from dataclasses import dataclass

import numpy as np

from ancf.elements import cable2d
from ancf.system import System


@dataclass(frozen=True)
class SectionValues:
    """Values at points of a member: Green-Lagrange strain, curvature, EA eps, EI kappa, position."""

    s: np.ndarray
    strain: np.ndarray
    curvature: np.ndarray
    axial_force: np.ndarray
    moment: np.ndarray
    position: np.ndarray  # (points, 2)


@dataclass(frozen=True)
class JointSide:
    """One member's end at a joint: kinematic and force-balance values."""

    joint: int
    xy: tuple[float, float]
    method: str
    member: str
    end: str  # "start" or "end" of the member
    strain: float  # kinematic, from the slope length
    curvature: float
    moment: float
    force_axial: float  # N from the joint's force balance, tension positive
    force_strain: float  # N / EA
    force: tuple[float, float]  # f_j = Q_int + M a - Q_ext of the end element, position rows at the joint


def member_values(system: System, q: np.ndarray, member: str, s) -> SectionValues:
    """Strain, curvature and section forces at arc lengths s (scalar or array) of a member."""
    mesh = system.mesh
    mi = [m.name for m in system.structure.members].index(system.structure.member(member).name)
    m = system.structure.members[mi]
    full = system.cmap.expand(q)
    s = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.empty((s.size, 3))
    pos = np.empty((s.size, 2))
    S = np.empty(4)
    for i, si in enumerate(s):
        el, xi = mesh.member_element_at(mi, si)
        e = full[mesh.element_nodes[el]].ravel()
        L = mesh.element_length[el]
        cable2d.strain_curvature(e, L, xi, out[i])
        cable2d.shape_functions(xi, L, S)
        pos[i] = S @ e.reshape(4, 2)
    return SectionValues(s, out[:, 0], out[:, 1], m.EA * out[:, 0], m.EI * out[:, 1], pos)


def along_member(system: System, q: np.ndarray, member: str, points_per_element: int = 8) -> SectionValues:
    """Values at evenly spaced points of every element of a member, both element ends included."""
    m = system.structure.member(member)
    s = np.linspace(0.0, m.length, m.elements * points_per_element + 1)
    return member_values(system, q, member, s)


def joint_sides(system: System, q: np.ndarray, a: np.ndarray | None = None) -> list[JointSide]:
    """Values on every side of every joint at coordinates q and accelerations a (None: statics)."""
    mesh, cmap = system.mesh, system.cmap
    full = cmap.expand(q)
    acc = None if a is None else cmap.expand_rate(a)
    vals = np.empty(3)
    sides = []
    for j, joint in enumerate(cmap.joints):
        for end in joint.ends:
            m = system.structure.members[end.member]
            el = end.element
            nodes = mesh.element_nodes[el]
            e = full[nodes].ravel()
            L = mesh.element_length[el]
            f, _ = cable2d.element_force(e, L, m.EA, m.EI, system.integration, with_tangent=False)
            force = f - system.element_loads[el]
            if acc is not None:
                force = force + cable2d.mass_matrix(L, m.rho_A) @ acc[nodes].ravel()
            rows = slice(4 * end.local_node, 4 * end.local_node + 2)
            slope = e[4 * end.local_node + 2 : 4 * end.local_node + 4]
            t_out = end.outward_sign * slope / np.linalg.norm(slope)
            N = float(force[rows] @ t_out)
            cable2d.strain_curvature(e, L, float(end.local_node), vals)
            sides.append(
                JointSide(
                    joint=j,
                    xy=joint.xy,
                    method=joint.method,
                    member=m.name,
                    end="start" if end.at_start else "end",
                    strain=float(vals[0]),
                    curvature=float(vals[1]),
                    moment=m.EI * float(vals[1]),
                    force_axial=N,
                    force_strain=N / m.EA,
                    force=tuple(force[rows]),
                )
            )
    return sides
