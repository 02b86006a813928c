"""Choosing a joint method: the accuracy and the cost of methods T and C, measured side by side.

Every number of docs/joint-methods.md comes from one run of this script. For method T
(`"transformation"`) and method C (`"constraint"`) on 2, 4, 8 and 16 elements per member it measures

- the joint strains, both the kinematic one (`JointSide.strain`, from the end node's slope) and the
  force-balance one (`JointSide.force_strain`, N / EA from the end element's force on the joint);
- the global response: the displacement of a loaded point and the four lowest natural frequencies;

on L-frames at four joint angles, a T-joint, a portal frame, a 2 x 2 grid frame, a braced portal
with a hinge and a bar (statics with small loads, against linear frame theory), on three frames
with gravity or distributed loads in the geometrically nonlinear range (against method C on 64
elements per member) and in dynamics on a three-member pendulum and the grid frame (against method C
on 64 elements per member at the same step, with the step halved to show the reference's own
uncertainty).

Small-load statics: the response's part that is odd in the load, (x(+P) - x(-P)) / 2, is compared
with linear frame theory (tests/linear_frames.py, an independent direct-stiffness solver, exact for
loads at member ends); the odd part removes the geometrically nonlinear effects of second order, so
that what is left is the discretization (and round-off, about 1e-6 of the strains here).

Finally the cost: set-up and solver wall time (time.perf_counter; medians of repeats after a warm-up
run, T and C alternating), steps, Newton iterations, unknowns (system.n) and multipliers (system.m)
of both methods on chains, frames, statics and modes, measured in the same run.

    .venv/bin/python benchmarks/joint_methods.py [--repeats 5] [--json FILE]
"""

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path

import numba
import numpy as np
import scipy
from scipy.optimize import brentq

import ancf
from ancf.studies.benchmarks import grid_frame, stepped_beam

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from linear_frames import Frame  # noqa: E402  (the tests' linear stiffness solver, independent of ancf)

METHODS = {"T": "transformation", "C": "constraint"}
MESHES = (2, 4, 8, 16)
REFERENCE_MESH = 64  # method C on this many elements per member is the reference where theory is not exact
STEEL = dict(E=2.0e11, density=7800.0)
SOFT = dict(E=0.1e9, density=7000.0)  # the folded beam's material (docs/theory.md): slow axial waves
MODE_COUNT = 4
STRAIGHT = "straight cantilever (2 members)"  # the modes study's case with an Euler-Bernoulli solution


# ---------------------------------------------------------------- structures


def l_tip(angle_deg: float) -> tuple[float, float]:
    """The arm's tip of l_frame(angle_deg): 0.6 m from the joint (0, 0.8) at angle_deg from the column."""
    a = math.radians(angle_deg)
    return (0.6 * math.sin(a), 0.8 - 0.6 * math.cos(a))


def l_frame(angle_deg: float, tip_load=(0.3, -0.2)):
    """Builder of a steel L: column 0.8 m (20 x 20 mm) clamped at its base, arm 0.6 m (20 x 10 mm)
    meeting it at `angle_deg` (the angle between the two members at the joint), a load at the arm's tip."""

    def build(method: str, elements: int, load: float = 1.0) -> ancf.Structure:
        """The L by `method` on `elements` per member, the tip load times `load`."""
        joint, tip = (0.0, 0.8), l_tip(angle_deg)
        s = ancf.Structure(joint_method=method)
        s.add_member("column", (0.0, 0.0), joint, elements=elements, width=0.02, height=0.02, **STEEL)
        s.add_member("arm", joint, tip, elements=elements, width=0.02, height=0.01, **STEEL)
        s.add_support((0.0, 0.0), "clamped")
        s.add_point_load(tip, (load * tip_load[0], load * tip_load[1]))
        return s

    return build


def t_joint(method: str, elements: int, load: float = 1.0) -> ancf.Structure:
    """Three steel members at one rigid joint: a clamped column and two arms of different sections,
    loaded at both tips (the left arm is described from its tip to the joint)."""
    s = ancf.Structure(joint_method=method)
    kw = dict(elements=elements, width=0.02, **STEEL)
    s.add_member("column", (0.0, -1.0), (0.0, 0.0), height=0.02, **kw)
    s.add_member("left", (-0.6, 0.0), (0.0, 0.0), height=0.012, **kw)
    s.add_member("right", (0.0, 0.0), (0.8, 0.3), height=0.016, **kw)
    s.add_support((0.0, -1.0), "clamped")
    s.add_point_load((-0.6, 0.0), (-0.2 * load, -0.1 * load))
    s.add_point_load((0.8, 0.3), (0.3 * load, -0.15 * load))
    return s


