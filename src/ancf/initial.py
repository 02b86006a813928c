"""Initial velocities: a rigid motion of the whole structure in reduced coordinates, and the
velocity terms that make a moving start consistent with method C's constraints and the drives."""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg

from ancf import constraints as cons
from ancf.joints import POSITION, SLOPE
from ancf.system import System


def rigid_velocity(system: System, velocity=(0.0, 0.0), angular_velocity: float = 0.0, about=(0.0, 0.0), q=None):
    """Reduced velocities of the rigid motion v(r) = velocity + angular_velocity x (r - about) of the
    structure in state q (None: the reference): positions move so, slopes turn at angular_velocity.

    ValueError if supports or other fixed coordinates keep the structure from that motion."""
    q = system.q0 if q is None else np.asarray(q, dtype=float)
    cmap, w = system.cmap, float(angular_velocity)
    position, slope = cmap.block_name == POSITION, cmap.block_name == SLOPE
    if not np.all(position | slope):
        raise ValueError("rigid_velocity: the structure has coordinate blocks that are no position or slope")
    used = cmap.dofs >= 0
    value = np.einsum("bij,bj->bi", cmap.T, np.where(used, q[np.maximum(cmap.dofs, 0)], 0.0)) + cmap.offset
    # w x r for every block; positions also the translation and w x (-about)
    target = w * np.stack([-value[:, 1], value[:, 0]], axis=1)
    target[position] += np.asarray(velocity, float) + w * np.array([about[1], -about[0]])
    # the equations block = T q~[dofs]: a row per block value, a column per reduced coordinate used
    blocks, width = cmap.dofs.shape
    b, i, j = np.nonzero(np.broadcast_to(used[:, None, :], (blocks, width, width)))
    B = sp.csr_matrix((cmap.T[b, i, j], (b * width + i, cmap.dofs[b, j])), shape=(blocks * width, system.n))
    target = target.ravel()
    v = scipy.sparse.linalg.spsolve((B.T @ B).tocsc(), B.T @ target)
    miss = np.abs(B @ v - target)
    if miss.max(initial=0.0) > 1e-9 * (1.0 + np.abs(target).max(initial=0.0)):
        x, y = system.mesh.node_xy[cmap.block_node[int(np.argmax(miss)) // width]]
        raise ValueError(
            f"rigid_velocity: the supports keep the structure from this rigid motion (it would move the "
            f"fixed coordinates at ({x:g}, {y:g}))"
        )
    return v


def constraint_acceleration(system: System, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
    """gamma, the right-hand side of C_q a = gamma that keeps the constraints at velocities v and time
    t: -(C_q v)_q v for the joints' (by a central difference of C_q v along v), the drives' from the
    exact derivatives of their motion (zeros without constraints)."""
    from ancf.linearization import tangent_and_constraints

    gamma = np.zeros(system.m)
    scale = np.abs(v).max(initial=0.0)
    if system.m and scale > 0.0:
        eps = 1e-6 * (1.0 + np.abs(q).max()) / scale
        zeros = np.zeros(system.m)
        ahead = tangent_and_constraints(system, q + eps * v, zeros, t)[1] @ v
        behind = tangent_and_constraints(system, q - eps * v, zeros, t)[1] @ v
        gamma = -(ahead - behind) / (2.0 * eps)
    gamma[system.drives.index] = cons.drive_accelerations(system.drives, q, v, t)
    return gamma


def constraint_velocity(system: System, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> float:
    """max |C_q v + C_t|: how far velocities v at time t are from keeping the constraints (0 without)."""
    from ancf.linearization import tangent_and_constraints

    if system.m == 0:
        return 0.0
    rates = tangent_and_constraints(system, q, np.zeros(system.m), t)[1] @ v
    rates[system.drives.index] += cons.drive_time_rates(system.drives, q, t)
    return float(np.abs(rates).max())
