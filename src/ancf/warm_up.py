"""Compiling ahead: the kernels an analysis runs, compiled (or loaded from Numba's cache) before it.

`warm_up` compiles what one analysis runs, by running it on a fresh System of the same structure
(gently loaded) for one load step or time step (`ancf run` does this before the timed analysis);
`warm_up_common` compiles the kinds of model the examples and a new user's frames need (``ancf
warm-up``, which ``make`` runs once at set-up). Where the cache is and how compiling is timed:
ancf.compile_cache.
"""

import time
import warnings
from dataclasses import replace

import numpy as np

from ancf.errors import ModelError, SolverError
from ancf.io.results import Results
from ancf.model import Material, Section, Structure
from ancf.solvers.generalized_alpha import solve_dynamic
from ancf.solvers.newton import Newton
from ancf.solvers.static import StaticSolution, solve_static
from ancf.system import System
from ancf.time_functions import TimeFunction

GENTLE = 1e-6  # the warm-up's loads, relative to the analysis's: far from any limit, so Newton converges


def _gentle(value):
    """A load's value (a number, or a vector as a tuple) times GENTLE."""
    return GENTLE * value if np.ndim(value) == 0 else tuple(GENTLE * v for v in value)


def _gently_loaded(structure):
    """The structure with its loads (point, distributed, moments, gravity) scaled by GENTLE and its
    drives held still: the same types everywhere, but equilibrium and a time step converge in a
    couple of iterations, from rest (which a moving drive would not allow)."""
    return replace(
        structure,
        moments=[replace(m, moment=_gentle(m.moment)) for m in structure.moments],
        drives=[replace(d, x=None, y=None, z=None, angle=None) for d in structure.drives],
        point_loads=[replace(p, force=_gentle(p.force)) for p in structure.point_loads],
        distributed_loads=[
            replace(d, force_per_length=_gentle(d.force_per_length)) for d in structure.distributed_loads
        ],
        gravity=_gentle(structure.gravity),
    )


def warm_up(structure, integration: str, kind: str, newton=None, integrator=None, step: float = 0.01) -> bool:
    """Compile, or load from the cache, the kernels that a `kind` ("static" or "dynamic") analysis of
    `structure` with these settings runs, and those of its post-processing.

    It runs a fresh System of the same structure with its loads scaled by GENTLE (the same element
    types, joint methods and linear solver, hence the same compiled specializations) for one load
    step, or one time step (one compiled entry, _advance, takes the compiled stretches and the
    steps the Python loop halves), without halvings or bisections. Whether that converges does not matter: a failure
    here is left for the analysis itself to report. False if the structure was refused (a
    ModelError, say a mechanism: then nothing was compiled but the set-up), or for another kind.
    """
    if kind not in ("static", "dynamic"):
        return False
    try:
        with warnings.catch_warnings():  # the analysis's own System says what it has to say
            warnings.simplefilter("ignore")
            system = System(_gently_loaded(structure), integration)
        if kind == "static":
            try:
                sol = solve_static(system, load_steps=1, newton=newton, max_bisections=0)
            except SolverError:
                sol = StaticSolution(system, system.q0, np.zeros(system.m))
            Results.from_static(sol, 0.0)
            return True
        newton = newton or Newton()
        try:  # t = 0 is recorded before the step, so a failed step still leaves an instant
            traj = solve_dynamic(system, step, step, integrator, newton, [0.0, step], max_step_halvings=0)
        except SolverError as err:
            traj = err.trajectory
        Results.from_trajectory(traj, 0.0)
    except (ModelError, ArithmeticError, ValueError):
        return False  # the analysis itself says what is wrong
    return True


def warm_up_for(system, analysis) -> bool:
    """warm_up for an analysis of ancf.analysis (static, dynamic or modal)."""
    if analysis.kind == "dynamic":
        return warm_up(
            system.structure, system.integration, "dynamic", analysis.newton, analysis.integrator, analysis.step
        )
    newton = analysis.static.newton if analysis.kind == "modal" else analysis.newton
    return warm_up(system.structure, system.integration, "static", newton=newton)


def _chain(joint_method: str, support: str):
    """Two beams in a line under gravity, supported at one end (pinned: the stepped beam, coarse)."""
    s = Structure(joint_method=joint_method)
    s.add_member("AB", (0, 0), (0.9, 0), elements=2, width=0.0325, height=0.008, E=6.895e9, density=2766)
    s.add_member("BC", (0.9, 0), (1.8, 0), elements=2, width=0.0325, height=0.004, E=6.895e9, density=2766)
    s.add_support((0, 0), support)
    s.set_gravity((0, -9.81))
    return s


def _frame(joint_method: str, brace: bool):
    """Two bays of one storey, clamped at the three feet, hinged at the top of the middle column,
    optionally with a diagonal bar: the sparse solver's kind of structure."""
    steel, section = Material(2.0e11, 7800.0), Section.rectangle(0.1, 0.1)
    s = Structure(joint_method=joint_method)
    for i in range(3):
        s.add_member(f"column {i}", (i, 0), (i, 1), section, steel, elements=2)
        s.add_support((i, 0), "clamped")
    for i in range(2):
        s.add_member(f"beam {i}", (i, 1), (i + 1, 1), section, steel, elements=2)
    if brace:
        s.add_member("brace", (0, 0), (1, 1), Section(A=3.0e-4), steel, kind="bar")
    s.add_joint((1, 1), "hinge")
    s.add_point_load((2, 1), (100.0, 0.0))
    s.set_gravity((0, -9.81))
    return s


def _hub():
    """A beam clamped to a hub that a drive turns, with a moment at its tip (the spin-up example)."""
    s = Structure()
    s.add_member("beam", (0, 0), (10, 0), elements=2, width=0.005, height=0.08, E=7.0e10, density=3000)
    s.add_drive((0, 0), "clamped", angle=TimeFunction.spin_up(4.0, 15.0))
    s.add_moment((10, 0), 1.0, amplitude=TimeFunction.harmonic(1.0))
    return s


# what `ancf warm-up` compiles: (description, structure, analysis)
COMMON = (
    ("beams in a chain (banded solver), dynamics", lambda: _chain("constraint", "pinned"), "dynamic"),
    ("beams in a chain (banded solver), statics", lambda: _chain("transformation", "clamped"), "static"),
    ("a beam on a driven hub (banded solver), dynamics", _hub, "dynamic"),
    ("a frame of beams (sparse solver), dynamics", lambda: _frame("constraint", brace=False), "dynamic"),
    ("a frame of beams (sparse solver), statics", lambda: _frame("transformation", brace=False), "static"),
    ("a frame of beams and bars (sparse solver), statics", lambda: _frame("constraint", brace=True), "static"),
)


def warm_up_common(report=None) -> None:
    """Compile the kernels of the kinds of model in COMMON; report(description, seconds) after each."""
    for description, structure, kind in COMMON:
        start = time.perf_counter()
        if not warm_up(structure(), "lobatto", kind):
            raise AssertionError(f"ancf.warm_up.COMMON: {description}: the structure was refused")
        if report is not None:
            report(description, time.perf_counter() - start)
