"""Call an element type's kernels from Python, as assembly does: through its declaration."""

import numpy as np

from ancf.assembly import element_energies, element_forces
from ancf.elements.base import CHUNK, ElementType
from ancf.geometry import member_frame

PROPERTIES = {"EA": 2.0e4, "EI": 3.0, "rho_A": 5.0, "lumped_mass": 0.0}
# what beams in space with a section frame read besides (a section of other proportions than EI's)
PROPERTIES |= {"EI_y": 2.0, "GJ": 1.5, "GA_y": 7.0e3, "GA_z": 6.0e3, "rho_I": 0.02, "rho_I_y": 0.013}


def properties(k: int, **values) -> dict:
    """Member properties of k elements: the PROPERTIES, or the values given (scalars or arrays)."""
    out = {}
    for name, default in PROPERTIES.items():
        out[name] = np.broadcast_to(np.asarray(values.get(name, default), dtype=float), (k,)).copy()
    return out


def straight(t: ElementType, L: float, direction=None, start=None, frame=None) -> np.ndarray:
    """Element coordinates of a straight element of length L from `start` (None: the origin) along
    the unit `direction` (None: +x), its section turned as the columns of `frame` (d x d, axis
    first; None: the mesh's frame of the direction, ancf.geometry.member_frame)."""
    d = t.dimension
    direction = np.eye(d)[0] if direction is None else np.asarray(direction, dtype=float)
    frame = member_frame(direction) if frame is None else np.asarray(frame, dtype=float)
    direction = frame[:, 0]
    start = np.zeros(d) if start is None else np.asarray(start, dtype=float)
    values = []
    for node in range(t.nodes):
        xi = node / (t.nodes - 1)
        position = (start + xi * L * direction)[None]
        values += [v[0] for v in t.node_type.reference(position, frame[None])]
    return np.concatenate(values)


def scales(t: ElementType, L: float) -> np.ndarray:
    """The size of each coordinate: L for positions, 1 for slopes."""
    return np.concatenate([np.full(b.size, L if b.is_position else 1.0) for _ in range(t.nodes) for b in t.blocks])


def forces(t: ElementType, e, L, integration="lobatto", rates=None, with_tangent=True, **props):
    """Forces (k, c) and tangents (k, c, c) (None without) of elements e (k, c) or one element e (c,)."""
    one = np.ndim(e) == 1
    e = np.atleast_2d(np.asarray(e, dtype=float))
    k = e.shape[0]
    L = np.broadcast_to(np.asarray(L, dtype=float), (k,)).copy()
    parameters = t.parameters(L, properties(k, **props), integration)
    A = np.zeros_like(e) if rates is None else np.atleast_2d(np.asarray(rates, dtype=float))
    F, packed = np.empty_like(e), np.empty((k, t.packed))
    w, K = np.zeros(t.batch_rows * CHUNK), np.zeros((t.packed, CHUNK))
    element_forces(parameters, w, K, e, A, with_tangent, rates is not None, F, packed)
    tangents = np.stack([t.unpack(p) for p in packed]) if with_tangent else None
    if one:
        return F[0], None if tangents is None else tangents[0]
    return F, tangents


def energies(t: ElementType, e, L, integration="lobatto", rates=None, **props):
    """Kinetic and strain energy summed over elements e (k, c) or one element e (c,)."""
    e = np.atleast_2d(np.asarray(e, dtype=float))
    k = e.shape[0]
    L = np.broadcast_to(np.asarray(L, dtype=float), (k,)).copy()
    parameters = t.parameters(L, properties(k, **props), integration)
    V = np.zeros_like(e) if rates is None else np.atleast_2d(np.asarray(rates, dtype=float))
    return element_energies(parameters, np.zeros(t.batch_rows * CHUNK), e, V)


def mass_matrix(t: ElementType, L: float, rho_A: float, integration="lobatto", **props) -> np.ndarray:
    parameters = t.parameters(np.array([L]), properties(1, rho_A=rho_A, **props), integration)
    return t.mass_matrices(parameters)[0]
