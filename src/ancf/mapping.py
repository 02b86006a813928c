"""The map from reduced coordinates to the values of a block: ``T @ q[dofs] + offset``.

Every node's coordinate blocks, and the slopes and positions that constraint and load kinds act
on, are such constant linear maps of the reduced coordinates q (ancf.joints). `block_values`
evaluates them in Python for one state or many; `planar_block` evaluates one planar block in
compiled code.
"""

import numpy as np
from numba import njit


def block_values(dofs: np.ndarray, T: np.ndarray, offset, x: np.ndarray, rates: bool = False) -> np.ndarray:
    """Values (..., m, s) of blocks ``T @ x[dofs] + offset`` (T (m, s, w), dofs (m, w), -1: none) at
    reduced values x (..., n); rates: velocities or accelerations, no offset."""
    values = np.where(dofs >= 0, x[..., np.maximum(dofs, 0)], 0.0)
    return np.einsum("iab,...ib->...ia", T, values) + (0.0 if rates else offset)


@njit(cache=True, inline="always")
def planar_block(dofs, T, offset, q):
    """(x, y) = T @ q[dofs] + offset of one planar block: dofs (2,) (-1: none), T (2, 2), offset (2,)."""
    x, y = offset[0], offset[1]
    for a in range(2):
        d = dofs[a]
        if d >= 0:
            x += T[0, a] * q[d]
            y += T[1, a] * q[d]
    return x, y
