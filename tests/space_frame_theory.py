"""Linear theory of space frames by the direct stiffness method, independent of ancf's elements.

Each member is one 12-dof Euler-Bernoulli element (axial EA, torsion GJ, bending EI_z in its
section's x-y plane and EI_y in its x-z plane, St. Venant torsion without warping), exact for loads
at member ends. The section's axes are given per member (rows: axis, section y, section z); node
dofs are the displacement and the rotation vector. Member ends at a point share all six (rigid
joints); "clamped" supports fix all six, "pinned" the displacement.
"""

import numpy as np


def local_stiffness(L: float, EA: float, GJ: float, EI_y: float, EI_z: float) -> np.ndarray:
    """(12, 12) in the member's axes: dofs (u, v, w, theta_x, theta_y, theta_z) at each end."""
    k = np.zeros((12, 12))
    axial, torsion = EA / L, GJ / L
    for first, stiffness in ((0, axial), (3, torsion)):  # u and theta_x at both ends
        k[first, first] = k[first + 6, first + 6] = stiffness
        k[first, first + 6] = k[first + 6, first] = -stiffness
    # bending in the x-y plane (v, theta_z) with EI_z, and in the x-z plane (w, theta_y) with EI_y,
    # where theta_y = -w'
    for (v, r), EI, s in (((1, 5), EI_z, 1.0), ((2, 4), EI_y, -1.0)):
        c = EI / L**3
        dofs = (v, r, v + 6, r + 6)
        block = c * np.array(
            [
                [12, s * 6 * L, -12, s * 6 * L],
                [s * 6 * L, 4 * L * L, -s * 6 * L, 2 * L * L],
                [-12, -s * 6 * L, 12, -s * 6 * L],
                [s * 6 * L, 2 * L * L, -s * 6 * L, 4 * L * L],
            ]
        )
        k[np.ix_(dofs, dofs)] = block
    return k


class SpaceFrame:
    """Points, members (with their section axes and stiffnesses), supports and point loads."""

    def __init__(self):
        self.points: list[np.ndarray] = []
        self.members: list[tuple] = []
        self.fixed: dict[int, str] = {}
        self.loads: dict[int, np.ndarray] = {}

    def point(self, xyz) -> int:
        xyz = np.asarray(xyz, dtype=float)
        for i, p in enumerate(self.points):
            if np.linalg.norm(p - xyz) < 1e-12:
                return i
        self.points.append(xyz)
        return len(self.points) - 1

    def add_member(self, start, end, axes: np.ndarray, EA, GJ, EI_y, EI_z) -> None:
        """axes (3, 3): rows the member's axis, section y and section z in global coordinates."""
        self.members.append((self.point(start), self.point(end), np.asarray(axes, dtype=float), EA, GJ, EI_y, EI_z))

    def support(self, xyz, kind: str) -> None:
        self.fixed[self.point(xyz)] = kind

    def load(self, xyz, force) -> None:
        self.loads[self.point(xyz)] = np.asarray(force, dtype=float)

    def displacements(self) -> np.ndarray:
        """(points, 3): the displacement of every point under the loads."""
        n = 6 * len(self.points)
        K, F = np.zeros((n, n)), np.zeros(n)
        for a, b, R, EA, GJ, EI_y, EI_z in self.members:
            L = float(np.linalg.norm(self.points[b] - self.points[a]))
            T = np.kron(np.eye(4), R)
            dofs = np.r_[6 * a : 6 * a + 6, 6 * b : 6 * b + 6]
            K[np.ix_(dofs, dofs)] += T.T @ local_stiffness(L, EA, GJ, EI_y, EI_z) @ T
        for p, force in self.loads.items():
            F[6 * p : 6 * p + 3] += force
        free = np.ones(n, dtype=bool)
        for p, kind in self.fixed.items():
            free[6 * p : 6 * p + (6 if kind == "clamped" else 3)] = False
        u = np.zeros(n)
        u[free] = np.linalg.solve(K[np.ix_(free, free)], F[free])
        return u.reshape(-1, 6)[:, :3]
