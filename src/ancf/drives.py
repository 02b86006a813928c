"""Drives: moving supports, as rows of the drive constraint kinds (ancf.constraints.drive in the
plane, ancf.constraints.space_drive in space).

A drive at a point prescribes the position of the node there and, clamped, the orientation of its
slope (in the plane its angle, in space its direction turned about an axis): the slope the members
share where they meet rigidly, each beam's at a hinge.
"""

import numpy as np

from ancf import geometry
from ancf.constraints.drive import ANGLE, ROW_NAMES, DriveConstraint, DriveRow, X, Y
from ancf.constraints.space_drive import DIRECTION, POSITION, SpaceDrive, SpaceDriveRow
from ancf.errors import ModelError

DRIVE_KINDS = {2: DriveConstraint, 3: SpaceDrive}  # the drive constraint kind of each dimension


def drive_rows(system) -> tuple[list[DriveRow], list[np.ndarray]]:
    """The rows of the structure's drives, and for each drive (in the structure's order) the places of
    its rows among them."""
    structure, mesh, cmap = system.structure, system.mesh, system.cmap
    rows: list[DriveRow] = []
    per_drive: list[np.ndarray] = []
    supported = {tuple(s.point) for s in structure.supports}
    driven: set[int] = set()
    for drive in structure.drives:
        where = f"drive at {drive.point}"
        nodes = mesh.find_nodes(drive.point)
        if not nodes:
            raise ModelError(f"{where}: no mesh node there (a drive acts at a member end or an element boundary)")
        if any(set(nodes) == set(mesh.find_nodes(p)) for p in supported):
            raise ModelError(f"{where}: the point is also a support; a drive is a moving support, give one of them")
        if driven & set(nodes):
            raise ModelError(f"{where}: the point is driven twice")
        driven |= set(nodes)
        start = len(rows)
        slopes = []
        if drive.kind == "clamped":
            slopes = cmap.distinct_orientations(nodes)
            if not slopes:
                raise ModelError(f"{where}: only bars meet there, and a bar has no slope to clamp: use kind = 'pinned'")
            slopes = slopes if system.is_hinge(drive.point) else slopes[:1]
            if any(cmap.block_type[b].vectors > 1 for b in slopes):
                raise ModelError(
                    f"{where}: a clamped drive of a frame's node is not offered yet (its rows would turn the "
                    "member's axis and leave its twist free): use kind = 'pinned', or a clamped support"
                )
        rows += (_planar_rows if structure.dimension == 2 else _space_rows)(system, drive, nodes[0], slopes, where)
        per_drive.append(np.arange(start, len(rows)))
    return rows, per_drive


def _planar_rows(system, drive, node: int, slopes: list[int], where: str) -> list[DriveRow]:
    """x and y of the node's position, and the angle of each slope."""
    mesh, cmap = system.mesh, system.cmap
    b = cmap.position_block(node)
    rows = [
        DriveRow(kind, b, mesh.node_position[node, kind], motion, f"drive ({ROW_NAMES[kind]}) at {drive.point}")
        for kind, motion in ((X, drive.x), (Y, drive.y))
    ]
    for s in slopes:
        theta = cmap.node_type[cmap.block_node[s]].angle(cmap.values(cmap.q0, [s])[0][:2])
        rows.append(DriveRow(ANGLE, s, float(theta), drive.angle, f"drive ({ROW_NAMES[ANGLE]}) at {drive.point}"))
    return rows


def _space_rows(system, drive, node: int, slopes: list[int], where: str) -> list[SpaceDriveRow]:
    """x, y and z of the node's position, and two direction rows of each slope (its direction
    turned about the drive's axis by the angle)."""
    mesh, cmap = system.mesh, system.cmap
    b = cmap.position_block(node)
    rows = [
        SpaceDriveRow(POSITION, b, tuple(np.eye(3)[k]), (0.0, 0.0, 0.0), float(mesh.node_position[node, k]), motion,
                      f"drive ({name}) at {drive.point}")
        for k, (name, motion) in enumerate((("x", drive.x), ("y", drive.y), ("z", drive.z)))
    ]  # fmt: skip
    axis = (0.0, 0.0, 1.0) if drive.axis is None else drive.axis  # (held: any axis)
    for s in slopes:
        d0 = cmap.values(cmap.q0, [s])[0][:3]
        d0 = d0 / np.linalg.norm(d0)
        if drive.angle is not None and np.linalg.norm(np.cross(axis, d0)) < 1e-9:
            raise ModelError(
                f"{where}: the axis lies along the member's slope there, and turning a cable about its own "
                "axis moves nothing (a cable carries no torsion): give an axis across the member"
            )
        normals = geometry.member_frame(d0)[:, 1:]
        for k in range(2):
            label = f"drive (slope direction {k + 1}) at {drive.point}"
            rows.append(SpaceDriveRow(DIRECTION, s, tuple(normals[:, k]), tuple(axis), 0.0, drive.angle, label))
    return rows
