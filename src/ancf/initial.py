"""Rigid motions of the whole structure in reduced coordinates (a velocity, a finite rotation), and
the velocity terms that make a moving start consistent with method C's constraints and the drives."""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg

from ancf.system import System


def rigid_velocity(system: System, velocity=None, angular_velocity=0.0, about=None, q=None):
    """Reduced velocities of the rigid motion v(r) = velocity + angular_velocity x (r - about) of the
    structure in state q (None: the reference): positions move so, slopes turn at angular_velocity
    (a number in the plane, a 3-vector in space; velocity and about default to zero vectors).

    ValueError if supports or other fixed coordinates keep the structure from that motion."""
    d = system.structure.dimension
    velocity = np.zeros(d) if velocity is None else np.asarray(velocity, dtype=float)
    about = np.zeros(d) if about is None else np.asarray(about, dtype=float)
    q = system.q0 if q is None else np.asarray(q, dtype=float)
    cmap = system.cmap
    blocks, width = cmap.dofs.shape
    value = cmap.values(q, np.arange(blocks))
    target = np.zeros_like(value)
    kinds = [(cmap.node_type[node], block) for node, block in zip(cmap.block_node, cmap.block_type)]
    for node_type, block in dict.fromkeys(kinds):
        rows = np.flatnonzero([kind == (node_type, block) for kind in kinds])
        rates = node_type.rates(block, value[rows, : block.size], velocity, angular_velocity, about)
        target[rows, : block.size] = rates
    # the equations block = T q~[dofs]: a row per block value, a column per reduced coordinate used
    used = cmap.dofs >= 0
    b, i, j = np.nonzero(np.broadcast_to(used[:, None, :], (blocks, width, width)))
    B = sp.csr_matrix((cmap.T[b, i, j], (b * width + i, cmap.dofs[b, j])), shape=(blocks * width, system.n))
    target = target.ravel()
    v = scipy.sparse.linalg.spsolve((B.T @ B).tocsc(), B.T @ target)
    miss = np.abs(B @ v - target)
    if miss.max(initial=0.0) > 1e-9 * (1.0 + np.abs(target).max(initial=0.0)):
        block = int(np.argmax(miss)) // width
        where = ", ".join(f"{x:g}" for x in system.mesh.node_position[cmap.block_node[block]])
        if (cmap.dofs[block, : cmap.block_type[block].size] < 0).any():
            raise ValueError(
                f"rigid_velocity: the supports keep the structure from this rigid motion (it would move the "
                f"fixed coordinates at ({where}))"
            )
        raise ValueError(
            f"rigid_velocity: the joint at ({where}) cannot turn this way: method T's map of its slope "
            "(a constant rotation) follows rotations about the normal of the members' plane only"
        )
    return v


def rigid_rotation(system: System, rotation, about=None, q=None) -> np.ndarray:
    """Reduced coordinates of state q (None: the reference) turned rigidly by the rotation matrix
    (d x d) about the point `about` (default the origin).

    Every reduced coordinate turns with the first block that holds it as it is (its map the
    identity): a node's own coordinates turn with the node, and the coordinates that method T shares
    at a joint turn as the slope of the member whose orientation the joint takes. The other members'
    slopes there become A^i R g, which is what the method makes of the rotation (it is R A^i g only
    where the two commute): the measure of its objectivity. ValueError where supports hold
    coordinates (nothing turns them)."""
    R = np.asarray(rotation, dtype=float)
    d = system.structure.dimension
    about = np.zeros(d) if about is None else np.asarray(about, dtype=float)
    q = system.q0 if q is None else np.asarray(q, dtype=float)
    cmap = system.cmap
    turned = np.full(system.n, np.nan)
    for b, block in enumerate(cmap.block_type):
        dofs, T = cmap.dofs[b, : block.size], cmap.T[b, : block.size, : block.size]
        if (dofs < 0).any() or not np.array_equal(T, np.eye(block.size)) or not np.isnan(turned[dofs]).all():
            continue
        value = cmap.node_type[cmap.block_node[b]].rotated(block, R) @ (q[dofs] - (about if block.is_position else 0.0))
        turned[dofs] = value + (about if block.is_position else 0.0)
    if np.isnan(turned).any() or (cmap.dofs < 0).all(axis=1).any():
        raise ValueError("rigid_rotation: supports hold the structure (only a free structure turns rigidly)")
    return turned


def constraint_acceleration(system: System, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
    """gamma, the right-hand side of C_q a = gamma that keeps the constraints at velocities v and time
    t: each kind's own where it has one (the drives', from the exact derivatives of their motion),
    else -(C_q v)_q v by a central difference of C_q v along v (zeros without constraints)."""
    gamma = np.zeros(system.m)
    scale = np.abs(v).max(initial=0.0)
    if system.m and scale > 0.0:
        eps = 1e-6 * (1.0 + np.abs(q).max()) / scale
        zeros = np.zeros(system.m)
        ahead = system.tangent_and_jacobian(q + eps * v, zeros, t)[1] @ v
        behind = system.tangent_and_jacobian(q - eps * v, zeros, t)[1] @ v
        gamma = -(ahead - behind) / (2.0 * eps)
    for kind in system.constraints:
        exact = kind.accelerations(q, v, t)
        if exact is not None:
            gamma[kind.index] = exact
    return gamma


def constraint_velocity(system: System, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> float:
    """max |C_q v + C_t|: how far velocities v at time t are from keeping the constraints (0 without)."""
    if system.m == 0:
        return 0.0
    rates = system.tangent_and_jacobian(q, np.zeros(system.m), t)[1] @ v
    for kind in system.constraints:
        rates[kind.index] += kind.time_rates(q, t)
    return float(np.abs(rates).max())