def portal(method: str, elements: int, load: float = 1.0, beam_load: float = 0.0, gravity: bool = False):
    """A steel portal frame 1 m x 1 m (50 x 50 mm), feet clamped, 1 kN lateral and 2 kN down at the
    top-left corner (times `load`), optionally a load per length on the beam and gravity."""
    s = ancf.Structure(joint_method=method)
    kw = dict(elements=elements, width=0.05, height=0.05, **STEEL)
    s.add_member("left", (0.0, 0.0), (0.0, 1.0), **kw)
    s.add_member("beam", (0.0, 1.0), (1.0, 1.0), **kw)
    s.add_member("right", (1.0, 0.0), (1.0, 1.0), **kw)
    s.add_support((0.0, 0.0), "clamped")
    s.add_support((1.0, 0.0), "clamped")
    s.add_point_load((0.0, 1.0), (1000.0 * load, -2000.0 * load))
    if beam_load:
        s.add_distributed_load("beam", (0.0, beam_load))
    if gravity:
        s.set_gravity((0.0, -9.81))
    return s


def grid_2x2(method: str, elements: int, load: float = 1.0) -> ancf.Structure:
    """grid_frame(2) of the frames benchmark without gravity: its 1 kN lateral load (times `load`) only."""
    s = grid_frame(2, method, elements)
    s.set_gravity((0.0, 0.0))
    (lateral,) = s.point_loads
    s.point_loads = [replace(lateral, force=(load * lateral.force[0], load * lateral.force[1]))]
    return s


def braced_portal(method: str, elements: int, load: float = 1.0) -> ancf.Structure:
    """examples/braced_frame.toml's frame (steel columns 0.1 x 0.1, beam halves 0.1 x 0.15 m with a hinge
    at midspan, a one-element bar brace to the right corner), loaded at the left corner and the hinge."""
    s = ancf.Structure(joint_method=method)
    column, beam = dict(width=0.1, height=0.1, **STEEL), dict(width=0.1, height=0.15, **STEEL)
    s.add_member("left", (0.0, 0.0), (0.0, 3.0), elements=elements, **column)
    s.add_member("beam_left", (0.0, 3.0), (2.0, 3.0), elements=elements, **beam)
    s.add_member("beam_right", (2.0, 3.0), (4.0, 3.0), elements=elements, **beam)
    s.add_member("right", (4.0, 0.0), (4.0, 3.0), elements=elements, **column)
    rod = ancf.Section(A=3.0e-4)
    s.add_member("brace", (0.0, 0.0), (4.0, 3.0), rod, ancf.Material(**STEEL), elements=1, kind="bar")
    s.add_joint((2.0, 3.0), "hinge")
    s.add_support((0.0, 0.0), "clamped")
    s.add_support((4.0, 0.0), "clamped")
    s.add_point_load((0.0, 3.0), (100.0 * load, 0.0))
    s.add_point_load((2.0, 3.0), (0.0, -25.0 * load))
    return s


def pendulum(method: str, elements: int) -> ancf.Structure:
    """Three members of the folded beam's soft material at one rigid joint B = (0.25, 0): AB pinned at A,
    BC hanging at -60 degrees, BD standing up, three sections; released from rest under gravity."""
    s = ancf.Structure(joint_method=method)
    joint = (0.25, 0.0)

    def towards(angle_deg, length):
        a = math.radians(angle_deg)
        return (joint[0] + length * math.cos(a), joint[1] + length * math.sin(a))

    s.add_member("AB", (0.0, 0.0), joint, elements=elements, width=0.02, height=0.02, **SOFT)
    s.add_member("BC", joint, towards(-60.0, 0.2), elements=elements, width=0.02, height=0.015, **SOFT)
    s.add_member("BD", joint, towards(90.0, 0.15), elements=elements, width=0.02, height=0.01, **SOFT)
    s.add_support((0.0, 0.0), "pinned")
    s.set_gravity((0.0, -9.81))
    return s


