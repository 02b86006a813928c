"""Load kinds: the applied loads on reduced coordinates, each scaled by an amplitude that is a function of time.

Two kinds: the forces (`Forces`: point, distributed and gravity loads, grouped by amplitude into
patterns) and the concentrated moments, whose kind belongs to the node type they act on (in the
plane `PlanarMoments`, through the slope's angle). A kind is a NamedTuple of arrays with compiled
kernels registered for the generic functions below; `Loads` holds one `Forces` and a tuple of
moment kinds, and the compiled functions at the end go through them in that order. They are
called, not inlined: inlined into the Newton iteration they cost compile time and gained no
measurable speed (docs/performance.md). A model compiles the kernels of the kinds it has: the
forces, and the moment kinds of its moments (none without).
"""

from typing import NamedTuple

import numpy as np
from numba import literal_unroll, njit

from ancf.dispatch import generic
from ancf.time_functions import evaluate_function


@generic
def load_terms(loads, q, t, load_factor, R, data, with_matrix):
    """R -= load_factor times the kind's loads at q and time t; with_matrix, data -= their tangent
    (a load that depends on q: a moment through the slope it turns)."""


@generic
def load_scale(loads, t, scale):
    """scale plus the size of the kind's loads at t (for Newton's relative residual)."""


@generic
def load_work(loads, q0, q1, t0, t1, work):
    """work plus the work of the kind's loads that vary in time, over a step from (t0, q0) to (t1, q1)."""


class Loads(NamedTuple):
    """The loads as compiled code reads them: the forces, and the moments of each node type that has
    any (an empty tuple without moments)."""

    forces: object  # Forces
    moments: tuple


@njit(cache=True, inline="always")
def _kinds(loads):
    """Every load kind of the model, the forces first."""
    return (loads.forces,) + loads.moments


@njit(cache=True)
def apply_loads(loads, q, t, load_factor, R, data, with_matrix):
    """R -= load_factor F_ext(q, t); with_matrix, data -= the loads' tangent."""
    for kind in literal_unroll(_kinds(loads)):
        load_terms(kind, q, t, load_factor, R, data, with_matrix)


@njit(cache=True)
def applied_scale(loads, t):
    """|F_ext(t)| + sum |M(t)|: the size of the applied load, for Newton's relative residual."""
    scale = 0.0
    for kind in literal_unroll(_kinds(loads)):
        scale = load_scale(kind, t, scale)
    return scale


@njit(cache=True, inline="always")
def potential(loads, q):
    """-F_0 q: the potential energy of the constant forces (gravity and loads without an amplitude)."""
    v = 0.0
    forces = loads.forces.forces
    for i in range(q.shape[0]):
        v -= forces[0, i] * q[i]
    return v


@njit(cache=True)
def step_work(loads, q0, q1, t0, t1):
    """The work of the time-varying forces and of the moments over a step from (t0, q0) to (t1, q1)."""
    work = 0.0
    for kind in literal_unroll(_kinds(loads)):
        work = load_work(kind, q0, q1, t0, t1, work)
    return work


def moment_arrays(rows: list, cmap, width: int, components: tuple[int, ...]) -> tuple:
    """The arrays (value, function, dofs, T, offset, pos) that every moment kind holds, of moment rows
    (ancf.loads.moments.MomentRow) on blocks of `width` values, each value of shape `components`;
    pos (the tangent's places in Newton's matrix) not set yet (-1): see with_block_positions."""
    k = len(rows)
    return (
        np.array([r.value for r in rows], dtype=float).reshape((k, *components)),
        np.array([r.function for r in rows], dtype=np.int64).reshape(k),
        np.array([cmap.dofs[r.block][:width] for r in rows], dtype=np.int64).reshape(k, width),
        np.array([cmap.T[r.block][:width, :width] for r in rows], dtype=float).reshape(k, width, width),
        np.array([cmap.offset[r.block][:width] for r in rows], dtype=float).reshape(k, width),
        -np.ones((k, width, width), dtype=np.int64),
    )


def block_clique(kind) -> np.ndarray:
    """(k, width) the coordinates of each moment's block: the clique its tangent couples (a kind's clique)."""
    return kind.dofs


def with_block_positions(kind, positions):
    """The moment kind with the places of its blocks' tangent entries in a storage of Newton's matrix,
    positions(rows, cols) (a kind's with_positions)."""
    d = kind.dofs
    return kind._replace(pos=np.ascontiguousarray(positions(d[:, :, None], d[:, None, :])))


def amplitudes(loads: Loads, t) -> np.ndarray:
    """(instants, functions) every load amplitude at the times t."""
    f = loads.forces.functions
    return np.array([[evaluate_function(f, i, float(x))[0] for i in range(f.kind.shape[0])] for x in np.atleast_1d(t)])
