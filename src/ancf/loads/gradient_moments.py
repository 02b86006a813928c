"""Concentrated moments on fully parameterized nodes: a moment vector M acts on the node's gradients
a_1, a_2, a_3 (the columns of its gradient matrix) through the rotation of the section frame.

For an orthonormal frame turned by a small rotation phi, delta a_k = phi x a_k and
sum_k a_k x delta a_k = 2 phi, so the virtual rotation is delta phi = 1/2 sum_k a_k x delta a_k and
the virtual work M . delta phi = sum_k delta a_k . (M x a_k) / 2: the generalized force on gradient
k is Q_k = M x a_k / 2. It is linear in the gradients with the skew-symmetric derivative
[M x] / 2 (a moment of fixed axis is not conservative): its symmetric part, all that the symmetric
linear solvers could take, is zero, so Newton's matrix gets nothing and converges to the exact
residual at worst linearly. The work over a step is M . (1/2) sum_k a_k(t0) x a_k(t1), the
rotation vector sin(theta) n of a rigid turn by theta about n (theta to third order).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.loads import block_clique, load_scale, load_terms, load_work, moment_arrays, with_block_positions
from ancf.loads.space_moments import vector_moments_scale
from ancf.time_functions import TimeFunctions, evaluate_function

SIZE = 9  # the gradient block: three vectors of three components


class GradientMoments(NamedTuple):
    """Concentrated moments on gradient blocks; a block is ``T q[dofs] + offset`` (9 values)."""

    value: np.ndarray  # (k, 3) [N m], the moment vector
    function: np.ndarray  # (k,) its amplitude: a row of functions
    dofs: np.ndarray  # (k, 9) reduced coordinates of the gradients, -1 none
    T: np.ndarray  # (k, 9, 9)
    offset: np.ndarray  # (k, 9)
    pos: np.ndarray  # (k, 9, 9) matrix positions (the tangent has no symmetric part: none is added)
    functions: TimeFunctions

    @classmethod
    def from_rows(cls, rows: list, cmap, functions: TimeFunctions) -> "GradientMoments":
        """The moments of these rows (ancf.loads.moments.MomentRow, value a 3-vector)."""
        return cls(*moment_arrays(rows, cmap, SIZE, (3,)), functions)

    clique = block_clique
    with_positions = with_block_positions


@njit(cache=True, inline="always")
def _gradients(loads, j, q):
    """The 9 gradient values of moment j's node at q."""
    g = loads.offset[j].copy()
    for a in range(SIZE):
        d = loads.dofs[j, a]
        if d >= 0:
            for x in range(SIZE):
                g[x] += loads.T[j, x, a] * q[d]
    return g


@load_terms.register(GradientMoments)
def _moment_terms(loads, q, t, load_factor, R, data, with_matrix):
    """R -= load_factor (M x a_k) / 2 on each gradient a_k (load_terms); no matrix entries."""
    for j in range(loads.value.shape[0]):
        M = load_factor * evaluate_function(loads.functions, loads.function[j], t)[0] * loads.value[j]
        g = _gradients(loads, j, q)
        Q = np.zeros(SIZE)
        for k in range(3):
            a = g[3 * k : 3 * k + 3]
            Q[3 * k] = 0.5 * (M[1] * a[2] - M[2] * a[1])
            Q[3 * k + 1] = 0.5 * (M[2] * a[0] - M[0] * a[2])
            Q[3 * k + 2] = 0.5 * (M[0] * a[1] - M[1] * a[0])
        for b in range(SIZE):
            d = loads.dofs[j, b]
            if d >= 0:
                v = 0.0
                for x in range(SIZE):
                    v += loads.T[j, x, b] * Q[x]
                R[d] -= v


load_scale.register(GradientMoments)(vector_moments_scale)


@load_work.register(GradientMoments)
def _moment_work(loads, q0, q1, t0, t1, work):
    """work + the mean moment over the step . (1/2) sum_k a_k(t0) x a_k(t1) (load_work)."""
    for j in range(loads.value.shape[0]):
        f = loads.function[j]
        amplitude = 0.5 * (evaluate_function(loads.functions, f, t0)[0] + evaluate_function(loads.functions, f, t1)[0])
        a, b = _gradients(loads, j, q0), _gradients(loads, j, q1)
        M = loads.value[j]
        for k in range(3):
            x, y = a[3 * k : 3 * k + 3], b[3 * k : 3 * k + 3]
            turn0 = x[1] * y[2] - x[2] * y[1]
            turn1 = x[2] * y[0] - x[0] * y[2]
            turn2 = x[0] * y[1] - x[1] * y[0]
            work += 0.5 * amplitude * (M[0] * turn0 + M[1] * turn1 + M[2] * turn2)
    return work