def straight_cantilever(method: str, elements: int) -> ancf.Structure:
    """Two equal collinear steel members (0.8 m each, 20 x 20 mm) clamped at one end: an Euler-Bernoulli cantilever."""
    s = ancf.Structure(joint_method=method)
    kw = dict(elements=elements, width=0.02, height=0.02, **STEEL)
    s.add_member("inner", (0.0, 0.0), (0.8, 0.0), **kw)
    s.add_member("outer", (0.8, 0.0), (1.6, 0.0), **kw)
    s.add_support((0.0, 0.0), "clamped")
    return s


@dataclass(frozen=True)
class Case:
    """A structure to solve by both methods on every mesh: statics in `load_steps` increments, or
    dynamics to `t_report` at a fixed `step`; `point` is the node whose displacement is compared."""

    name: str
    build: Callable  # build(method, elements[, load]) -> Structure
    point: tuple[float, float]
    load_steps: int = 1
    t_report: float | None = None
    step: float | None = None


LINEAR_CASES = [
    *(Case(f"L-frame {a}°", l_frame(a), l_tip(a)) for a in (60, 90, 120, 150)),
    Case("T-joint (3 members)", t_joint, (0.8, 0.3)),
    Case("portal frame", portal, (0.0, 1.0)),
    Case("grid frame 2 x 2", grid_2x2, (0.0, 2.0)),
    Case("braced portal, hinge + bar", braced_portal, (0.0, 3.0)),
]

NONLINEAR_CASES = [
    Case("L-frame 90°, tip load (100, -150) N", l_frame(90, tip_load=(100.0, -150.0)), l_tip(90), load_steps=10),
    Case(
        "portal, gravity, 5 kN and -10 kN at the corner, -20 kN/m on the beam",
        lambda method, n: portal(method, n, load=5.0, beam_load=-2.0e4, gravity=True),
        (0.0, 1.0),
        load_steps=10,
    ),
    Case("grid frame 2 x 2, gravity + 1 kN", lambda method, n: grid_frame(2, method, n), (0.0, 2.0), load_steps=10),
]

DYNAMIC_CASES = [
    Case("pendulum (3 members), t = 0.1 s, h = 2.5e-5 s", pendulum, (0.25, 0.15), t_report=0.1, step=2.5e-5),
    Case(
        "grid frame 2 x 2, gravity + 1 kN from rest, t = 0.05 s, h = 1e-3 s",
        lambda method, n: grid_frame(2, method, n),
        (0.0, 2.0),
        t_report=0.05,
        step=1e-3,
    ),
]


# ---------------------------------------------------------------- solving and measuring


@dataclass
class Response:
    """Joint strains (kinematic, force balance) on every joint side, a point's displacement, the solver's work."""

    sides: list[tuple]  # (joint point, member, end) of each side
    joint_of_side: np.ndarray
    kinematic: np.ndarray
    force: np.ndarray
    displacement: np.ndarray
    halvings: int = 0  # step halvings in dynamics


def response(system: ancf.System, q: np.ndarray, point, a: np.ndarray | None = None, halvings: int = 0) -> Response:
    """The joint sides' two strains and the displacement of `point` at state q (accelerations a)."""
    sides = ancf.joint_sides(system, q, a)
    return Response(
        sides=[(tuple(round(c, 9) for c in s.xy), s.member, s.end) for s in sides],
        joint_of_side=np.array([s.joint for s in sides]),
        kinematic=np.array([s.strain for s in sides]),
        force=np.array([s.force_strain for s in sides]),
        displacement=ancf.point_position(system, q, point) - np.asarray(point),
        halvings=halvings,
    )


def solve_structure(case: Case, structure: ancf.Structure, step_factor: float = 1.0) -> Response:
    """The response of one of the case's structures by solve_static, or by solve_dynamic (generalized-alpha,
    rho_inf 0.8, from rest) at step_factor times the case's step."""
    system = ancf.System(structure)
    if case.t_report is None:
        return response(system, ancf.solve_static(system, load_steps=case.load_steps).q, case.point)
    traj = ancf.solve_dynamic(system, case.t_report, case.step * step_factor, output_times=[case.t_report])
    i = traj.index(case.t_report)
    return response(system, traj.q[i], case.point, traj.a[i], traj.n_step_reductions)


def solve(case: Case, method: str, elements: int, step_factor: float = 1.0) -> Response:
    """The case's response by one method on one mesh."""
    return solve_structure(case, case.build(method, elements), step_factor)


