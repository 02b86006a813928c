"""The forces of point, distributed and gravity loads, grouped into patterns by their amplitude.

F_ext(t) = sum_p a_p(t) F_p, pattern 0 constant (its potential -F_0 q is the potential energy of
the record); the others do work over the steps, summed by the trapezoidal rule.
"""

from typing import NamedTuple

import numpy as np

from ancf.loads import load_scale, load_terms, load_work
from ancf.time_functions import TimeFunctions, evaluate_function


class Forces(NamedTuple):
    """Forces on the reduced coordinates, pattern by pattern."""

    forces: np.ndarray  # (patterns, n): each pattern's force at amplitude 1; pattern p scaled by function p
    functions: TimeFunctions  # function 0 is the constant 1


@load_terms.register(Forces)
def _forces_terms(loads, q, t, load_factor, R, data, with_matrix):
    """R -= load_factor F_ext(t) (load_terms); fixed in direction: no tangent."""
    forces = loads.forces
    for p in range(forces.shape[0]):
        amplitude = load_factor * evaluate_function(loads.functions, p, t)[0]
        if amplitude != 0.0:
            for i in range(forces.shape[1]):
                R[i] -= amplitude * forces[p, i]


@load_scale.register(Forces)
def _forces_scale(loads, t, scale):
    """scale + |F_ext(t)| (load_scale)."""
    forces = loads.forces
    amplitudes = np.empty(forces.shape[0])
    for p in range(forces.shape[0]):
        amplitudes[p] = evaluate_function(loads.functions, p, t)[0]
    square = 0.0
    for i in range(forces.shape[1]):
        total = 0.0
        for p in range(forces.shape[0]):
            total += amplitudes[p] * forces[p, i]
        square += total * total
    return scale + np.sqrt(square)


@load_work.register(Forces)
def _forces_work(loads, q0, q1, t0, t1, work):
    """work + the work of the time-varying patterns over the step, by the trapezoidal rule (load_work)."""
    for p in range(1, loads.forces.shape[0]):
        a = 0.5 * (evaluate_function(loads.functions, p, t0)[0] + evaluate_function(loads.functions, p, t1)[0])
        for i in range(q0.shape[0]):
            work += a * loads.forces[p, i] * (q1[i] - q0[i])
    return work
