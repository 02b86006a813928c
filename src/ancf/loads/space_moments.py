"""Concentrated moments on slopes in space: a moment vector M at a node acts through the rotation of
the slope's direction t = r' / |r'|.

Turning t by a small rotation vector phi moves it by phi x t, so the virtual work is
M . (t x delta t) = delta r' . (M x r') / |r'|^2: the generalized force on the slope is
Q = M x r' / |r'|^2, with the tangent dQ/dr' = [M x] / |r'|^2 - 2 Q r'^T / |r'|^2, which is not
symmetric (a fixed moment vector in space is not conservative). Newton's matrix gets its symmetric
part, -(Q r'^T + r' Q^T) / |r'|^2, because the linear solvers are symmetric: the residual is exact,
so Newton converges to the same state, at worst linearly under a large moment. Only the part of M
normal to t does work: a cable carries no moment about its own axis. The work over a step is M . phi, phi
the rotation vector that turns t at the step's start into t at its end about their common normal.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.loads import block_clique, load_scale, load_terms, load_work, moment_arrays, with_block_positions
from ancf.time_functions import TimeFunctions, evaluate_function


class SpaceMoments(NamedTuple):
    """Concentrated moments on slopes in space; a slope is ``T q[dofs] + offset``."""

    value: np.ndarray  # (k, 3) [N m], the moment vector
    function: np.ndarray  # (k,) its amplitude: a row of functions
    dofs: np.ndarray  # (k, 3) reduced coordinates of the slope, -1 none
    T: np.ndarray  # (k, 3, 3)
    offset: np.ndarray  # (k, 3)
    pos: np.ndarray  # (k, 3, 3) where the tangent's entries go in Newton's matrix, -1 nowhere
    functions: TimeFunctions

    @classmethod
    def from_rows(cls, rows: list, cmap, functions: TimeFunctions) -> "SpaceMoments":
        """The moments of these rows (ancf.loads.moments.MomentRow, value a 3-vector), no matrix positions yet."""
        return cls(*moment_arrays(rows, cmap, 3, (3,)), functions)

    clique = block_clique
    with_positions = with_block_positions


@njit(cache=True, inline="always")
def _slope(loads, j, q):
    """The slope r' of moment j at q."""
    r = loads.offset[j].copy()
    for a in range(3):
        d = loads.dofs[j, a]
        if d >= 0:
            for x in range(3):
                r[x] += loads.T[j, x, a] * q[d]
    return r


@load_terms.register(SpaceMoments)
def _moment_terms(loads, q, t, load_factor, R, data, with_matrix):
    """R -= load_factor M x r' / |r'|^2 on the slope; with_matrix, data -= its derivative (load_terms)."""
    for j in range(loads.value.shape[0]):
        scale = load_factor * evaluate_function(loads.functions, loads.function[j], t)[0]
        M = scale * loads.value[j]
        r = _slope(loads, j, q)
        s = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
        Q = np.cross(M, r) / s
        d, T = loads.dofs[j], loads.T[j]
        for a in range(3):
            if d[a] >= 0:
                R[d[a]] -= T[0, a] * Q[0] + T[1, a] * Q[1] + T[2, a] * Q[2]
        if with_matrix:  # the tangent's symmetric part, -(Q r'^T + r' Q^T) / |r'|^2: the solvers are symmetric
            for a in range(3):
                for b in range(3):
                    p = loads.pos[j, a, b]
                    if p >= 0:
                        h = 0.0
                        for x in range(3):
                            for y in range(3):
                                h -= T[x, a] * (Q[x] * r[y] + r[x] * Q[y]) * T[y, b] / s
                        data[p] -= h


def vector_moments_scale(loads, t, scale):
    """scale + sum |M(t)| over moment vectors (load_scale of the moment kinds in space)."""
    for j in range(loads.value.shape[0]):
        v = loads.value[j]
        size = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        scale += abs(size * evaluate_function(loads.functions, loads.function[j], t)[0])
    return scale


load_scale.register(SpaceMoments)(vector_moments_scale)


@load_work.register(SpaceMoments)
def _moment_work(loads, q0, q1, t0, t1, work):
    """work + the mean moment over the step . the rotation vector between the slope's directions (load_work)."""
    for j in range(loads.value.shape[0]):
        f = loads.function[j]
        amplitude = 0.5 * (evaluate_function(loads.functions, f, t0)[0] + evaluate_function(loads.functions, f, t1)[0])
        a, b = _slope(loads, j, q0), _slope(loads, j, q1)
        normal = np.cross(a, b)
        sine = np.sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2])
        if sine > 0.0:
            angle = np.arctan2(sine, a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            M = loads.value[j]
            work += amplitude * angle * (M[0] * normal[0] + M[1] * normal[1] + M[2] * normal[2]) / sine
    return work
