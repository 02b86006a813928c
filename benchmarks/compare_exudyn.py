"""Side-by-side benchmark of ancf against Exudyn 1.13.6 on chains (the stepped beam) and grid frames.

Chains: the stepped straight beam (docs/theory.md), H2 = 0.004 m, pinned at A, falling under
gravity, 2.5 s at h = 0.01 s, 32, 512 and 2048 elements per member. Frames:
``ancf.studies.benchmarks.grid_frame(k, method, 4)``, k x k square bays of 1 m, 4 elements per
member, clamped bases, gravity and 1 kN lateral load at the top-left corner, 0.05 s at h = 1e-3 s,
k = 2, 6, 12, 24 (the Exudyn model: benchmarks/exudyn_frames.py). Both: generalized-alpha with
rho_inf = 0.8, both joint methods, the same Newton settings.

Both codes run in this one process, alternating, several repeats (fewer for big sizes), medians
printed. Only the solver is timed (ancf: ``solve_dynamic`` after a warm-up run that compiles Numba;
Exudyn: ``SolveDynamic``); building the model is setup, printed apart. The results of the two codes
are checked against each other, so that the comparison is of the same work. A fit of ancf's time
per Newton iteration against the number of unknowns then says how its cost grows with the size.
See benchmarks/README.md and docs/performance.md.

    python benchmarks/compare_exudyn.py              # chains and frames (about 10 minutes)
    python benchmarks/compare_exudyn.py --quick      # 32 elements per member; 2 and 6 bays
    python benchmarks/compare_exudyn.py --no-chains --bays 2 6 12 --repeats 1
    python benchmarks/compare_exudyn.py --scaling    # ancf alone on larger chains and frames
    python benchmarks/compare_exudyn.py --profile    # where ancf's time goes, one run per size
"""

from __future__ import annotations

import argparse
import cProfile
import json
import math
import os
import platform
import pstats
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from exudyn_frames import BAY, run_exudyn_frame  # noqa: E402
from exudyn_stepped_beam import EXUDYN_VERSION, L_AB, L_BC, import_exudyn, run_exudyn  # noqa: E402

# ancf and Exudyn are imported where they are used, so that a memory-measuring child process
# (--child) loads only the code it measures

RHO_INF = 0.8
METHODS = ("transformation", "constraint")
# Newton settings of both problems: both test the increment at 1e-10 (see differences() and benchmarks/README.md)
ANCF_NEWTON = dict(rtol=1e-8, xtol=1e-10)
EXUDYN_NEWTON = dict(newton_residual_mode=1, newton_per_coordinate=True, newton_rel_tol=1e-10, newton_abs_tol=1e-10)

# --- agreement checks ----------------------------------------------------------------------------
# On the chains Exudyn starts from a0 = 0 (its consistent start diverges there from 512 elements per
# member), ancf from consistent accelerations; the tolerances are set by what that alone does. On
# the frames both start from consistent accelerations (Exudyn's default, which converges there at
# every size): the same discrete equations from the same start.
#
# Chains: a0 = 0 moves the tip at 2.5 s by about 2.8e-3 m and the joint strains at 0.6 s by about
# 0.3 %, on every mesh (measured, and measured again by this script at the smallest size). The
# tolerances are about twice that: a wrong model (a different quadrature rule changes the strain
# ratio by a factor 2 to 4 on coarse meshes, a wrong joint its ratio by a factor 2) or a wrong
# integrator is far outside them.
TIP_TOL = 5e-3  # m, |tip_ancf - tip_exudyn| at 2.5 s
STRAIN_TOL = 0.01  # relative, each joint strain at 0.6 s and their ratio
# With the same (consistent) start, checked at the smallest size where Exudyn's consistent start
# converges: the two codes solve the same discrete equations, up to the strain measure (eps^2/2,
# 4e-6 relative) and the Newton tolerances; measured 1e-10 m and 2e-5.
TIP_TOL_SAME_START = 1e-6
STRAIN_TOL_SAME_START = 1e-4
#
# Frames: the top corners (0, k) and (k, k) at 0.05 s, both codes from consistent accelerations:
# measured 4e-11 m at 2 bays and 2e-10 to 6e-10 m at 6 (1.5e-8 m at 24 bays: ancf's Newton test is
# relative to 1 + the structure's size). Outside the tolerance: the quadrature rule ("gauss": 5e-8 m
# at 2 bays, 4e-6 m at 24), the mesh (8 elements per member instead of 4: 1.3e-7 m at 2 bays, 7e-6 m
# at 24), a missing lateral load (4e-4 to 1.5e-3 m). At the smallest frame the script also runs
# Exudyn from a0 = 0, the chains' start: it moves the corners by 5.1e-5 m at 2 bays (1.6e-5 m at 6,
# 9e-6 m at 12 and 7e-6 to 9e-6 m at 24), which CORNER_TOL_A0 allows for.
CORNER_TOL_SAME_START = 5e-8  # m, |corner_ancf - corner_exudyn| at t_end, both top corners
CORNER_TOL_A0 = 1e-4


