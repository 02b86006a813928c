"""Concentrated moments in the plane: a moment M at a node acts through the angle of its slope.

With theta = atan2(r'_y, r'_x) the virtual work is M delta theta, so the generalized force on the
slope is M (-r'_y, r'_x) / |r'|^2 and the tangent M times theta's Hessian (a moment is
conservative: the tangent is symmetric). The work over a step is M times the angle turned.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ancf.loads import block_clique, load_scale, load_terms, load_work, moment_arrays, with_block_positions
from ancf.mapping import planar_block
from ancf.time_functions import TimeFunctions, evaluate_function


@dataclass(frozen=True)
class MomentRow:
    """A moment [N m] on the slope `block`, times the amplitude `function` (a row of the loads' functions):
    a number in the plane, a vector in space."""

    value: float | tuple[float, ...]
    function: int
    block: int


class PlanarMoments(NamedTuple):
    """Concentrated moments on planar slopes; a slope is ``T q[dofs] + offset``."""

    value: np.ndarray  # (k,) [N m], counter-clockwise
    function: np.ndarray  # (k,) its amplitude: a row of functions
    dofs: np.ndarray  # (k, 2) reduced coordinates of the slope, -1 none
    T: np.ndarray  # (k, 2, 2)
    offset: np.ndarray  # (k, 2)
    pos: np.ndarray  # (k, 2, 2) where the tangent's entries go in Newton's matrix, -1 nowhere
    functions: TimeFunctions

    @classmethod
    def from_rows(cls, rows: list, cmap, functions: TimeFunctions) -> "PlanarMoments":
        """The moments of these rows, with no matrix positions yet."""
        return cls(*moment_arrays(rows, cmap, 2, ()), functions)

    clique = block_clique
    with_positions = with_block_positions


@load_terms.register(PlanarMoments)
def _moment_terms(loads, q, t, load_factor, R, data, with_matrix):
    """R -= load_factor M dtheta/dq; with_matrix, data -= M d2theta/dq2 (load_terms)."""
    for j in range(loads.value.shape[0]):
        M = load_factor * loads.value[j] * evaluate_function(loads.functions, loads.function[j], t)[0]
        x, y = planar_block(loads.dofs[j], loads.T[j], loads.offset[j], q)
        s = x * x + y * y
        gx, gy = -y / s, x / s  # d theta / d r'
        d, T = loads.dofs[j], loads.T[j]
        for a in range(2):
            if d[a] >= 0:
                R[d[a]] -= M * (T[0, a] * gx + T[1, a] * gy)
        if with_matrix:
            hxx, hxy = 2.0 * x * y / (s * s), (y * y - x * x) / (s * s)  # theta's Hessian [[hxx, hxy], [hxy, -hxx]]
            for a in range(2):
                for b in range(2):
                    p = loads.pos[j, a, b]
                    if p >= 0:
                        h = T[0, a] * (hxx * T[0, b] + hxy * T[1, b]) + T[1, a] * (hxy * T[0, b] - hxx * T[1, b])
                        data[p] -= M * h


@load_scale.register(PlanarMoments)
def _moment_scale(loads, t, scale):
    """scale + sum |M(t)| (load_scale)."""
    for j in range(loads.value.shape[0]):
        scale += abs(loads.value[j] * evaluate_function(loads.functions, loads.function[j], t)[0])
    return scale


@load_work.register(PlanarMoments)
def _moment_work(loads, q0, q1, t0, t1, work):
    """work + the mean moment over the step times the angle the slope turned (load_work)."""
    for j in range(loads.value.shape[0]):
        f = loads.function[j]
        M = (
            0.5
            * loads.value[j]
            * (evaluate_function(loads.functions, f, t0)[0] + evaluate_function(loads.functions, f, t1)[0])
        )
        x0, y0 = planar_block(loads.dofs[j], loads.T[j], loads.offset[j], q0)
        x1, y1 = planar_block(loads.dofs[j], loads.T[j], loads.offset[j], q1)
        work += M * np.arctan2(x0 * y1 - y0 * x1, x0 * x1 + y0 * y1)
    return work