def odd_response(case: Case, method: str, elements: int) -> Response:
    """(x(+P) - x(-P)) / 2: the response's part that is odd in the load, free of second-order effects."""
    plus, minus = (solve_structure(case, case.build(method, elements, load)) for load in (1.0, -1.0))
    assert plus.sides == minus.sides
    return Response(
        plus.sides,
        plus.joint_of_side,
        (plus.kinematic - minus.kinematic) / 2,
        (plus.force - minus.force) / 2,
        (plus.displacement - minus.displacement) / 2,
    )


def joint_errors(value: np.ndarray, reference: np.ndarray, joint_of_side: np.ndarray) -> np.ndarray:
    """|value - reference| on every side divided by the largest |reference| at that side's joint."""
    scale = np.array([np.abs(reference[joint_of_side == j]).max() for j in joint_of_side])
    return np.abs(value - reference) / scale


def errors(r: Response, reference: Response) -> dict[str, float]:
    """Worst joint errors of both recoveries against the reference's strains, and the displacement's
    error |u - u_ref| / |u_ref|."""
    assert r.sides == reference.sides
    return {
        "kinematic": float(joint_errors(r.kinematic, reference.force, r.joint_of_side).max()),
        "force": float(joint_errors(r.force, reference.force, r.joint_of_side).max()),
        "displacement": float(
            np.linalg.norm(r.displacement - reference.displacement) / np.linalg.norm(reference.displacement)
        ),
    }


def theory_reference(case: Case, template: Response) -> tuple[Response, dict]:
    """Linear frame theory (tests/linear_frames.py): N / EA on every side of `template`'s joints, the
    point's displacement. It is exact for loads at member ends: no checks of its own."""
    structure = case.build("constraint", 1)
    solution = Frame.from_structure(structure).solve()
    strain = np.array([solution.axial_force(member) / structure.member(member).EA for _, member, _ in template.sides])
    return Response(template.sides, template.joint_of_side, strain, strain, solution.displacement(case.point)), {}