# --- machine and versions ------------------------------------------------------------------------
def machine() -> dict:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor() or "?"
    mem = "?"
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem = f"{int(line.split()[1]) / 2**20:.1f} GiB"
    except OSError:
        pass
    try:
        root = HERE.parent
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "src"], cwd=root, capture_output=True, text=True)
        rev = commit.stdout.strip() + (" (src modified)" if dirty.stdout.strip() else "")
    except OSError:
        rev = "?"
    import numba
    import scipy

    import ancf

    source = Path(ancf.__file__).resolve().parent
    if source != (HERE.parent / "src" / "ancf").resolve():  # e.g. PYTHONPATH to an exported commit
        rev = f"ancf imported from {source}, not from this checkout (at {rev})"
    exu = import_exudyn()
    return {
        "date": time.strftime("%Y-%m-%d %H:%M %Z"),
        "ancf_commit": rev,
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "memory": mem,
        "load_average": load_average(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "ancf": ancf.__version__,
        "exudyn": exu.config.Version(),
    }


def load_average() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def differences() -> list[str]:
    """Every way the two codes' runs differ on both problems (printed with the results)."""
    return [
        "initial accelerations: ancf consistent (solves [[M, C_q^T], [C_q, 0]] [a0, lam0] = [F, 0]); Exudyn "
        "consistent too on the frames (computeInitialAccelerations=True, its default), a0 = 0 on the chains "
        "(computeInitialAccelerations=False, resetAccelerations=True), because there its consistent start "
        "diverges in the first step from 512 elements per member at h = 0.01 s",
        "Newton: ancf stops when its estimate of the error left after an increment, theta/(1 - theta) max|dq| "
        "with theta = max|dq_k|/max|dq_k-1|, is <= 1e-10 (1 + the structure's size in m) (Hairer-Wanner; else at "
        "an evaluation with max|dq| <= that, |C| <= 1e-10 and ||R||/max(|F_ext|, |M a|) <= 1e-8 or at its "
        "round-off floor); Exudyn residualMode=1 with weightTolerancePerCoordinate: rms(dq_ODE2) <= 1e-10 or "
        "||dq_ODE2|| <= 1e-10 ||dq_1|| (the increment itself). Both test Newton increments at 1e-10 per "
        "coordinate; a tighter Exudyn test stalls at its round-off floor at 2048 elements per member (the "
        "unweighted 2-norm at 1e-10 fails at t = 0.39 s), and Exudyn's default residualMode=0 tests the unscaled "
        "residual, whose round-off floor grows with the mesh",
        "predictor: ancf constant acceleration (Newton restarts from q1 = q when that is far off); "
        "Exudyn its own generalized-alpha predictor",
        "integration rule: the same; ancf 'lobatto' = Exudyn useReducedOrderIntegration=2 "
        "(axial 3-point Lobatto, bending 2-point Gauss)",
        "strain measure in the element: ancf Green-Lagrange (|r'|^2 - 1)/2, Exudyn |r'| - 1 (differ by eps^2/2); "
        "both use the curvature (r' x r'')/|r'|^2",
        "ordering and symbolic analysis of the linear solver: in the timed solve in both codes (ancf chooses its "
        "solver in solve_dynamic, on a fresh System; Exudyn analyzes the pattern at its first factorization)",
        "energy check: ancf evaluates the energy after every step (it halves steps that create energy); "
        "Exudyn evaluates 5 sensors every step on the chains, none on the frames",
        "Exudyn runs its fast module (exudynCPPfast, no range checks), one thread, EigenSparse LU "
        "(reuseAnalyzedPattern=True)",
    ]


# --- the two problems ------------------------------------------------------------------------------
class Problem:
    """One benchmark problem as the comparison sees it; Chain and Frame fill in what differs.

    A case is (method, size), size counted as `size_label` says. `results` of a run are the
    values the agreement check compares, the same keys for ancf and Exudyn.
    """

    kind = ""  # "chain" or "frame": the name in the options, the JSON and the child processes
    title = ""
    size_label = ""
    sizes: tuple[int, ...] = ()
    quick_sizes: tuple[int, ...] = ()
    scaling_sizes: tuple[int, ...] = ()
    repeats: dict[int, int] = {}
    t_end = step = scaling_t_end = warm_up_t_end = 0.0
    warm_up_size = 0
    consistent_start = False  # Exudyn's start in the timed runs: consistent accelerations, or a0 = 0
    other_start_max = 0  # the check from Exudyn's other start runs at the smallest size if it is at most this

    def structure(self, method: str, size: int):
        raise NotImplementedError

    def elements(self, size: int) -> int:
        raise NotImplementedError

    def output_times(self, t_end: float) -> tuple[float, ...]:
        raise NotImplementedError

    def ancf_results(self, system, traj, t_end: float) -> dict:
        raise NotImplementedError

    def run_exudyn(self, method: str, size: int, t_end: float, consistent_start: bool, before_solve) -> dict:
        """Exudyn's run (exudyn_stepped_beam / exudyn_frames), with "results" added (None if it failed)."""
        raise NotImplementedError

    def distance(self, a: dict, b: dict) -> float:
        """The largest distance between the positions compared in two runs' results [m]."""
        raise NotImplementedError

    def compare(self, a: dict, b: dict, same_start: bool) -> dict:
        """{"pass", "values": {name: difference}, "detail"} of results a (ancf) and b (Exudyn)."""
        raise NotImplementedError

    def tolerances(self, same_start: bool) -> str:
        raise NotImplementedError

    def differences(self) -> list[str]:
        raise NotImplementedError


class Chain(Problem):
    """The stepped straight beam, two collinear members AB and BC of n elements each."""

    kind = "chain"
    size_label = "el./member"
    title = "chains: stepped straight beam (docs/theory.md), H2 = 0.004 m, pinned at A, falling, 2.5 s at h = 0.01 s"
    sizes = (32, 512, 2048)
    quick_sizes = (32,)
    scaling_sizes = (2048, 8192, 32768)
    repeats = {32: 5, 512: 3, 2048: 2}
    t_end, step, scaling_t_end, warm_up_t_end = 2.5, 0.01, 0.1, 0.05
    warm_up_size = 4
    other_start_max = 128
    H2 = 0.004
    t_strain = 0.6  # the joint strains are compared at this instant (if the run gets there)

    def structure(self, method, n):
        from ancf.studies.benchmarks import stepped_beam

        return stepped_beam(method, self.H2, n)

    def elements(self, n):
        return 2 * n

    def output_times(self, t_end):
        return tuple(t for t in (self.t_strain,) if t < t_end) + (t_end,)

    def ancf_results(self, system, traj, t_end):
        import ancf

        tip = ancf.point_position(system, traj.q[traj.index(t_end)], (L_AB + L_BC, 0.0))
        out = {"tip": [float(tip[0]), float(tip[1])], "strains": None}
        if self.t_strain < t_end:
            i = traj.index(self.t_strain)
            side = {s.member: s for s in ancf.joint_sides(system, traj.q[i], traj.a[i])}  # the joint at B
            left, right = side["AB"], side["BC"]
            out["strains"] = {
                "left": left.strain,
                "right": right.strain,
                "force_left": left.force_strain,
                "force_right": right.force_strain,
            }
        return out

    def run_exudyn(self, method, n, t_end, consistent_start, before_solve):
        r = run_exudyn(
            n,
            H2=self.H2,
            method=method,
            t_end=t_end,
            h=self.step,
            rho_inf=RHO_INF,
            output_times=(self.t_strain,) if self.t_strain < t_end else (),
            reduced_integration=2,
            compute_initial_accelerations=consistent_start,
            before_solve=before_solve,
            **EXUDYN_NEWTON,
        )
        o = r["outputs"].get(self.t_strain)
        strains = {"left": o["strain_left"], "right": o["strain_right"]} if o else None
        r["results"] = {"tip": r["tip_end"], "strains": strains} if r["ok"] else None
        return r

    def distance(self, a, b):
        return math.dist(a["tip"], b["tip"])

    def compare(self, a, b, same_start):
        tip_tol, strain_tol = (TIP_TOL_SAME_START, STRAIN_TOL_SAME_START) if same_start else (TIP_TOL, STRAIN_TOL)
        sa, sb = a["strains"], b["strains"]
        if sa is None or sb is None:
            return {"pass": False, "why": f"no joint strains at {self.t_strain} s"}
        values = {
            "|d tip| [m]": self.distance(a, b),
            "d eps_L": _rel(sa["left"], sb["left"]),
            "d eps_R": _rel(sa["right"], sb["right"]),
            "d ratio": _rel(sa["right"] / sa["left"], sb["right"] / sb["left"]),
        }
        ok = values["|d tip| [m]"] <= tip_tol and max(list(values.values())[1:]) <= strain_tol

        def strains(s):
            return f"{s['left']:.5e}, {s['right']:.5e} ({s['right'] / s['left']:.4f})"

        detail = f"eps_L, eps_R (R/L): ancf {strains(sa)}, Exudyn {strains(sb)}"
        return {"pass": ok, "values": values, "detail": detail}

    def tolerances(self, same_start):
        tip, strain = (TIP_TOL_SAME_START, STRAIN_TOL_SAME_START) if same_start else (TIP_TOL, STRAIN_TOL)
        return (
            f"tip at {self.t_end} s within {tip:g} m, joint strains at {self.t_strain} s (Green-Lagrange strains "
            f"of the node slopes at B in both codes) and their ratio within {strain:g} relative"
        )

    def differences(self):
        return [
            "joint at B: method T ancf's map, Exudyn one shared node; method C ancf r'_L x r'_R = 0, Exudyn two "
            "CoordinateConstraints and a JointGeneric (r'_L x r'_R)/(|r'_L||r'_R|) = 0 (same solution)",
            "linear solver: ancf the one its cost estimate chooses (printed: banded LDL^T for these chains)",
        ]


class Frame(Problem):
    """The k x k bay grid frame of ancf.studies.benchmarks.grid_frame, 4 elements per member."""

    kind = "frame"
    size_label = "bays"
    elements_per_member = 4
    title = (
        "frames: grid_frame(k, method, 4), k x k bays of 1 m, clamped bases, gravity, 1 kN lateral load at the "
        "top-left corner, 0.05 s at h = 1e-3 s"
    )
    sizes = (2, 6, 12, 24)
    quick_sizes = (2, 6)
    scaling_sizes = (24, 48)
    repeats = {2: 5, 6: 3, 12: 2, 24: 1}
    t_end, step, warm_up_t_end = 0.05, 1e-3, 0.005  # ancf.studies.benchmarks.FRAME's t_end and step
    scaling_t_end = t_end
    warm_up_size = 2
    consistent_start = True
    other_start_max = 6

    def structure(self, method, k):
        from ancf.studies.benchmarks import grid_frame

        return grid_frame(k, method, self.elements_per_member)

    def elements(self, k):
        return (2 * k + 1) * k * self.elements_per_member

    def corners(self, k):
        return ((0.0, k * BAY), (k * BAY, k * BAY))

    def output_times(self, t_end):
        return (t_end,)

    def ancf_results(self, system, traj, t_end):
        import ancf

        q = traj.q[traj.index(t_end)]
        k = round(system.size / BAY)
        return {"corners": [[float(v) for v in ancf.point_position(system, q, p)] for p in self.corners(k)]}

    def run_exudyn(self, method, k, t_end, consistent_start, before_solve):
        r = run_exudyn_frame(
            k,
            method,
            self.elements_per_member,
            t_end=t_end,
            h=self.step,
            rho_inf=RHO_INF,
            points=self.corners(k),
            before_solve=before_solve,
            compute_initial_accelerations=consistent_start,
            **EXUDYN_NEWTON,
        )
        r["results"] = {"corners": r["positions"]} if r["ok"] else None
        return r

    def distance(self, a, b):
        return max(math.dist(p, q) for p, q in zip(a["corners"], b["corners"]))

    def compare(self, a, b, same_start):
        tol = CORNER_TOL_SAME_START if same_start else CORNER_TOL_A0
        values = {f"|d {name}| [m]": math.dist(p, q) for name, p, q in zip(("TL", "TR"), a["corners"], b["corners"])}
        k = round(a["corners"][1][0])
        moved = [[p[0] - x, p[1] - y] for p, (x, y) in zip(a["corners"], self.corners(k))]
        detail = f"ancf top-left corner moved ({moved[0][0]:+.4e}, {moved[0][1]:+.4e}) m"
        return {"pass": max(values.values()) <= tol, "values": values, "detail": detail}

    def tolerances(self, same_start):
        tol = CORNER_TOL_SAME_START if same_start else CORNER_TOL_A0
        return f"top corners (TL (0, k), TR (k, k)) at {self.t_end} s within {tol:g} m"

    def differences(self):
        return [
            "method T: ancf eliminates the joints (one position and slope per joint, the members' slopes rotated "
            "from it); Exudyn shares nodes along each straight column and beam and ties the beam's node to the "
            "column's by one linear CoordinateVector connector (4 equations per joint)",
            "method C: ancf shares the position and adds one r'_k x A r'_0 = 0 per further member end; Exudyn "
            "two CoordinateConstraints (x, y) and a JointGeneric on the rotation (the same equation divided by "
            "|r'_0||r'_k|) plus 5 trivial equations lambda = 0 for its free axes",
            "clamped bases: ancf r' = s t0 by elimination; Exudyn 3 CoordinateConstraints to ground. So Exudyn "
            "solves more unknowns than ancf (both counts printed)",
            "linear solver: ancf the one its cost estimate chooses (printed: sparse supernodal LDL^T, nested "
            "dissection, for these frames); Exudyn EigenSparse LU",
        ]


CHAIN, FRAME = Chain(), Frame()
PROBLEMS = {p.kind: p for p in (CHAIN, FRAME)}


# --- one run of each code ------------------------------------------------------------------------
def ancf_system(problem: Problem, method: str, size: int):
    """ancf's System of a case and the time to build it (setup)."""
    import ancf

    t0 = time.perf_counter()
    system = ancf.System(problem.structure(method, size), "lobatto")
    return system, time.perf_counter() - t0


def solve_ancf(problem: Problem, system, t_end: float):
    """ancf's solve of a case: generalized-alpha at the problem's step with the benchmark's Newton settings."""
    import ancf

    integrator = ancf.GeneralizedAlpha(rho_inf=RHO_INF)
    newton = ancf.Newton(**ANCF_NEWTON)
    return ancf.solve_dynamic(system, t_end, problem.step, integrator, newton, output_times=problem.output_times(t_end))


def run_ancf(
    problem: Problem, method: str, size: int, t_end: float | None = None, system=None, kernels: bool = False
) -> dict:
    """One timed ancf run (a fresh System unless given); kernels: also time the parts of a Newton iteration."""
    import ancf

    t_end = t_end or problem.t_end
    setup = 0.0
    if system is None:
        system, setup = ancf_system(problem, method, size)
    rss0 = reset_peak()
    c0, t0 = time.process_time(), time.perf_counter()
    try:
        traj = solve_ancf(problem, system, t_end)
    except ancf.SolverError as err:
        traj = err.trajectory
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    growth = peak_mib() - rss0 if rss0 is not None else None
    solver = system.linear_solver()  # the one solve_dynamic chose (cached)
    r = {
        "ok": bool(traj.completed),
        "message": traj.message,
        "setup_time_s": setup,
        "solve_wall_time_s": wall,
        "solve_cpu_time_s": cpu,
        "solve_peak_growth_mib": growth,
        "n_steps": traj.n_steps,
        # every Newton iteration, those of halved (failed) step attempts too (Trajectory.n_iterations
        # counts the accepted steps' iterations only)
        "newton_iterations": traj.n_iterations_all,
        "newton_iterations_accepted": traj.n_iterations,
        "n_step_reductions": traj.n_step_reductions,
        "reductions": [(float(t), float(h), why) for t, h, why in traj.reductions],
        "n_factorizations": traj.n_factorizations,
        "n_unknowns": system.N,
        "n_elements": system.mesh.n_elements,
        "system": system.describe(),
        "linear_solver": solver.describe(),
        "linear_solver_reason": solver.reason,
        "factor_flops": float(solver.flops),
        "factor_nnz": int(solver.nnz),
        "supernodes": getattr(solver, "supernodes", None),
        "results": problem.ancf_results(system, traj, t_end) if traj.completed else None,
    }
    if kernels and traj.completed:
        r["kernels_ms"] = kernel_times(problem, method, size, system, traj, t_end)
    return r


def run_exu(
    problem: Problem, method: str, size: int, t_end: float | None = None, consistent_start=None, before_solve=None
) -> dict:
    """One timed Exudyn run, with the growth of the resident set during its solve; from the problem's
    start unless consistent_start says otherwise."""
    if consistent_start is None:
        consistent_start = problem.consistent_start
    rss0 = []

    def before():
        if before_solve is not None:
            before_solve()
        rss0.append(reset_peak())

    r = problem.run_exudyn(method, size, t_end or problem.t_end, consistent_start, before)
    r["solve_peak_growth_mib"] = peak_mib() - rss0[0] if rss0 and rss0[0] is not None else None
    r["n_unknowns"] = r["n_ode2"] + r["n_ae"]
    return r


def warm_up(problems) -> None:
    """Compile ancf's Numba kernels (or load them from the cache) and load Exudyn's module: a short
    run of the smallest case of each problem and method (the chains use ancf's banded solver, the
    frames its sparse one)."""
    for p in problems:
        for m in METHODS:
            run_ancf(p, m, p.warm_up_size, t_end=p.warm_up_t_end)
            run_exu(p, m, p.warm_up_size, t_end=p.warm_up_t_end)


# --- the parts of one ancf Newton iteration --------------------------------------------------------
def _best_time(fn, min_time: float = 0.2) -> float:
    """Seconds per call of fn(): the fastest of 5 batches of calls lasting about min_time / 5 each."""
    fn()
    k, t = 1, 0.0
    while True:
        t0 = time.perf_counter()
        for _ in range(k):
            fn()
        t = time.perf_counter() - t0
        if t >= min_time / 5:
            break
        k *= 4
    best = t / k
    for _ in range(4):
        t0 = time.perf_counter()
        for _ in range(k):
            fn()
        best = min(best, (time.perf_counter() - t0) / k)
    return best


_LOOPS = {}


def compiled_loops() -> dict:
    """Compiled loops that call ancf's kernels k times (compiled once per process and argument types).

    A call of a compiled function from Python unboxes its arguments: for ancf's named tuples of
    equations and solver states that is about 10 to 15 us a call, which the compiled Newton loop
    never pays; timed in a compiled loop, the kernels cost what they cost there.
    """
    if not _LOOPS:
        from numba import njit

        from ancf.linalg.interface import RETRY, factor, factor_pivoting, solve
        from ancf.system import evaluate

        @njit
        def evaluate_k(k, eq, q, a, lam, scale, mass_factor, load_factor, R, data, with_matrix, with_inertia):
            for _ in range(k):
                evaluate(eq, q, a, lam, scale, mass_factor, load_factor, 0.0, R, data, with_matrix, with_inertia)

        @njit
        def refill_k(k, state, saved):
            for _ in range(k):
                state.storage[:] = saved

        @njit
        def factor_k(k, state, saved):
            fallback = False
            for _ in range(k):
                state.storage[:] = saved
                if factor(state) == RETRY:
                    fallback = True
                    state.storage[:] = saved
                    factor_pivoting(state)
            return fallback

        @njit
        def solve_k(k, state, rhs, x):
            for _ in range(k):
                solve(state, rhs, x)

        _LOOPS.update(evaluate=evaluate_k, refill=refill_k, factor=factor_k, solve=solve_k)
    return _LOOPS


def per_call(loop, *args, min_time: float = 0.01) -> float:
    """Seconds per kernel call: loop(k, *args) timed by _best_time with k such that a call lasts min_time."""
    loop(1, *args)
    t0 = time.perf_counter()
    loop(1, *args)
    k = max(1, int(min_time / max(time.perf_counter() - t0, 1e-7)))
    return _best_time(lambda: loop(k, *args)) / k


def kernel_times(problem: Problem, method: str, size: int, system, traj, t: float) -> dict:
    """The parts of one ancf Newton iteration timed alone at the state of instant t (ms per call).

    evaluate: residual and Newton's matrix in one compiled pass, straight into the linear solver's
    storage; R only: the residual alone; factor: the factorization (LDL^T, or the fallback the
    solver asks for, "fallback" says if it did); solve: forward and back substitution; all in
    compiled loops (compiled_loops). choice: the linear solver's choice (orderings, symbolic
    analysis) on a fresh System, which the timed solve includes. These are ancf internals (the
    compiled step's own calls): returns {"error": ...} if they changed.
    """
    try:
        import ancf
        from ancf.solvers.generalized_alpha import State, _iteration, _Stepper

        loops = compiled_loops()
        integrator, newton = ancf.GeneralizedAlpha(rho_inf=RHO_INF), ancf.Newton(**ANCF_NEWTON)
        st = _Stepper(system, integrator, newton, "auto", energy_growth=1e-3)  # (no step is taken: no energy check)
        i = traj.index(t)
        q, a = traj.q[i].copy(), traj.a[i].copy()
        start = State(q, traj.v[i], a, a, traj.lam[i])  # (the auxiliary acceleration is not needed here)
        it = _iteration(st.eq, st.scheme, start, problem.step, t + problem.step, st.Ma)
        lam = traj.lam[i] / it.scale
        state, R, x = st.solver, np.zeros(system.N), np.zeros(system.N)
        factors = (it.scale, it.mass_factor, it.load_factor)

        def evaluate(matrix: bool) -> float:
            return per_call(loops["evaluate"], st.eq, q, a, lam, *factors, R, state.storage, matrix, it.with_inertia)

        out = {"evaluate": evaluate(True), "evaluate R only": evaluate(False)}
        loops["evaluate"](1, st.eq, q, a, lam, *factors, R, state.storage, True, it.with_inertia)
        saved = state.storage.copy()
        fallback = loops["factor"](1, state, saved)
        out["factor"] = max(0.0, per_call(loops["factor"], state, saved) - per_call(loops["refill"], state, saved))
        loops["factor"](1, state, saved)  # the refills above left the matrix, not its factors
        out["solve"] = per_call(loops["solve"], state, R, x)
        fresh, _ = ancf_system(problem, method, size)
        t0 = time.perf_counter()
        fresh.linear_solver()
        out["choice"] = time.perf_counter() - t0
        out = {k: 1e3 * v for k, v in out.items()}
        out["fallback"] = bool(fallback)
        return out
    except Exception as err:  # internals changed: say so, do not fail the benchmark
        return {"error": repr(err)}


# --- memory ---------------------------------------------------------------------------------------
# tracemalloc sees only Python's allocations, not Exudyn's C++ ones nor LAPACK's; getrusage's ru_maxrss
# is the peak of the whole process and survives exec (a child starts with its parent's peak). So the
# peak resident set size is read from /proc/self/status (VmHWM, per address space), and reset to the
# current size before a solve by writing 5 to /proc/self/clear_refs (Linux >= 4.0).
def _status_mib(field: str) -> float | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def reset_peak() -> float | None:
    """Reset the peak resident set size to the current one; return the current one (MiB)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        return None
    return _status_mib("VmRSS")


def peak_mib() -> float | None:
    return _status_mib("VmHWM")


def child(code: str, kind: str, method: str, size: int, t_end: float) -> None:
    """Run one case in this (fresh) process and print its peak resident set size as JSON."""
    problem = PROBLEMS[kind]
    marks = {}
    if code == "ancf":
        run_ancf(problem, method, problem.warm_up_size, t_end=problem.warm_up_t_end)  # load the compiled kernels
        system, _ = ancf_system(problem, method, size)
        marks["setup_peak"] = peak_mib()
        r = run_ancf(problem, method, size, t_end=t_end, system=system)
    else:
        import_exudyn()
        r = run_exu(
            problem, method, size, t_end=t_end, before_solve=lambda: marks.__setitem__("setup_peak", peak_mib())
        )
    marks["solve_peak"] = peak_mib()  # the peak was reset at the start of the solve
    marks["solve_growth"] = r["solve_peak_growth_mib"]
    marks["peak"] = max(marks["setup_peak"], marks["solve_peak"])
    marks["ok"] = r["ok"]
    print(json.dumps(marks))


def peak_memory(code: str, problem: Problem, method: str, size: int, t_end: float) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", code, problem.kind, method, str(size), str(t_end)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    for line in reversed(out.stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    return {"error": (out.stderr or out.stdout)[-500:]}


def print_memory(problem: Problem, size: int, methods, codes=("ancf", "exudyn"), t_end=None) -> dict:
    """Peak memory of the largest case, each code alone in a fresh process."""
    print()
    print(
        f"Peak resident set size (VmHWM) of a fresh process that imports one code and runs the {problem.kind} "
        f"{size} ({problem.size_label}): after import, warm-up and model build, and during the solve (peak reset "
        "at its start; '+' = growth over the resident size at its start):"
    )
    mem = {}
    for m in methods:
        for code in codes:
            r = peak_memory(code, problem, m, size, t_end or problem.t_end)
            mem[f"{problem.kind}/{size}/{m}/{code}"] = r
            if "peak" in r:
                print(
                    f"  {code:<6} {m:<14} setup {r['setup_peak']:7.1f} MiB, solve {r['solve_peak']:7.1f} MiB "
                    f"(+{r['solve_growth']:.1f} MiB), process peak {r['peak']:7.1f} MiB"
                )
            else:
                print(f"  {code:<6} {m:<14} failed: {r.get('error')}")
    return mem


# --- summaries and tables --------------------------------------------------------------------------
def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def _med(runs, key):
    return statistics.median(r[key] for r in runs)


def _max_growth(runs) -> float:
    g = [r["solve_peak_growth_mib"] for r in runs if r.get("solve_peak_growth_mib") is not None]
    return max(g) if g else float("nan")


def _spread(runs) -> tuple[float, float]:
    return min(r["solve_wall_time_s"] for r in runs), max(r["solve_wall_time_s"] for r in runs)


def summarize(problem: Problem, size: int, method: str, runs_a: list[dict], runs_e: list[dict]) -> dict:
    """Medians and counts of one case's repeats (a row of the tables)."""
    a, e = runs_a[-1], runs_e[-1]
    ta, te = _med(runs_a, "solve_wall_time_s"), _med(runs_e, "solve_wall_time_s")
    ia, ie = a["newton_iterations"], e["newton_iterations"]
    elements = problem.elements(size)
    kernels = next((r["kernels_ms"] for r in runs_a if "kernels_ms" in r), None)
    return {
        "size": size,
        "method": method,
        "elements": elements,
        "repeats": len(runs_a),
        "ancf_s": ta,
        "exudyn_s": te,
        "ratio": te / ta,
        "ancf_cpu_s": _med(runs_a, "solve_cpu_time_s"),
        "exudyn_cpu_s": _med(runs_e, "solve_cpu_time_s"),
        "cpu_ratio": _med(runs_e, "solve_cpu_time_s") / _med(runs_a, "solve_cpu_time_s"),
        "ancf_spread": _spread(runs_a),
        "exudyn_spread": _spread(runs_e),
        "ancf_ms_per_it": 1e3 * ta / ia,
        "exudyn_ms_per_it": 1e3 * te / ie,
        "ratio_per_it": (te / ie) / (ta / ia),
        "ancf_us_per_el_it": 1e6 * ta / ia / elements,
        "exudyn_us_per_el_it": 1e6 * te / ie / elements,
        "ancf_its": ia,
        "exudyn_its": ie,
        "ancf_its_per_step": ia / a["n_steps"],
        "exudyn_its_per_step": ie / e["n_steps"],
        "ancf_steps": a["n_steps"],
        "exudyn_steps": e["n_steps"],
        "ancf_halvings": a["n_step_reductions"],
        "ancf_factorizations": a["n_factorizations"],
        "exudyn_jacobians": e["jacobian_evaluations"],
        "ancf_unknowns": a["n_unknowns"],
        "exudyn_unknowns": e["n_unknowns"],
        "ancf_setup_s": _med(runs_a, "setup_time_s"),
        "exudyn_setup_s": _med(runs_e, "setup_time_s"),
        "ancf_solve_mib": _max_growth(runs_a),
        "exudyn_solve_mib": _max_growth(runs_e),
        "linear_solver": a["linear_solver"],
        "linear_solver_reason": a["linear_solver_reason"],
        "factor_flops": a["factor_flops"],
        "factor_nnz": a["factor_nnz"],
        "supernodes": a["supernodes"],
        "kernels_ms": kernels,
        "deterministic": len({r["newton_iterations"] for r in runs_a}) == 1
        and len({r["newton_iterations"] for r in runs_e}) == 1,
    }


def print_tables(problem: Problem, rows: list[dict]) -> None:
    """The comparison's two tables and ancf's linear solver of every case."""
    label = problem.size_label
    print()
    print(
        f"{problem.kind}s: solver time, median of the repeats (wall clock). ratio = Exudyn / ancf (> 1: ancf is "
        "faster); cpu: the same of the process CPU times (less sensitive to a busy machine); per it: the wall-clock "
        "ratio per Newton iteration. its: every Newton iteration, failed (halved) step attempts included; it/st: "
        "per step; us/el/it: microseconds per element and Newton iteration"
    )
    print(
        f"{label:>10} {'elements':>8} {'method':<14} {'rep':>3} {'ancf [s]':>9} {'Exudyn [s]':>10} {'ratio':>6} "
        f"{'cpu':>6} | {'ancf ms/it':>10} {'Exu ms/it':>10} {'per it':>6} | {'ancf us/el/it':>13} "
        f"{'Exu us/el/it':>12} | {'ancf its':>8} {'Exu its':>7} {'ancf it/st':>10} {'Exu it/st':>9} "
        f"{'steps':>9} {'halv.':>5}"
    )
    for s in rows:
        print(
            f"{s['size']:>10} {s['elements']:>8} {s['method']:<14} {s['repeats']:>3} {s['ancf_s']:9.3f} "
            f"{s['exudyn_s']:10.3f} {s['ratio']:6.2f} {s['cpu_ratio']:6.2f} | {s['ancf_ms_per_it']:10.3f} "
            f"{s['exudyn_ms_per_it']:10.3f} {s['ratio_per_it']:6.2f} | {s['ancf_us_per_el_it']:13.3f} "
            f"{s['exudyn_us_per_el_it']:12.3f} | {s['ancf_its']:>8} {s['exudyn_its']:>7} "
            f"{s['ancf_its_per_step']:10.2f} {s['exudyn_its_per_step']:9.2f} "
            f"{s['ancf_steps']:>4}/{s['exudyn_steps']:<4} {s['ancf_halvings']:>5}"
        )
    print()
    print(
        "Spread (min-max of the repeats), CPU time, setup (not in the solver time), growth of the resident set "
        "during the solve (largest of the repeats), unknowns (Exudyn: ODE2 + algebraic), ancf factorizations, "
        "Exudyn Jacobians:"
    )
    print(
        f"{label:>10} {'method':<14} {'ancf min-max [s]':>17} {'Exudyn min-max [s]':>19} {'ancf cpu':>8} "
        f"{'Exu cpu':>8} | {'ancf setup':>10} {'Exu setup':>9} | {'ancf +MiB':>9} {'Exu +MiB':>8} | "
        f"{'ancf N':>7} {'Exu N':>7} | {'ancf fact.':>10} {'Exu jac.':>8}"
    )
    for s in rows:
        a0, a1 = s["ancf_spread"]
        e0, e1 = s["exudyn_spread"]
        print(
            f"{s['size']:>10} {s['method']:<14} {a0:8.3f}-{a1:<8.3f} {e0:9.3f}-{e1:<9.3f} {s['ancf_cpu_s']:8.3f} "
            f"{s['exudyn_cpu_s']:8.3f} | {s['ancf_setup_s']:9.3f}s {s['exudyn_setup_s']:8.3f}s | "
            f"{s['ancf_solve_mib']:9.1f} {s['exudyn_solve_mib']:8.1f} | {s['ancf_unknowns']:>7} "
            f"{s['exudyn_unknowns']:>7} | {s['ancf_factorizations']:>10} {s['exudyn_jacobians']:>8}"
        )
    if not all(s["deterministic"] for s in rows):
        print("note: the iteration counts differ between repeats in some cases (the last repeat's are shown)")
    print()
    print("ancf's linear solver (system.linear_solver(): .describe(); .reason):")
    for s in rows:
        print(f"  {s['size']:>6} {s['method']:<14} {s['linear_solver']}; {s['linear_solver_reason']}")


def print_halvings(label: str, r: dict) -> None:
    """ancf's step halvings of one run, grouped by instant and reason."""
    if not r["reductions"]:
        return
    count = {}
    for t, _, why in r["reductions"]:
        count[(round(t, 6), why)] = count.get((round(t, 6), why), 0) + 1
    shown = list(count.items())[:6]
    where = ", ".join(f"{t:g} s{f' (x{k})' if k > 1 else ''}: {why}" for (t, why), k in shown)
    if len(count) > len(shown):
        where += f", ... ({len(count) - len(shown)} more instants)"
    wasted = r["newton_iterations"] - r["newton_iterations_accepted"]
    print(f"ancf step halvings, {label}: {len(r['reductions'])} ({wasted} Newton iterations), at t = {where}")


def print_check(problem: Problem, size, method: str, c: dict, extra: str = "") -> None:
    if "values" not in c:
        print(f"{size:>10} {method:<14} FAIL ({c['why']})")
        return
    values = "  ".join(f"{k} {v:.2e}" for k, v in c["values"].items())
    print(f"{size:>10} {method:<14} {values}  {c['detail']}{extra}  {'PASS' if c['pass'] else 'FAIL'}")


# --- the comparison ------------------------------------------------------------------------------
def comparison(problem: Problem, sizes, methods, repeats, memory: bool) -> tuple[bool, dict]:
    """Both codes on every size and method, alternating; tables, agreement checks, memory."""
    print()
    print("=" * 100)
    print(f"ancf vs Exudyn, {problem.title}; generalized-alpha rho_inf = {RHO_INF}")
    print("Differences between the two models on this problem (besides those above):")
    for d in problem.differences():
        print(f"  - {d}")
    rows, checks, raw, all_ok = [], [], {}, True
    for size in sizes:
        R = repeats or problem.repeats.get(size, 2)
        runs = {m: {"ancf": [], "exudyn": []} for m in methods}
        for rep in range(R):
            for m in methods:
                order = ("ancf", "exudyn") if rep % 2 == 0 else ("exudyn", "ancf")
                for code in order:
                    if code == "ancf":
                        r = run_ancf(problem, m, size, kernels=rep == 0)
                    else:
                        r = run_exu(problem, m, size)
                    runs[m][code].append(r)
                    status = "" if r["ok"] else f"  FAILED at t = {r.get('t_reached')} {r.get('message', '')}"
                    print(
                        f"  {problem.kind} {size:>5} {m:<14} repeat {rep + 1}/{R} {code:<6} "
                        f"{r['solve_wall_time_s']:8.3f} s, {r['newton_iterations']} iterations{status}",
                        flush=True,
                    )
        for m in methods:
            a, e = runs[m]["ancf"], runs[m]["exudyn"]
            raw[f"{size}/{m}"] = {"ancf": a[-1], "exudyn": e[-1]}
            if not all(r["ok"] for r in a + e):
                checks.append((size, m, {"pass": False, "why": "a run failed"}))
                continue
            rows.append(summarize(problem, size, m, a, e))
            same = problem.consistent_start
            checks.append((size, m, problem.compare(a[-1]["results"], e[-1]["results"], same_start=same)))
    print_tables(problem, rows)
    for key, r in raw.items():
        print_halvings(f"{problem.kind} {key}", r["ancf"])

    start = "its consistent start" if problem.consistent_start else "a0 = 0"
    print()
    print(f"Agreement check (Exudyn from {start}, ancf from its consistent start): "
          f"{problem.tolerances(problem.consistent_start)}")  # fmt: skip
    for size, m, c in checks:
        print_check(problem, size, m, c)
        all_ok &= c["pass"]

    other = []
    n0 = min(sizes)
    if n0 <= problem.other_start_max:
        other_start = not problem.consistent_start
        name = "computeInitialAccelerations=True" if other_start else "a0 = 0"
        print()
        print(
            f"Exudyn's other start, {problem.kind} {n0}: Exudyn with {name} against ancf: "
            f"{problem.tolerances(other_start)}. At the end: Exudyn's iterations and time from this start, "
            "and how far a0 = 0 alone moves Exudyn's positions."
        )
        for m in methods:
            eo = run_exu(problem, m, n0, consistent_start=other_start)
            a, e = raw[f"{n0}/{m}"]["ancf"], raw[f"{n0}/{m}"]["exudyn"]
            if not (eo["ok"] and a["ok"] and e["ok"]):
                c, shift = {"pass": False, "why": f"a run failed (Exudyn reached t = {eo['t_reached']})"}, math.nan
            else:
                c = problem.compare(a["results"], eo["results"], same_start=other_start)
                shift = problem.distance(eo["results"], e["results"])
            extra = (
                f"; Exudyn {eo['newton_iterations']} iterations (timed start: {e['newton_iterations']}), "
                f"{eo['solve_wall_time_s']:.3f} s; the two starts differ by {shift:.2e} m"
            )
            print_check(problem, n0, m, c, extra)
            other.append({"method": m, "check": c, "start_shift_m": shift, "exudyn": eo})
            all_ok &= c["pass"]

    mem = print_memory(problem, max(sizes), methods) if memory else {}
    return all_ok, {"rows": rows, "checks": checks, "raw": raw, "other_start": other, "memory": mem}


# --- growth of ancf's cost with the size -----------------------------------------------------------
def slope(x, y) -> float:
    """Least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def growth(problem: Problem, rows: list[dict]) -> dict:
    """Fitted exponents of ancf's costs against its number of unknowns N, per method.

    The time per Newton iteration is assembly (element forces, tangents and inertia, linear in the
    elements), the factorization and the solve. Nested dissection on a planar mesh graph costs
    about N^1.5 flops per factorization and N log N entries in L (the solve); a band of fixed width
    (the chains) is linear. So for the frames the exponent lies between 1 (assembly dominates) and
    1.5 (the factorization dominates). The parts, timed alone (kernel_times), and the factorization's
    share of the solver time (factorizations x its time / solver time) say which it is.
    """
    out = {}
    for m in sorted({r["method"] for r in rows}, key=METHODS.index):
        rs = sorted((r for r in rows if r["method"] == m), key=lambda r: r["ancf_unknowns"])
        if len(rs) < 2:
            continue
        N = np.array([r["ancf_unknowns"] for r in rs], dtype=float)
        k = [r["kernels_ms"] if r["kernels_ms"] and "error" not in r["kernels_ms"] else None for r in rs]
        series = {
            "ms per Newton iteration (measured)": [r["ancf_ms_per_it"] for r in rs],
            "us per element and iteration": [r["ancf_us_per_el_it"] for r in rs],
        }
        if all(k):
            series["evaluate (R + matrix) [ms]"] = [x["evaluate"] for x in k]
            series["factor [ms]"] = [x["factor"] for x in k]
            series["solve [ms]"] = [x["solve"] for x in k]
            series["factor share of solver time [%]"] = [
                100 * r["ancf_factorizations"] * x["factor"] / (1e3 * r["ancf_s"]) for r, x in zip(rs, k)
            ]
            series["linear solver choice [ms]"] = [x["choice"] for x in k]
        series["factorization flops"] = [r["factor_flops"] for r in rs]
        series["entries of L"] = [r["factor_nnz"] for r in rs]
        if all(r["supernodes"] for r in rs):
            series["supernodes"] = [r["supernodes"] for r in rs]
        no_fit = ("us per element and iteration", "factor share of solver time [%]", "linear solver choice [ms]")
        print()
        print(f"{problem.kind}s, {m}: ancf's costs against its unknowns N (exponent: log-log least-squares slope)")
        head = " ".join(f"{int(n):>10}" for n in N)
        print(f"  {'N':<36} {head} | {'exponent':>8} | between successive sizes")
        fit = {"N": N.tolist()}
        for name, ys in series.items():
            y = np.array(ys, dtype=float)
            cells = " ".join(f"{v:>10.4g}" for v in y)
            if name in no_fit or np.any(y <= 0):
                print(f"  {name:<36} {cells} |")
                fit[name] = {"values": y.tolist()}
                continue
            e = slope(N, y)
            local = [slope(N[i : i + 2], y[i : i + 2]) for i in range(len(N) - 1)]
            print(f"  {name:<36} {cells} | {e:8.2f} | {' '.join(f'{v:.2f}' for v in local)}")
            fit[name] = {"values": y.tolist(), "exponent": e, "successive": local}
        out[m] = fit
    return out


def print_growth(results: dict) -> dict:
    print()
    print("=" * 100)
    print("How ancf's time per Newton iteration grows with the number of unknowns N")
    print(
        "  Assembly (element forces, tangents, inertia) is linear in N. The factorization: on the chains a band of "
        "fixed width, linear; on the frames nested dissection of a planar mesh graph, about N^1.5 flops and "
        "N log N entries in L. So the frames' exponent of the time per iteration lies between 1 (assembly "
        "dominates) and 1.5 (the factorization dominates). evaluate, factor, solve: the parts timed alone at the "
        "state of t_end (ms per call); factor share: factorizations x factor time / solver time; choice: ordering "
        "and symbolic analysis, once per solve (in the solver time)."
    )
    fits = {}
    for kind in ("frame", "chain"):
        if kind in results:
            fits[kind] = growth(PROBLEMS[kind], results[kind]["rows"])
    return fits


# --- ancf alone: scaling and profile ---------------------------------------------------------------
def scaling(problem: Problem, sizes, methods, repeats, t_end, memory: bool) -> dict:
    """ancf alone on larger sizes, a short time span: cost per element and iteration, memory."""
    print()
    print(f"ancf scaling, {problem.title}; here {t_end} s, Newton {ANCF_NEWTON}; median of {repeats or 3} repeats")
    rows = []
    for size in sizes:
        for m in methods:
            runs = [run_ancf(problem, m, size, t_end=t_end) for _ in range(repeats or 3)]
            r = runs[-1]
            t = _med(runs, "solve_wall_time_s")
            row = {
                "size": size,
                "method": m,
                "elements": r["n_elements"],
                "unknowns": r["n_unknowns"],
                "setup_s": _med(runs, "setup_time_s"),
                "solve_s": t,
                "steps": r["n_steps"],
                "its": r["newton_iterations"],
                "its_accepted": r["newton_iterations_accepted"],
                "halvings": r["n_step_reductions"],
                "ms_per_it": 1e3 * t / r["newton_iterations"],
                "us_per_el_it": 1e6 * t / r["newton_iterations"] / r["n_elements"],
                "solver": r["linear_solver"],
                "solve_mib": _max_growth(runs),
                "last_run": r,
            }
            if memory and size == max(sizes):
                mm = peak_memory("ancf", problem, m, size, t_end)
                row["peak_mib"] = mm.get("peak")
                row["setup_peak_mib"] = mm.get("setup_peak")
            rows.append(row)
            print(f"  {problem.kind} {size:>6} {m:<14} {t:8.3f} s, {r['newton_iterations']} iterations", flush=True)
    print()
    print(
        f"{problem.size_label:>10} {'elements':>8} {'unknowns':>8} {'method':<14} {'setup [s]':>9} "
        f"{'solve [s]':>9} {'steps':>5} {'its':>5} {'(acc.)':>6} {'halv.':>5} {'ms/it':>8} {'us/el/it':>8} "
        f"{'solve +MiB':>10} {'peak RSS':>9}  linear solver"
    )
    for r in rows:
        peak = f"{r['peak_mib']:.0f} MiB" if r.get("peak_mib") else "-"
        print(
            f"{r['size']:>10} {r['elements']:>8} {r['unknowns']:>8} {r['method']:<14} {r['setup_s']:9.3f} "
            f"{r['solve_s']:9.3f} {r['steps']:>5} {r['its']:>5} {r['its_accepted']:>6} {r['halvings']:>5} "
            f"{r['ms_per_it']:8.3f} {r['us_per_el_it']:8.3f} {r['solve_mib']:10.1f} {peak:>9}  {r['solver']}"
        )
    for r in rows:
        print_halvings(f"{problem.kind} {r['size']}/{r['method']}", r["last_run"])
    print(
        "its: every Newton iteration (acc.: of the accepted steps); us/el/it: solve time per element and Newton "
        "iteration; solve +MiB: growth of the resident set during the solve; peak RSS: of a fresh process "
        "running the largest case (import, build and solve)"
    )
    return {"rows": rows}


def _func_name(key) -> str:
    filename, _, name = key
    return f"{Path(filename).name}:{name}"


def profile(problem: Problem, sizes, methods) -> dict:
    """Per size and method: one cProfile'd run (Python-level split) and the compiled parts timed alone."""
    out = {}
    print()
    print(f"Where ancf's solve_dynamic spends its time, {problem.kind}s. cProfile, one run each, % of the total:")
    print("  Newton: every step (_Stepper.steps: compiled stretches of steps between output instants, or one step")
    print("  from Python, each with predictor, Newton and energy check); energy: energies of the outputs;")
    print(
        "  start: the linear solver's choice, consistent initial accelerations and work arrays; driver: the "
        "time-step loop in Python."
    )
    cats = ["Newton", "energy", "start", "driver"]
    print(
        f"{problem.size_label:>10} {'method':<14} {'plain [s]':>9} {'profiled':>9} " + " ".join(f"{c:>8}" for c in cats)
    )
    states = {}
    for size in sizes:
        for m in methods:
            plain = run_ancf(problem, m, size)
            system, _ = ancf_system(problem, m, size)
            pr = cProfile.Profile()
            pr.enable()
            traj = solve_ancf(problem, system, problem.t_end)
            pr.disable()
            states[(size, m)] = (system, traj, plain)
            by_name = {}
            for key, val in pstats.Stats(pr).stats.items():  # {func: (cc, nc, tottime, cumtime, callers)}
                by_name.setdefault(_func_name(key), []).append(val)

            def cum(name, by_name=by_name):
                return sum(v[3] for v in by_name.get(name, []))

            total = cum("generalized_alpha.py:solve_dynamic")
            parts = {
                "Newton": cum("generalized_alpha.py:steps"),  # (_Stepper.step calls it)
                "energy": cum("generalized_alpha.py:record"),  # (with the energies it calls)
                "start": cum("generalized_alpha.py:initial_state") + cum("generalized_alpha.py:__init__"),
            }
            parts["driver"] = total - sum(parts.values())
            out[f"{size}/{m}"] = {"plain_s": plain["solve_wall_time_s"], "profiled_s": total, **parts}
            print(
                f"{size:>10} {m:<14} {plain['solve_wall_time_s']:9.3f} {total:9.3f} "
                + " ".join(f"{100 * parts[c] / total:7.1f}%" for c in cats),
                flush=True,
            )
    print()
    print(f"One Newton iteration, its parts timed alone at the state of t = {problem.t_end} s (ms per call):")
    print("  evaluate: residual and Newton's matrix, compiled, straight into the solver's storage; R only: the")
    print("  residual alone; factor and solve: the linear solver; sum: evaluate + factor + solve; measured:")
    print("  solve_dynamic's time / Newton iterations (not every iteration factors; it includes the predictor,")
    print("  the energies of every step and the driver); choice: the linear solver's choice, once per solve.")
    print(
        f"{problem.size_label:>10} {'method':<14} {'evaluate':>9} {'R only':>8} {'factor':>8} {'solve':>8} "
        f"{'sum':>8} {'measured':>9} {'evaluate':>9} {'factor':>7} {'solve':>6} {'choice':>8}  linear solver"
    )
    for (size, m), (system, traj, plain) in states.items():
        k = kernel_times(problem, m, size, system, traj, problem.t_end)
        out[f"{size}/{m}"]["kernels_ms"] = k
        if "error" in k:
            print(f"{size:>10} {m:<14} unavailable: {k['error']}")
            continue
        total = k["evaluate"] + k["factor"] + k["solve"]
        per_it = 1e3 * plain["solve_wall_time_s"] / plain["newton_iterations"]
        out[f"{size}/{m}"]["measured_ms_per_it"] = per_it
        print(
            f"{size:>10} {m:<14} {k['evaluate']:9.4f} {k['evaluate R only']:8.4f} {k['factor']:8.4f} "
            f"{k['solve']:8.4f} {total:8.4f} {per_it:9.4f} {100 * k['evaluate'] / total:8.1f}% "
            f"{100 * k['factor'] / total:6.1f}% {100 * k['solve'] / total:5.1f}% {k['choice']:8.2f}  "
            f"{plain['linear_solver']}{' (LU fallback)' if k['fallback'] else ''}"
        )
    return out


# --- the command line --------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--chains", action=argparse.BooleanOptionalAction, default=True, help="run the chains")
    ap.add_argument("--frames", action=argparse.BooleanOptionalAction, default=True, help="run the frames")
    ap.add_argument("--sizes", type=int, nargs="+", help=f"chains: elements per member (default {list(CHAIN.sizes)})")
    ap.add_argument(
        "--bays", type=int, nargs="+", help=f"frames: bays k of the k x k frames (default {list(FRAME.sizes)})"
    )
    ap.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    ap.add_argument(
        "--repeats", type=int, help=f"repeats of every case (default chains {CHAIN.repeats}, frames {FRAME.repeats})"
    )
    ap.add_argument(
        "--quick",
        action="store_true",
        help=f"small sizes only: chains {list(CHAIN.quick_sizes)}, bays {list(FRAME.quick_sizes)}",
    )
    ap.add_argument("--no-memory", action="store_true", help="skip the peak-memory runs in fresh processes")
    ap.add_argument(
        "--scaling",
        action="store_true",
        help=f"ancf alone: chains {list(CHAIN.scaling_sizes)} per member for "
        f"{CHAIN.scaling_t_end} s, frames {list(FRAME.scaling_sizes)} bays",
    )
    ap.add_argument("--t-end", type=float, help="time span of the --scaling runs (default: see --scaling)")
    ap.add_argument("--profile", action="store_true", help="where ancf's time goes (cProfile), one run per size")
    ap.add_argument("--json", type=Path, help="also write the results to this JSON file")
    ap.add_argument("--ancf-xtol", type=float, help=f"ancf's Newton xtol (default {ANCF_NEWTON['xtol']})")
    ap.add_argument("--child", nargs=5, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        code, kind, method, size, t_end = a.child
        child(code, kind, method, int(size), float(t_end))
        return 0
    if a.ancf_xtol:
        ANCF_NEWTON["xtol"] = a.ancf_xtol
    import_exudyn()  # choose Exudyn's fast module before anything imports it
    if not import_exudyn().config.Version().startswith(EXUDYN_VERSION):
        print(f"warning: Exudyn {import_exudyn().config.Version()} is not the {EXUDYN_VERSION} this was set up for")
    chosen = {CHAIN: a.sizes, FRAME: a.bays}
    problems = [p for p, on in ((CHAIN, a.chains), (FRAME, a.frames)) if on]

    def sizes(p):
        if a.scaling:
            return chosen[p] or p.scaling_sizes
        return chosen[p] or (p.quick_sizes if a.quick else p.sizes)

    info = machine()
    mode = "ancf alone, scaling" if a.scaling else "ancf alone, profile" if a.profile else "ancf vs Exudyn"
    print(f"{mode}: " + "; ".join(f"{p.kind}s {sizes(p)} ({p.size_label})" for p in problems))
    for k, v in info.items():
        print(f"  {k}: {v}")
    print(f"ancf Newton {ANCF_NEWTON}; Exudyn Newton {EXUDYN_NEWTON}")
    if not (a.scaling or a.profile):
        print("Differences between the two codes' runs, on both problems:")
        for d in differences():
            print(f"  - {d}")
        print(
            "Timed: ancf solve_dynamic on a fresh System, after a warm-up run that compiles Numba; Exudyn "
            "SolveDynamic. Model building is setup, not timed. Alternating order, one process.",
            flush=True,
        )
    t0 = time.perf_counter()
    warm_up(problems)
    print(f"warm-up (Numba compile or cache load, Exudyn import): {time.perf_counter() - t0:.1f} s", flush=True)

    ok, result = True, {"machine": info}
    for p in problems:
        if a.scaling:
            result[p.kind] = scaling(p, sizes(p), a.methods, a.repeats, a.t_end or p.scaling_t_end, not a.no_memory)
        elif a.profile:
            result[p.kind] = profile(p, sizes(p), a.methods)
        else:
            good, result[p.kind] = comparison(p, sizes(p), a.methods, a.repeats, not a.no_memory)
            ok &= good
    if not (a.scaling or a.profile):
        result["growth"] = print_growth(result)
        print()
        print("CHECK: " + ("PASS" if ok else "FAIL") + " (both codes did the same work to the stated tolerances)")
    result["load_average_end"] = load_average()
    result["ok"] = ok
    print(f"load average at the start {info['load_average']}, at the end {result['load_average_end']}")
    if a.json:
        a.json.write_text(json.dumps(result, indent=1, default=str))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
