"""Drives: moving supports, as rows of the drive constraint kind (ancf.constraints.drive).

A drive at a point prescribes the position of the node there and, clamped, the angle of its slope:
the one the members share where they meet rigidly, each beam's at a hinge.
"""

import numpy as np

from ancf.constraints.drive import ANGLE, ROW_NAMES, DriveRow, X, Y
from ancf.errors import ModelError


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
        b = cmap.position_block(nodes[0])
        for kind, motion in ((X, drive.x), (Y, drive.y)):
            label = f"drive ({ROW_NAMES[kind]}) at {drive.point}"
            rows.append(DriveRow(kind, b, mesh.node_position[nodes[0], kind], motion, label))
        if drive.kind == "clamped":
            slopes = cmap.distinct_orientations(nodes)
            if not slopes:
                raise ModelError(f"{where}: only bars meet there, and a bar has no slope to clamp: use kind = 'pinned'")
            for s in slopes if system.is_hinge(drive.point) else slopes[:1]:
                theta = cmap.node_type[cmap.block_node[s]].angle(cmap.values(cmap.q0, [s])[0][:2])
                rows.append(
                    DriveRow(ANGLE, s, float(theta), drive.angle, f"drive ({ROW_NAMES[ANGLE]}) at {drive.point}")
                )
        per_drive.append(np.arange(start, len(rows)))
    return rows, per_drive