def converged_reference(case: Case, _template: Response) -> tuple[Response, dict]:
    """Method C on REFERENCE_MESH elements per member, with its own checks: the change with half that
    mesh, and in dynamics with half the step."""
    fine = solve(case, "constraint", REFERENCE_MESH)
    checks = {f"C {REFERENCE_MESH // 2} el.": solve(case, "constraint", REFERENCE_MESH // 2)}
    if case.t_report is not None:
        checks[f"C {REFERENCE_MESH} el., h / 2"] = solve(case, "constraint", REFERENCE_MESH, step_factor=0.5)
    return fine, {name: errors(r, fine) for name, r in checks.items()}


# ---------------------------------------------------------------- the studies


def strain_study(cases, response_of, reference_of) -> dict:
    """Both methods on every mesh of every case against its reference: worst joint errors, displacements."""
    results = {}
    for case in cases:
        runs = {(label, n): response_of(case, method, n) for label, method in METHODS.items() for n in MESHES}
        reference, checks = reference_of(case, runs[("C", MESHES[0])])
        results[case.name] = dict(
            reference=reference,
            checks=checks,
            runs=runs,
            errors={key: errors(r, reference) for key, r in runs.items()},
            halvings=sum(r.halvings for r in runs.values()),
        )
    return results


def frequencies(build, method: str, elements: int) -> np.ndarray:
    """The MODE_COUNT lowest natural frequencies [Hz] about the undeformed state."""
    return ancf.linear_modes(ancf.System(build(method, elements)), count=MODE_COUNT, about=None).frequency


def euler_bernoulli_cantilever() -> np.ndarray:
    """The straight cantilever's lowest bending frequencies [Hz] from the roots x = beta L of
    cos(x) cosh(x) = -1; its lowest axial frequency lies far above them."""
    f = lambda x: math.cos(x) * math.cosh(x) + 1.0  # noqa: E731
    roots = np.array(
        [brentq(f, (k - 0.5) * math.pi - 0.5, (k - 0.5) * math.pi + 0.5) for k in range(1, MODE_COUNT + 1)]
    )
    member, length = straight_cantilever("constraint", 1).members[0], 1.6
    return roots**2 * math.sqrt(member.EI / (member.rho_A * length**4)) / (2.0 * math.pi)


def modes_study() -> dict:
    """Frequencies of both methods on every mesh against method C on REFERENCE_MESH (and Euler-Bernoulli)."""
    cases = [(c.name, c.build) for c in LINEAR_CASES] + [(STRAIGHT, straight_cantilever)]
    results = {}
    for name, build in cases:
        reference = frequencies(build, "constraint", REFERENCE_MESH)
        half = frequencies(build, "constraint", REFERENCE_MESH // 2)
        runs = {(label, n): frequencies(build, method, n) for label, method in METHODS.items() for n in MESHES}
        t_over_c = np.array([runs[("T", n)] / runs[("C", n)] - 1.0 for n in MESHES])
        results[name] = dict(
            reference=reference,
            check=float(np.abs(half / reference - 1.0).max()),
            errors={key: float(np.abs(f / reference - 1.0).max()) for key, f in runs.items()},
            t_over_c=(float(t_over_c.min()), float(t_over_c.max())),
        )
    straight = results[STRAIGHT]
    straight["euler_bernoulli"] = euler_bernoulli_cantilever()
    off = np.abs(straight["reference"] / straight["euler_bernoulli"] - 1.0)
    straight["reference_vs_euler_bernoulli"] = float(off.max())
    return results


# ---------------------------------------------------------------- cost


def dynamic_run(t_end: float, step: float):
    """solve_dynamic to t_end at a fixed step (recording the end only): Newton iterations, steps."""

    def run(system):
        traj = ancf.solve_dynamic(system, t_end, step, output_times=[t_end])
        return traj.n_iterations_all, traj.n_steps

    return run


def static_run(load_steps: int):
    """solve_static in `load_steps` increments: Newton iterations, steps."""

    def run(system):
        return ancf.solve_static(system, load_steps=load_steps).newton_iterations, load_steps

    return run


def modes_run(system):
    """The ten lowest modes (no Newton iterations, no steps)."""
    ancf.linear_modes(system, count=10)
    return 0, 0


COST_CASES = [  # (what, build(method), run(system) -> (Newton iterations, steps))
    ("chain: stepped beam, 2 x 32 el., 2.5 s at h = 0.01 s", lambda m: stepped_beam(m, 0.002, 32),
     dynamic_run(2.5, 0.01)),
    ("chain: stepped beam, 2 x 512 el., 2.5 s at h = 0.01 s", lambda m: stepped_beam(m, 0.002, 512),
     dynamic_run(2.5, 0.01)),
    *((f"grid {k} x {k}, 4 el./member, 0.05 s at h = 1e-3 s", lambda m, k=k: grid_frame(k, m, 4),
       dynamic_run(0.05, 1e-3)) for k in (2, 6, 12)),
    ("pendulum, 16 el./member, 0.1 s at h = 2.5e-5 s", lambda m: pendulum(m, 16), dynamic_run(0.1, 2.5e-5)),
    ("portal statics, 32 el./member, gravity, 10 load steps",
     lambda m: portal(m, 32, load=5.0, beam_load=-2.0e4, gravity=True), static_run(10)),
    ("grid 6 x 6 statics, 4 el./member, gravity + 1 kN, 10 load steps", lambda m: grid_frame(6, m, 4),
     static_run(10)),
    ("grid 6 x 6, 10 lowest modes, 4 el./member", lambda m: grid_frame(6, m, 4), modes_run),
]  # fmt: skip


def timed_solve(build, method: str, run) -> tuple[float, float, int, int, ancf.System]:
    """Set-up time (ancf.System), solver time, Newton iterations, steps, and the system of one solve."""
    structure = build(method)
    start = time.perf_counter()
    system = ancf.System(structure)
    setup = time.perf_counter() - start
    start = time.perf_counter()
    iterations, steps = run(system)
    return setup, time.perf_counter() - start, iterations, steps, system


def cost_study(repeats: int) -> dict:
    """Both methods on every cost case: set-up and solver wall times, medians of `repeats` after a warm-up
    run of each (Numba compiles, or loads its cache), the methods alternating and their order flipped every
    repeat so that a change in the machine's load reaches both; Newton iterations, steps, n, m."""
    results = {}
    for name, build, run in COST_CASES:
        for method in METHODS.values():
            run(ancf.System(build(method)))
        solves = {label: [] for label in METHODS}
        for repeat in range(repeats):
            for label in list(METHODS)[:: 1 if repeat % 2 == 0 else -1]:
                solves[label].append(timed_solve(build, METHODS[label], run))
        for label, done in solves.items():
            setups, walls, iterations, steps, systems = zip(*done)
            results[(name, label)] = dict(
                setup=statistics.median(setups), wall=statistics.median(walls), spread=(min(walls), max(walls)),
                iterations=iterations[-1], steps=steps[-1], n=systems[-1].n, m=systems[-1].m,
            )  # fmt: skip
    return results


# ---------------------------------------------------------------- report


def percent(x: float) -> str:
    """A relative error as a percentage with three significant digits (small ones in exponent form)."""
    return f"{100.0 * x:.3g} %"


def table(header: list[str], rows: list[list]) -> str:
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def error_table(results: dict) -> str:
    """Worst joint errors of every case, method and recovery on every mesh, then the displacement's."""
    rows = []
    for name, r in results.items():
        for label in METHODS:
            for quantity in ("kinematic", "force", "displacement"):
                what = {"kinematic": "kinematic strain", "force": "force-balance strain"}.get(quantity, quantity)
                rows.append([name, label, what] + [percent(r["errors"][(label, n)][quantity]) for n in MESHES])
    return table(["structure", "method", "quantity"] + [f"{n} el." for n in MESHES], rows)


def side_table(results: dict, names, elements: int) -> str:
    """Every joint side of the named cases: the reference strain and both recoveries of both methods."""
    rows = []
    for name in names:
        r = results[name]
        for i, (xy, member, end) in enumerate(r["reference"].sides):
            runs = [r["runs"][(label, elements)] for label in METHODS]
            values = [v for run in runs for v in (run.kinematic[i], run.force[i])]
            rows.append(
                [name, f"{member} ({end}) at ({xy[0]:g}, {xy[1]:g})", f"{r['reference'].force[i]:.4e}"]
                + [f"{v:.4e}" for v in values]
            )
    recoveries = [f"{label} {rec}" for label in METHODS for rec in ("kinematic", "force")]
    head = ["structure", "side", "reference"] + recoveries
    return table(head, rows)


def reference_table(results: dict) -> str:
    """The reference's displacement and how far its own checks move it: the references' uncertainty."""
    rows = []
    for name, r in results.items():
        u = r["reference"].displacement
        for check, e in r["checks"].items():
            rows.append([name, f"({u[0]:.4g}, {u[1]:.4g})", check]
                        + [percent(e[q]) for q in ("kinematic", "force", "displacement")])  # fmt: skip
    head = ["structure", "reference u [m]", "check", "kinematic strain", "force-balance strain", "displacement"]
    return table(head, rows)


def modes_table(study: dict) -> str:
    """Lowest frequencies: the reference, each method's worst error over the modes, f_T / f_C - 1."""
    rows = [
        [name, ", ".join(f"{f:.5g}" for f in r["reference"]), percent(r["check"])]
        + [percent(r["errors"][(label, n)]) for label in METHODS for n in MESHES]
        + [f"{r['t_over_c'][0]:.2e} to {r['t_over_c'][1]:.2e}"]
        for name, r in study.items()
    ]
    head = (
        ["structure", f"f1..f{MODE_COUNT} [Hz] (C, {REFERENCE_MESH} el.)", f"C {REFERENCE_MESH // 2} el."]
        + [f"{label} {n}" for label in METHODS for n in MESHES]
        + ["f_T / f_C - 1 (all meshes, modes)"]
    )
    straight = study[STRAIGHT]
    exact = ", ".join(f"{f:.6g}" for f in straight["euler_bernoulli"])
    note = (
        f"Euler-Bernoulli, the straight cantilever (1.6 m, 20 x 20 mm steel): {exact} Hz; method C on "
        f"{REFERENCE_MESH} el. per member is off by at most {percent(straight['reference_vs_euler_bernoulli'])}."
    )
    return table(head, rows) + "\n\n" + note


def cost_table(cost: dict) -> str:
    """Both methods per cost case: n, m, times, iterations, and the ratio of the solver times C / T."""
    rows = []
    for name, _, _ in COST_CASES:
        t, c = cost[(name, "T")], cost[(name, "C")]
        for label, r in (("T", t), ("C", c)):
            per_iteration = f"{1e3 * r['wall'] / r['iterations']:.3f}" if r["iterations"] else "-"
            rows.append(
                [name, label, r["n"], r["m"], f"{r['setup']:.4f}", f"{r['wall']:.4f}",
                 f"{r['spread'][0]:.4f}-{r['spread'][1]:.4f}", r["steps"] or "-", r["iterations"] or "-",
                 per_iteration, f"{c['wall'] / t['wall']:.2f}" if label == "C" else ""]
            )  # fmt: skip
    head = ["solve", "method", "n", "m", "set-up [s]", "solver [s]", "min-max [s]", "steps", "Newton it.",
            "ms / it.", "C / T"]  # fmt: skip
    return table(head, rows)


def machine() -> dict:
    """Where and when the run was made."""
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), "?")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    changed = subprocess.run(["git", "status", "--porcelain", "src"], cwd=ROOT, capture_output=True, text=True)
    return {
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average": os.getloadavg()[0],
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "commit": commit.stdout.strip() or "?",
        "src_files_changed": len(changed.stdout.splitlines()),  # uncommitted changes under src/
    }


def jsonable(value):
    """Nested results (tuple keys, arrays, Responses) as JSON values."""
    if isinstance(value, dict):
        return {" ".join(map(str, k)) if isinstance(k, tuple) else str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, Response):
        return jsonable(vars(value))
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def main(argv=None) -> None:
    """Run every study and print its tables (and write the JSON file if asked)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats of every cost case (default 5)")
    parser.add_argument("--json", type=Path, help="also write every number to this file")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    where = machine()
    linear = strain_study(LINEAR_CASES, odd_response, theory_reference)
    nonlinear = strain_study(NONLINEAR_CASES, solve, converged_reference)
    dynamic = strain_study(DYNAMIC_CASES, solve, converged_reference)
    modes = modes_study()
    cost = cost_study(args.repeats)
    total = time.perf_counter() - start
    l_frames = [c.name for c in LINEAR_CASES if c.name.startswith("L-frame")]
    sections = [
        f"# Joint methods T and C, measured\n\n`benchmarks/joint_methods.py --repeats {args.repeats}`: "
        f"{where['date']}, {where['cores']} x {where['cpu']}, Python {where['python']}, NumPy {where['numpy']}, "
        f"SciPy {where['scipy']}, Numba {where['numba']}, "
        f"commit {where['commit']} with {where['src_files_changed']} files of src/ changed, load average "
        f"{where['load_average']:.2f} at the start and {os.getloadavg()[0]:.2f} at the end; {total:.1f} s in all. "
        f"Errors: joint strains |e - e_ref| / (largest |e_ref| at that joint), worst side; displacement "
        f"|u - u_ref| / |u_ref|.",
        "## Statics, small loads, odd part of +-P, against linear frame theory\n\n" + error_table(linear),
        f"### Every joint side at {MESHES[1]} elements per member (reference: N / EA of linear frame theory)\n\n"
        + side_table(linear, l_frames + ["braced portal, hinge + bar"], MESHES[1]),
        f"## Statics, nonlinear range, against method C on {REFERENCE_MESH} el./member\n\n"
        + error_table(nonlinear)
        + "\n\n"
        + reference_table(nonlinear),
        f"## Dynamics, against method C on {REFERENCE_MESH} el./member at the same step\n\n"
        + error_table(dynamic)
        + "\n\n"
        + reference_table(dynamic)
        + "\n\nstep halvings in the runs: "
        + ", ".join(f"{name}: {r['halvings']}" for name, r in dynamic.items()),
        f"### Every joint side of the pendulum at {MESHES[-1]} elements per member (reference: C, "
        f"{REFERENCE_MESH} el., force balance)\n\n" + side_table(dynamic, [DYNAMIC_CASES[0].name], MESHES[-1]),
        f"## Lowest {MODE_COUNT} natural frequencies, worst error over them, against method C on {REFERENCE_MESH} "
        "el./member\n\n" + modes_table(modes),
        f"## Cost (medians of {args.repeats} after a warm-up)\n\n" + cost_table(cost),
    ]
    print("\n\n".join(sections))
    if args.json:
        numbers = dict(machine=where, total_seconds=total, linear=linear, nonlinear=nonlinear, dynamic=dynamic,
                       modes=modes, cost=cost)  # fmt: skip
        args.json.write_text(json.dumps(jsonable(numbers), indent=1))


if __name__ == "__main__":
    main()
