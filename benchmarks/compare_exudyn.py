"""Side-by-side benchmark of ancf against Exudyn 1.13.6 on the stepped straight beam.

The problem (PHYSICS.md section 3): H2 = 0.004 m, falling under gravity, pinned at A, 2.5 s at
h = 0.01 s, generalized-alpha with rho_inf = 0.8, both joint methods, 32, 512 and 2048 elements per
member. Both codes run in this one process, alternating, several repeats; the time is the solver's
only (ancf: ``solve_dynamic`` after a warm-up run that compiles Numba; Exudyn: ``SolveDynamic``),
medians are printed. The results of both codes are checked against each other so that the
comparison is of the same work. See benchmarks/README.md and docs/performance.md.

    python benchmarks/compare_exudyn.py              # the full comparison (about 10 minutes)
    python benchmarks/compare_exudyn.py --quick      # 32 elements per member only
    python benchmarks/compare_exudyn.py --scaling    # ancf alone at 8192 and 32768 per member, 0.1 s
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

from exudyn_stepped_beam import EXUDYN_VERSION, import_exudyn, run_exudyn  # noqa: E402

# ancf and Exudyn are imported where they are used, so that a memory-measuring child process
# (--child) loads only the code it measures

H2 = 0.004
T_END = 2.5
STEP = 0.01
RHO_INF = 0.8
T_STRAIN = 0.6
METHODS = ("transformation", "constraint")
SIZES = (32, 512, 2048)
REPEATS = {32: 5, 512: 3, 2048: 2}
SCALING_SIZES = (2048, 8192, 32768)
SCALING_T_END = 0.1
# Newton settings: both test the increment at 1e-10 (see differences() and benchmarks/README.md)
ANCF_NEWTON = dict(rtol=1e-8, xtol=1e-10)
EXUDYN_NEWTON = dict(newton_residual_mode=1, newton_per_coordinate=True, newton_rel_tol=1e-10, newton_abs_tol=1e-10)

# --- agreement check -----------------------------------------------------------------------------
# Exudyn starts from a0 = 0 (its consistent start diverges from 512 elements per member), ancf from
# consistent accelerations. That alone moves the tip at 2.5 s by about 2.8e-3 m and the joint
# strains at 0.6 s by about 0.3 %, on every mesh (measured, and measured again by this script at
# the smallest size). The tolerances are about twice that: a wrong model (a different quadrature
# rule changes the strain ratio by a factor 2 to 4 on coarse meshes, a wrong joint its ratio by
# a factor 2) or a wrong integrator is far outside them.
TIP_TOL = 5e-3  # m, |tip_ancf - tip_exudyn| at 2.5 s
STRAIN_TOL = 0.01  # relative, each joint strain at 0.6 s and their ratio
# With the same (consistent) start, checked at the smallest size where Exudyn's consistent start
# converges: the two codes solve the same discrete equations, up to the strain measure (eps^2/2,
# 4e-6 relative) and the Newton tolerances; measured 2e-8 m and 1e-5.
TIP_TOL_SAME_START = 1e-6
STRAIN_TOL_SAME_START = 1e-4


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

    exu = import_exudyn()
    return {
        "date": time.strftime("%Y-%m-%d %H:%M %Z"),
        "ancf_commit": rev,
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "memory": mem,
        "load_average": " ".join(f"{x:.2f}" for x in os.getloadavg()),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "ancf": ancf.__version__,
        "exudyn": exu.config.Version(),
    }


def differences() -> list[str]:
    """Every way the two runs differ (printed with the results)."""
    return [
        "initial accelerations: ancf consistent (solves [[M, C_q^T], [C_q, 0]] [a0, lam0] = [F, 0]); "
        "Exudyn a0 = 0 (computeInitialAccelerations=False, resetAccelerations=True), because its consistent "
        "start diverges in the first step from 512 elements per member at h = 0.01 s",
        "Newton: ancf stops when its estimate of the error left after an increment, theta/(1 - theta) max|dq| "
        "with theta = max|dq_k|/max|dq_k-1|, is <= 1e-10 (1 + 1.8 m) (Hairer-Wanner; else at an evaluation with "
        "max|dq| <= that, |C| <= 1e-10 and ||R||/max(|F_ext|, |M a|) <= 1e-8 or at its round-off floor); Exudyn "
        "residualMode=1 with weightTolerancePerCoordinate: rms(dq_ODE2) <= 1e-10 or ||dq_ODE2|| <= 1e-10 ||dq_1|| "
        "(the increment itself). Both test Newton increments at 1e-10 per coordinate; "
        "a tighter Exudyn test stalls at its round-off floor at 2048 elements per member (the unweighted 2-norm "
        "at 1e-10 fails at t = 0.39 s), and Exudyn's default residualMode=0 tests the unscaled residual, whose "
        "round-off floor grows with the mesh",
        "predictor: ancf constant acceleration (Newton restarts from q1 = q when that is far off); "
        "Exudyn its own generalized-alpha predictor",
        "integration rule: the same; ancf 'lobatto' = Exudyn useReducedOrderIntegration=2 "
        "(axial 3-point Lobatto, bending 2-point Gauss)",
        "strain measure in the element: ancf Green-Lagrange (|r'|^2 - 1)/2, Exudyn |r'| - 1 (differ by eps^2/2, "
        "~3e-11 here); both use the curvature (r' x r'')/|r'|^2. The compared joint strains are Green-Lagrange "
        "strains of the node slopes at B in both codes",
        "slope constraint (method C): ancf r'_L x r'_R = 0, Exudyn JointGeneric (r'_L x r'_R)/(|r'_L||r'_R|) = 0",
        "linear solver: ancf banded LDL^T (LU if it meets a tiny pivot), compiled, for these chains; "
        "Exudyn EigenSparse (reuseAnalyzedPattern=True), one thread; Exudyn's fast module "
        "(exudynCPPfast, no range checks)",
        "energy check: ancf evaluates the energy after every step (it halves steps that create energy); "
        "Exudyn evaluates 5 sensors every step",
    ]


# --- one run of each code ------------------------------------------------------------------------
def ancf_system(method: str, n: int):
    import ancf
    from ancf.studies.benchmarks import stepped_beam

    t0 = time.perf_counter()
    system = ancf.System(stepped_beam(method, H2, n), "lobatto")
    return system, time.perf_counter() - t0


def linear_solver_name(system) -> str:
    """Which factorization ancf chooses for this system (an internal detail, for the printout)."""
    try:
        from ancf.solvers.linear import choose_solver

        s = choose_solver(system)
        if hasattr(s, "bandwidth"):  # the compiled Newton loop factors it by LDL^T or LU (--profile says which)
            return f"banded, band {s.bandwidth}"
        return s.name
    except Exception:  # the internals may change; this is only a label
        return "?"


def solve_ancf(system, t_end: float, output_times):
    """ancf's solve of the benchmark: generalized-alpha at STEP with the benchmark's Newton settings."""
    import ancf

    integrator = ancf.GeneralizedAlpha(rho_inf=RHO_INF)
    return ancf.solve_dynamic(system, t_end, STEP, integrator, ancf.Newton(**ANCF_NEWTON), output_times=output_times)


def run_ancf(
    method: str, n: int, t_end: float = T_END, output_times=(T_STRAIN,), system=None, label_solver=False
) -> dict:

    setup = 0.0
    if system is None:
        system, setup = ancf_system(method, n)
    outs = sorted({*output_times, t_end})
    rss0 = reset_peak()
    c0, t0 = time.process_time(), time.perf_counter()
    traj = solve_ancf(system, t_end, outs)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    growth = peak_mib() - rss0 if rss0 is not None else None
    outputs = {}
    for t in output_times:
        left, right = traj.joint_sides(traj.index(t))
        outputs[float(t)] = {
            "strain_left": left.strain,
            "strain_right": right.strain,
            "force_strain_left": left.force_strain,
            "force_strain_right": right.force_strain,
        }
    tip = system.cmap.expand(traj.q[traj.index(t_end)])[-1, :2]
    return {
        "ok": bool(traj.completed),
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
        "tip_end": [float(tip[0]), float(tip[1])],
        "outputs": outputs,
        "n_unknowns": system.N,
        "n_elements": system.mesh.n_elements,
        "linear_solver": linear_solver_name(system) if label_solver else None,
    }


def run_exu(method: str, n: int, t_end: float = T_END, consistent_start: bool = False, before_solve=None) -> dict:
    rss0 = []

    def before():
        if before_solve is not None:
            before_solve()
        rss0.append(reset_peak())

    r = run_exudyn(
        n,
        H2=H2,
        method=method,
        t_end=t_end,
        h=STEP,
        rho_inf=RHO_INF,
        output_times=(T_STRAIN,) if T_STRAIN <= t_end else (),
        reduced_integration=2,
        compute_initial_accelerations=consistent_start,
        before_solve=before,
        **EXUDYN_NEWTON,
    )
    r["solve_peak_growth_mib"] = peak_mib() - rss0[0] if rss0 and rss0[0] is not None else None
    return r


def warm_up() -> None:
    """Compile ancf's Numba kernels (or load them from the cache) and load Exudyn's module."""
    for m in METHODS:
        run_ancf(m, 4, t_end=0.05, output_times=())
        run_exu(m, 4, t_end=0.05)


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


def child(code: str, method: str, n: int, t_end: float) -> None:
    """Run one case in this (fresh) process and print its peak resident set size as JSON."""
    marks = {}
    if code == "ancf":
        run_ancf(method, 4, t_end=0.05, output_times=())  # load the compiled kernels
        system, _ = ancf_system(method, n)
        marks["setup_peak"] = peak_mib()
        r = run_ancf(method, n, t_end=t_end, output_times=(), system=system)
    else:
        import_exudyn()
        r = run_exu(method, n, t_end=t_end, before_solve=lambda: marks.__setitem__("setup_peak", peak_mib()))
    marks["solve_peak"] = peak_mib()  # the peak was reset at the start of the solve
    marks["solve_growth"] = r["solve_peak_growth_mib"]
    marks["peak"] = max(marks["setup_peak"], marks["solve_peak"])
    marks["ok"] = r["ok"]
    print(json.dumps(marks))


def peak_memory(code: str, method: str, n: int, t_end: float) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", code, method, str(n), str(t_end)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    for line in reversed(out.stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    return {"error": (out.stderr or out.stdout)[-500:]}


# --- checks and tables ---------------------------------------------------------------------------
def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def compare_results(a: dict, e: dict, tip_tol: float, strain_tol: float) -> dict:
    """Tip distance, relative strain and strain-ratio differences, and whether all are within tolerance."""
    if not (a["ok"] and e["ok"]) or e["outputs"].get(T_STRAIN) is None:
        return {"pass": False, "why": "a run failed" if not e["ok"] else "Exudyn missed the 0.6 s output"}
    oa, oe = a["outputs"][T_STRAIN], e["outputs"][T_STRAIN]
    tip = math.dist(a["tip_end"], e["tip_end"])
    dl = _rel(oa["strain_left"], oe["strain_left"])
    dr = _rel(oa["strain_right"], oe["strain_right"])
    dratio = _rel(oa["strain_right"] / oa["strain_left"], oe["strain_right"] / oe["strain_left"])
    ok = tip <= tip_tol and max(dl, dr, dratio) <= strain_tol
    return {"pass": ok, "tip": tip, "strain_left": dl, "strain_right": dr, "ratio": dratio}


def _med(runs, key):
    return statistics.median(r[key] for r in runs)


def _max_growth(runs) -> float:
    g = [r["solve_peak_growth_mib"] for r in runs if r.get("solve_peak_growth_mib") is not None]
    return max(g) if g else float("nan")


def summarize(runs_a: list[dict], runs_e: list[dict]) -> dict:
    ta, te = _med(runs_a, "solve_wall_time_s"), _med(runs_e, "solve_wall_time_s")
    a, e = runs_a[-1], runs_e[-1]
    ia, ie = a["newton_iterations"], e["newton_iterations"] or 0
    return {
        "ancf_s": ta,
        "exudyn_s": te,
        "ratio": te / ta,
        "ancf_cpu_s": _med(runs_a, "solve_cpu_time_s"),
        "exudyn_cpu_s": _med(runs_e, "solve_cpu_time_s"),
        "ancf_ms_per_it": 1e3 * ta / ia,
        "exudyn_ms_per_it": 1e3 * te / max(ie, 1),
        "ancf_its": ia,
        "exudyn_its": ie,
        "ancf_its_per_step": ia / a["n_steps"],
        "exudyn_its_per_step": ie / max(e["n_steps"] or 1, 1),
        "ancf_steps": a["n_steps"],
        "exudyn_steps": e["n_steps"],
        "ancf_halvings": a["n_step_reductions"],
        "ancf_setup_s": _med(runs_a, "setup_time_s"),
        "exudyn_setup_s": _med(runs_e, "setup_time_s"),
        "repeats": len(runs_a),
        "ancf_spread": (min(r["solve_wall_time_s"] for r in runs_a), max(r["solve_wall_time_s"] for r in runs_a)),
        "exudyn_spread": (min(r["solve_wall_time_s"] for r in runs_e), max(r["solve_wall_time_s"] for r in runs_e)),
        "ancf_solve_mib": _max_growth(runs_a),
        "exudyn_solve_mib": _max_growth(runs_e),
        "deterministic": len({r["newton_iterations"] for r in runs_a}) == 1
        and len({r["newton_iterations"] for r in runs_e}) == 1,
    }


def print_table(rows: list[tuple[int, str, dict]]) -> None:
    print()
    print(
        "Solver time, median of the repeats (wall clock). ratio = Exudyn / ancf (> 1: ancf is faster). its: every "
        "Newton iteration, failed (halved) step attempts included; it/st: its per accepted step; steps: ancf/Exudyn"
    )
    print(
        f"{'el./member':>10} {'total':>6} {'method':<14} {'rep':>3} {'ancf [s]':>9} {'Exudyn [s]':>10} "
        f"{'ratio':>6} | {'ancf ms/it':>10} {'Exu ms/it':>9} {'ratio':>6} | {'ancf it/st':>10} "
        f"{'Exu it/st':>9} {'ancf its':>8} {'Exu its':>7} {'steps':>9} {'halv.':>5}"
    )
    for n, m, s in rows:
        print(
            f"{n:>10} {2 * n:>6} {m:<14} {s['repeats']:>3} {s['ancf_s']:9.3f} {s['exudyn_s']:10.3f} "
            f"{s['ratio']:6.2f} | {s['ancf_ms_per_it']:10.3f} {s['exudyn_ms_per_it']:9.3f} "
            f"{s['exudyn_ms_per_it'] / s['ancf_ms_per_it']:6.2f} | {s['ancf_its_per_step']:10.2f} "
            f"{s['exudyn_its_per_step']:9.2f} {s['ancf_its']:>8} {s['exudyn_its']:>7} "
            f"{s['ancf_steps']:>4}/{s['exudyn_steps']:<4} {s['ancf_halvings']:>5}"
        )
    print()
    print(
        "Spread (min-max of the repeats), CPU time, cost per element and Newton iteration, setup (not in the "
        "solver time), growth of the resident set during the solve (largest of the repeats):"
    )
    print(
        f"{'el./member':>10} {'method':<14} {'ancf min-max [s]':>17} {'Exudyn min-max [s]':>19} "
        f"{'ancf cpu':>8} {'Exu cpu':>8} | {'ancf us/el/it':>13} {'Exu us/el/it':>12} | "
        f"{'ancf setup':>10} {'Exu setup':>9} | {'ancf +MiB':>9} {'Exu +MiB':>8}"
    )
    for n, m, s in rows:
        a0, a1 = s["ancf_spread"]
        e0, e1 = s["exudyn_spread"]
        print(
            f"{n:>10} {m:<14} {a0:8.3f}-{a1:<8.3f} {e0:9.3f}-{e1:<9.3f} {s['ancf_cpu_s']:8.3f} "
            f"{s['exudyn_cpu_s']:8.3f} | {1e3 * s['ancf_ms_per_it'] / (2 * n):13.3f} "
            f"{1e3 * s['exudyn_ms_per_it'] / (2 * n):12.3f} | {s['ancf_setup_s']:9.3f}s {s['exudyn_setup_s']:8.3f}s | "
            f"{s['ancf_solve_mib']:9.1f} {s['exudyn_solve_mib']:8.1f}"
        )


# --- the comparison ------------------------------------------------------------------------------
def comparison(sizes, methods, repeats, memory: bool) -> tuple[bool, dict]:
    info = machine()
    print(
        "ancf vs Exudyn: stepped straight beam, H2 = 0.004 m, pinned at A, falling, "
        f"{T_END} s at h = {STEP} s, generalized-alpha rho_inf = {RHO_INF}"
    )
    for k, v in info.items():
        print(f"  {k}: {v}")
    print("Differences between the two runs:")
    for d in differences():
        print(f"  - {d}")
    print(f"ancf Newton {ANCF_NEWTON}; Exudyn Newton {EXUDYN_NEWTON}")
    print(
        "Timed: ancf solve_dynamic after a warm-up run that compiles Numba; Exudyn SolveDynamic. "
        "Model building is setup, not timed. Alternating order, one process.",
        flush=True,
    )
    t0 = time.perf_counter()
    warm_up()
    print(f"warm-up (Numba compile or cache load, Exudyn import): {time.perf_counter() - t0:.1f} s", flush=True)

    rows, checks, all_ok = [], [], True
    raw = {}
    for n in sizes:
        R = repeats or REPEATS.get(n, 2)
        runs = {m: {"ancf": [], "exudyn": []} for m in methods}
        for rep in range(R):
            for m in methods:
                order = ("ancf", "exudyn") if rep % 2 == 0 else ("exudyn", "ancf")
                for code in order:
                    r = run_ancf(m, n) if code == "ancf" else run_exu(m, n)
                    runs[m][code].append(r)
                    status = "" if r["ok"] else f"  FAILED at t = {r.get('t_reached')}"
                    print(
                        f"  {n:>5}/member {m:<14} repeat {rep + 1}/{R} {code:<6} "
                        f"{r['solve_wall_time_s']:8.3f} s, {r['newton_iterations']} iterations{status}",
                        flush=True,
                    )
        for m in methods:
            a, e = runs[m]["ancf"], runs[m]["exudyn"]
            raw[f"{n}/{m}"] = {"ancf": a[-1], "exudyn": e[-1]}
            if not (a[-1]["ok"] and e[-1]["ok"]):
                all_ok = False
                checks.append((n, m, {"pass": False, "why": "a run failed"}))
                continue
            rows.append((n, m, summarize(a, e)))
            checks.append((n, m, compare_results(a[-1], e[-1], TIP_TOL, STRAIN_TOL)))
    print_table(rows)
    for key, r in raw.items():
        red = r["ancf"]["reductions"]
        if red:
            count = {}
            for t, _, why in red:
                count[(round(t, 6), why)] = count.get((round(t, 6), why), 0) + 1
            where = ", ".join(f"{t:g} s{f' (x{k})' if k > 1 else ''}: {why}" for (t, why), k in count.items())
            wasted = r["ancf"]["newton_iterations"] - r["ancf"]["newton_iterations_accepted"]
            print(f"ancf step halvings, {key} per member: {len(red)} ({wasted} Newton iterations), at t = {where}")

    print()
    print(
        f"Agreement check (Exudyn a0 = 0 vs ancf consistent start): tip at {T_END} s within {TIP_TOL} m, "
        f"joint strains at {T_STRAIN} s and their ratio within {100 * STRAIN_TOL:g} %"
    )
    print(
        f"{'el./member':>10} {'method':<14} {'|d tip| [m]':>11} {'d eps_L':>9} {'d eps_R':>9} {'d ratio':>9}  "
        f"{'ancf eps_L, eps_R (ratio)':>34} {'Exudyn eps_L, eps_R (ratio)':>34}  result"
    )
    for n, m, c in checks:
        if "tip" not in c:
            print(f"{n:>10} {m:<14} FAIL ({c['why']})")
            all_ok = False
            continue
        oa, oe = raw[f"{n}/{m}"]["ancf"]["outputs"][T_STRAIN], raw[f"{n}/{m}"]["exudyn"]["outputs"][T_STRAIN]
        sa = f"{oa['strain_left']:.5e}, {oa['strain_right']:.5e} ({oa['strain_right'] / oa['strain_left']:.4f})"
        se = f"{oe['strain_left']:.5e}, {oe['strain_right']:.5e} ({oe['strain_right'] / oe['strain_left']:.4f})"
        print(
            f"{n:>10} {m:<14} {c['tip']:11.2e} {c['strain_left']:9.2e} {c['strain_right']:9.2e} "
            f"{c['ratio']:9.2e}  {sa:>34} {se:>34}  {'PASS' if c['pass'] else 'FAIL'}"
        )
        all_ok &= c["pass"]

    same = []
    n0 = min(sizes)
    if n0 <= 128:
        print()
        print(
            f"Same start, {n0} elements per member: Exudyn with computeInitialAccelerations=True (it converges "
            f"here) against ancf; tip within {TIP_TOL_SAME_START} m, strains within {STRAIN_TOL_SAME_START:g}."
        )
        print("The last column is what a0 = 0 alone does to Exudyn's tip (the reason for the tolerance above).")
        for m in methods:
            ec = run_exu(m, n0, consistent_start=True)
            a, e0 = raw[f"{n0}/{m}"]["ancf"], raw[f"{n0}/{m}"]["exudyn"]
            c = compare_results(a, ec, TIP_TOL_SAME_START, STRAIN_TOL_SAME_START)
            shift = math.dist(ec["tip_end"], e0["tip_end"]) if ec["ok"] else float("nan")
            if "tip" in c:
                print(
                    f"{n0:>10} {m:<14} |d tip| {c['tip']:.2e} m, d eps_L {c['strain_left']:.2e}, "
                    f"d eps_R {c['strain_right']:.2e}, d ratio {c['ratio']:.2e}, Exudyn "
                    f"{ec['newton_iterations']} iterations {ec['solve_wall_time_s']:.3f} s  "
                    f"{'PASS' if c['pass'] else 'FAIL'}   a0 = 0 moves Exudyn's tip by {shift:.2e} m"
                )
            else:
                print(f"{n0:>10} {m:<14} FAIL ({c['why']})")
            same.append((m, c, shift))
            all_ok &= c["pass"]

    mem = {}
    if memory:
        n = max(sizes)
        print()
        print(
            f"Peak resident set size (VmHWM) of a fresh process that imports one code and runs one {n}-per-member "
            "case: after import, warm-up and model build, and during the solve (peak reset at its start; '+' = "
            "growth over the resident size at its start):"
        )
        for m in methods:
            for code in ("ancf", "exudyn"):
                r = peak_memory(code, m, n, T_END)
                mem[f"{n}/{m}/{code}"] = r
                if "peak" in r:
                    print(
                        f"  {code:<6} {m:<14} setup {r['setup_peak']:7.1f} MiB, solve {r['solve_peak']:7.1f} MiB "
                        f"(+{r['solve_growth']:.1f} MiB), process peak {r['peak']:7.1f} MiB"
                    )
                else:
                    print(f"  {code:<6} {m:<14} failed: {r.get('error')}")
    print()
    print("CHECK: " + ("PASS" if all_ok else "FAIL") + " (both codes did the same work to the stated tolerances)")
    return all_ok, {"machine": info, "rows": rows, "checks": checks, "raw": raw, "same_start": same, "memory": mem}


def scaling(sizes, methods, repeats, t_end, memory: bool) -> dict:
    info = machine()
    print(
        f"ancf scaling: stepped beam, {t_end} s at h = {STEP} s (shortened from {T_END} s), "
        f"Newton {ANCF_NEWTON}; median of the repeats"
    )
    for k, v in info.items():
        print(f"  {k}: {v}")
    warm_up()
    rows = []
    for n in sizes:
        for m in methods:
            runs = []
            for i in range(repeats or 3):
                runs.append(run_ancf(m, n, t_end=t_end, output_times=(), label_solver=i == 0))
            r = runs[-1]
            t = _med(runs, "solve_wall_time_s")
            row = {
                "n": n,
                "method": m,
                "elements": r["n_elements"],
                "unknowns": r["n_unknowns"],
                "setup_s": _med(runs, "setup_time_s"),
                "solve_s": t,
                "cpu_s": _med(runs, "solve_cpu_time_s"),
                "steps": r["n_steps"],
                "its": r["newton_iterations"],
                "its_accepted": r["newton_iterations_accepted"],
                "halvings": r["n_step_reductions"],
                "ms_per_it": 1e3 * t / r["newton_iterations"],
                "us_per_el_it": 1e6 * t / r["newton_iterations"] / r["n_elements"],
                "solver": runs[0]["linear_solver"],
                "reductions": r["reductions"],
                "solve_mib": _max_growth(runs),
            }
            if memory and n == max(sizes):
                mm = peak_memory("ancf", m, n, t_end)
                row["peak_mib"] = mm.get("peak")
                row["setup_peak_mib"] = mm.get("setup_peak")
            rows.append(row)
            print(f"  {n:>6}/member {m:<14} {t:8.3f} s, {r['newton_iterations']} iterations", flush=True)
    print()
    print(
        f"{'el./member':>10} {'elements':>8} {'unknowns':>8} {'method':<14} {'setup [s]':>9} {'solve [s]':>9} "
        f"{'steps':>5} {'its':>5} {'(acc.)':>6} {'halv.':>5} {'ms/it':>8} {'us/el/it':>8} {'solve +MiB':>10} "
        f"{'peak RSS':>9}  linear solver"
    )
    for r in rows:
        peak = f"{r['peak_mib']:.0f} MiB" if r.get("peak_mib") else "-"
        print(
            f"{r['n']:>10} {r['elements']:>8} {r['unknowns']:>8} {r['method']:<14} {r['setup_s']:9.3f} "
            f"{r['solve_s']:9.3f} {r['steps']:>5} {r['its']:>5} {r['its_accepted']:>6} {r['halvings']:>5} "
            f"{r['ms_per_it']:8.3f} {r['us_per_el_it']:8.3f} {r['solve_mib']:10.1f} {peak:>9}  {r['solver']}"
        )
    for r in rows:
        if r["reductions"]:
            times = sorted({round(t, 6) for t, _, _ in r["reductions"]})
            whys = sorted({why for _, _, why in r["reductions"]})
            print(
                f"ancf step halvings, {r['n']}/{r['method']}: {len(r['reductions'])} at t = "
                f"{', '.join(f'{t:g}' for t in times)} s: {'; '.join(whys)}"
            )
    print(
        "its: every Newton iteration (acc.: of the accepted steps); us/el/it: solve time per element and Newton "
        "iteration; solve +MiB: growth of the resident set during the "
        "solve; peak RSS: of a fresh process running the largest case (import, build and solve)"
    )
    return {"machine": info, "rows": rows}


# --- where ancf's time goes ----------------------------------------------------------------------
def _func_name(key) -> str:
    filename, _, name = key
    return f"{Path(filename).name}:{name}"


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


def kernel_times(system, traj, t: float) -> dict:
    """Time the parts of one Newton iteration at the state of instant t (ms per call).

    With the banded solver as in the compiled Newton loop: evaluate writes Newton's matrix
    straight into the band, factor is LDL^T (LU if that meets a tiny pivot), solve includes the
    renumbering of the right-hand side. Returns {"error": ...} if ancf's internals changed.
    """
    try:
        import ancf
        from ancf.solvers import generalized_alpha as ga
        from ancf.solvers import linear
        from ancf.system import evaluate

        st = ga._Stepper(system, ancf.GeneralizedAlpha(rho_inf=RHO_INF), ancf.Newton(**ANCF_NEWTON), "auto")
        solver = st.solver
        g = st.method
        beta_p = (1.0 - g.alpha_m) / ((1.0 - g.alpha_f) * g.beta * STEP * STEP)
        scale = beta_p * st.m_typical + st.k_typical
        i = traj.index(t)
        q, a, lam = traj.q[i].copy(), traj.a[i].copy(), traj.lam[i] / scale
        R = st.R
        if not isinstance(solver, linear.BandedLU):
            data = st.data
            out = {
                "evaluate": _best_time(lambda: system.evaluate(q, a, lam, scale, beta_p, R, data)),
                "evaluate R only": _best_time(lambda: system.evaluate(q, a, lam, scale, beta_p, R, None)),
            }
            system.evaluate(q, a, lam, scale, beta_p, R, data)
            out["factor"] = _best_time(lambda: solver.factor(data))
            out["solve"] = _best_time(lambda: solver.solve(R))
            label = solver.name
        else:
            b, args = solver, st.band_args
            U, data = b.U, b.U.reshape(-1)
            out = {
                "evaluate": _best_time(lambda: evaluate(args, q, a, lam, scale, beta_p, R, data, True)),
                "evaluate R only": _best_time(lambda: evaluate(args, q, a, lam, scale, beta_p, R, R[:0], False)),
            }
            evaluate(args, q, a, lam, scale, beta_p, R, data, True)
            U0 = U.copy()

            def refill():
                U[:] = U0

            def factor():
                refill()
                if not linear.band_ldlt(U):
                    refill()
                    linear.band_from_upper(U, b.B, b.kl)
                    linear.band_factor(b.B, b.kl, b.ku, b.piv, b.last)

            ldlt = linear.band_ldlt(U0.copy())
            factor()
            work = b.work

            def solve():
                work[: system.N] = R[b.order]
                work[system.N :] = 0.0
                linear.band_solve_any(U, b.B, b.kl, b.ku, b.piv, b.last, ldlt, work)

            out["solve"] = _best_time(solve)
            out["factor"] = max(0.0, _best_time(factor) - _best_time(refill))
            label = f"banded {'LDL^T' if ldlt else 'LU'}, half-band {b.ku}"
        out = {k: 1e3 * v for k, v in out.items()}
        out["solver"] = label
        return out
    except Exception as err:  # internals changed: say so, do not fail the benchmark
        return {"error": repr(err)}


def profile(sizes, methods) -> dict:
    """Per size and method: one cProfile'd run (Python-level split) and the compiled kernels timed alone."""
    warm_up()
    out = {}
    print("Where ancf's solve_dynamic spends its time. cProfile, one run each, % of the profiled total:")
    print("  Newton: every step (_Stepper.advance: compiled stretches of steps between output instants, or")
    print("  _Stepper.step: one step, each with predictor, Newton and energy check); energy: energies of the outputs;")
    print(
        "  start: consistent initial accelerations (sparse LU) and work arrays; driver: the time-step loop in Python."
    )
    cats = ["Newton", "energy", "start", "driver"]
    print(f"{'el./member':>10} {'method':<14} {'plain [s]':>9} {'profiled':>9} " + " ".join(f"{c:>8}" for c in cats))
    states = {}
    for n in sizes:
        for m in methods:
            system, _ = ancf_system(m, n)
            plain = run_ancf(m, n, system=system, output_times=())
            pr = cProfile.Profile()
            pr.enable()
            traj = solve_ancf(system, T_END, [T_STRAIN])
            pr.disable()
            states[(n, m)] = (system, traj, plain)
            by_name = {}
            for key, val in pstats.Stats(pr).stats.items():  # {func: (cc, nc, tottime, cumtime, callers)}
                by_name.setdefault(_func_name(key), []).append(val)

            def cum(name, by_name=by_name):
                return sum(v[3] for v in by_name.get(name, []))

            total = cum("generalized_alpha.py:solve_dynamic")
            parts = {
                "Newton": cum("generalized_alpha.py:step") + cum("generalized_alpha.py:advance"),
                "energy": cum("generalized_alpha.py:energies") + cum("generalized_alpha.py:record"),
                "start": cum("generalized_alpha.py:initial_state") + cum("generalized_alpha.py:__init__"),
            }
            parts["driver"] = total - sum(parts.values())
            out[f"{n}/{m}"] = {"plain_s": plain["solve_wall_time_s"], "profiled_s": total, **parts}
            print(
                f"{n:>10} {m:<14} {plain['solve_wall_time_s']:9.3f} {total:9.3f} "
                + " ".join(f"{100 * parts[c] / total:7.1f}%" for c in cats),
                flush=True,
            )
    print()
    print(f"One Newton iteration, its parts timed alone at the state of t = {T_STRAIN} s (ms per call):")
    print("  evaluate: residual and Newton's matrix (mass, element forces and tangents, constraints), compiled;")
    print("  R only: the residual alone; factor (evaluate assembles straight into its storage) and solve: the linear")
    print("  solver; sum: evaluate + factor + solve; measured: solve_dynamic's time / Newton iterations (it")
    print("  includes the predictor, the energies of every step and the driver).")
    print(
        f"{'el./member':>10} {'method':<14} {'evaluate':>9} {'R only':>8} {'factor':>8} {'solve':>8} {'sum':>8} "
        f"{'measured':>9} {'evaluate':>9} {'factor':>7} {'solve':>6}  linear solver"
    )
    for (n, m), (system, traj, plain) in states.items():
        k = kernel_times(system, traj, T_STRAIN)
        out[f"{n}/{m}"]["kernels_ms"] = k
        if "error" in k:
            print(f"{n:>10} {m:<14} unavailable: {k['error']}")
            continue
        total = k["evaluate"] + k["factor"] + k["solve"]
        per_it = 1e3 * plain["solve_wall_time_s"] / plain["newton_iterations"]
        out[f"{n}/{m}"]["measured_ms_per_it"] = per_it
        print(
            f"{n:>10} {m:<14} {k['evaluate']:9.4f} {k['evaluate R only']:8.4f} {k['factor']:8.4f} {k['solve']:8.4f} "
            f"{total:8.4f} {per_it:9.4f} {100 * k['evaluate'] / total:8.1f}% {100 * k['factor'] / total:6.1f}% "
            f"{100 * k['solve'] / total:5.1f}%  {k['solver']}"
        )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", help=f"elements per member (default {list(SIZES)})")
    ap.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    ap.add_argument("--repeats", type=int, help=f"repeats per size (default {REPEATS}, 2 otherwise)")
    ap.add_argument("--quick", action="store_true", help="32 elements per member only")
    ap.add_argument("--no-memory", action="store_true", help="skip the peak-memory runs in fresh processes")
    ap.add_argument("--scaling", action="store_true", help=f"ancf alone at {list(SCALING_SIZES)} per member")
    ap.add_argument("--t-end", type=float, default=SCALING_T_END, help="time span of --scaling runs")
    ap.add_argument("--profile", action="store_true", help="where ancf's time goes (cProfile), one run per size")
    ap.add_argument("--json", type=Path, help="also write the results to this JSON file")
    ap.add_argument("--ancf-xtol", type=float, help=f"ancf's Newton xtol (default {ANCF_NEWTON['xtol']})")
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        code, method, n, t_end = a.child
        child(code, method, int(n), float(t_end))
        return 0
    if a.ancf_xtol:
        ANCF_NEWTON["xtol"] = a.ancf_xtol
    import_exudyn()  # choose Exudyn's fast module before anything imports it
    if not import_exudyn().config.Version().startswith(EXUDYN_VERSION):
        print(f"warning: Exudyn {import_exudyn().config.Version()} is not the {EXUDYN_VERSION} this was set up for")
    ok = True
    if a.scaling:
        result = scaling(a.sizes or SCALING_SIZES, a.methods, a.repeats, a.t_end, not a.no_memory)
    elif a.profile:
        result = profile(a.sizes or SIZES, a.methods)
    else:
        sizes = [32] if a.quick else (a.sizes or SIZES)
        ok, result = comparison(sizes, a.methods, a.repeats, not a.no_memory)
    if a.json:
        a.json.write_text(json.dumps(result, indent=1, default=str))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
