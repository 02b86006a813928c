"""The reference study (Zhang & Cheng 2019; docs/theory.md) in one command.

    ancf paper --out DIR [--quick]

Runs the stepped straight beam and the folded beam with both joint methods (T: transformation,
C: constraint) and both integration variants, recovers the joint strains at B kinematically
(slope length) and from the joint's force balance, computes converged references (unless
--quick), and writes DIR/joint_strains.csv, DIR/report.md and PNG figures. DIR is built in a
temporary directory beside it and replaces it only when everything has succeeded.
"""

import csv
import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ancf.compile_cache import CompileWatch
from ancf.errors import SolverError
from ancf.post import along_member, joint_sides, member_values, sample_points
from ancf.solvers.generalized_alpha import solve_dynamic
from ancf.studies.benchmarks import FOLDED, STEPPED, folded_beam, stepped_beam
from ancf.system import System
from ancf.warm_up import warm_up

HEIGHTS = (0.004, 0.002, 0.001)
STRAIGHT_ELEMENTS = (4, 8, 32)
FOLDED_ELEMENTS = (8, 32)
ANGLES = (-90.0, 90.0)
METHODS = ("transformation", "constraint")
INTEGRATIONS = ("lobatto", "gauss")
RECOVERIES = ("kinematic", "force")
STEP = 0.01

COLUMNS = (
    "problem,method,integration,recovery,H2,elements_per_member,t,strain_left,strain_right,ratio,"
    "joint_angle,step,t_end,newton_iterations,steps,step_reductions,wall_time_s,energy_error,completed,"
    "reference_strain_left,reference_strain_right,deviation_left,deviation_right,reference_uncertainty"
).split(",")

# Converged references: method C, Lobatto, force-balance strain; the step is halved from STEP
# until two successive halvings change both joint strains by less than REFERENCE_TOL
# (relative), then the mesh, the method and the integration are checked at the final step.
REFERENCE_TOL = 0.01
# The ladder goes at least down to an eighth of the lowest axial period (docs/theory.md:
# about 4.6 ms and 8 ms): the two changes must come from steps that resolve the axial vibration.
REFERENCE = dict(
    straight=dict(elements=32, check_elements=64, max_halvings=8, max_first_step=0.0046 / 8),  # h >= 3.9e-5 s
    folded=dict(elements=32, check_elements=64, max_halvings=12, max_first_step=0.008 / 8),  # h >= 2.4e-6 s
)

SHORT = {"transformation": "T", "constraint": "C"}


@dataclass(frozen=True)
class Case:
    """One dynamic run of one of the two benchmark structures."""

    problem: str  # "straight" or "folded"
    method: str
    integration: str
    elements: int
    H2: float
    angle: float = 0.0
    step: float = STEP
    t_end: float | None = None  # None: the study's time span
    details: bool = True  # histories, strain profiles and shapes (the study's runs) or only the joint strains

    @property
    def t_report(self) -> float:
        return STEPPED["t_report"] if self.problem == "straight" else FOLDED["t_report"]

    @property
    def span(self) -> float:
        if self.t_end is not None:
            return self.t_end
        return STEPPED["t_end"] if self.problem == "straight" else FOLDED["t_end"]

    @property
    def key(self) -> tuple:
        """What identifies the physical problem (the reference is the same for every method and mesh)."""
        return (self.problem, self.H2 if self.problem == "straight" else self.angle)

    def label(self) -> str:
        par = f"H2={self.H2:g}" if self.problem == "straight" else f"angle={self.angle:+g}"
        return (
            f"{self.problem:8s} {SHORT[self.method]} {self.integration:7s} {par:11s} "
            f"n={self.elements:<3d} h={self.step:.3g}"
        )

    def structure(self):
        if self.problem == "straight":
            return stepped_beam(self.method, self.H2, self.elements)
        return folded_beam(self.method, self.elements, self.angle)

    def cost(self) -> float:
        """A rough estimate of the run time, to start the longest runs first."""
        return self.elements * self.span / self.step * (3.0 if self.H2 <= 0.001 else 1.0)


@dataclass
class RunResult:
    """What one run produced: joint strains at the report instant, work counters, and details."""

    case: Case
    completed: bool
    message: str
    wall_time_s: float
    newton_iterations: int
    steps: int
    step_reductions: int
    energy_error: float
    t: float
    strain: dict  # recovery -> (left, right)
    history: dict = field(default_factory=dict)  # t, kinematic_left, ..., force_right
    profile: dict = field(default_factory=dict)  # AB_s, AB_strain, BC_s, BC_strain
    shapes: dict = field(default_factory=dict)  # t -> (AB xy, BC xy)


def _sides_at_B(traj, i: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """(kinematic left, right), (force left, right): left = AB's end at B, right = BC's start."""
    sides = {(s.member, s.end): s for s in joint_sides(traj.system, traj.q[i], traj.a[i])}
    left, right = sides[("AB", "end")], sides[("BC", "start")]
    return (left.strain, right.strain), (left.force_strain, right.force_strain)


def run_case(case: Case) -> RunResult:
    """Run one case; a solver failure is returned as an incomplete result, not raised."""
    system = System(case.structure(), integration=case.integration)
    t_rep = case.t_report
    if case.details:
        n_shapes = 6
        shape_times = sorted({round(float(x), 10) for x in np.linspace(0.0, case.span, n_shapes)} | {t_rep})
        output_times = None  # every step: the histories
    else:
        shape_times = []
        output_times = [t_rep]
    message, completed = "", True
    with CompileWatch() as watch:  # what Numba still compiles here is not the run's time
        start = time.perf_counter()
        try:
            traj = solve_dynamic(system, case.span, case.step, output_times=output_times)
        except SolverError as err:
            traj, message, completed = err.trajectory, str(err), False
        wall = time.perf_counter() - start - watch.seconds
    nan2 = (math.nan, math.nan)
    strain = {"kinematic": nan2, "force": nan2}
    i = None
    if traj.t.size and abs(traj.t[-1] - t_rep) <= 1e-9 * t_rep or traj.t.size and traj.t[-1] > t_rep:
        i = traj.index(t_rep)
        strain["kinematic"], strain["force"] = _sides_at_B(traj, i)
    E = traj.total_energy
    scale = np.max(np.abs(traj.kinetic) + np.abs(traj.strain) + np.abs(traj.potential), initial=0.0)
    energy_error = float(np.max(np.abs(E - E[0])) / scale) if E.size and scale > 0 else math.nan
    result = RunResult(
        case=case,
        completed=completed,
        message=message,
        wall_time_s=wall,
        newton_iterations=traj.n_iterations,
        steps=traj.n_steps,
        step_reductions=traj.n_step_reductions,
        energy_error=energy_error,
        t=t_rep,
        strain=strain,
    )
    if case.details and traj.t.size:
        hist = np.array([np.concatenate(_sides_at_B(traj, k)) for k in range(traj.t.size)])
        result.history = dict(
            t=traj.t.copy(),
            kinematic_left=hist[:, 0],
            kinematic_right=hist[:, 1],
            force_left=hist[:, 2],
            force_right=hist[:, 3],
        )
        if i is not None:
            for member in ("AB", "BC"):
                s_rule = sample_points(system, member)
                v = member_values(system, traj.q[i], member, s_rule)
                result.profile[f"{member}_s"] = v.s
                result.profile[f"{member}_strain"] = v.strain
                dense = along_member(system, traj.q[i], member, points_per_element=16)
                result.profile[f"{member}_dense_s"] = dense.s
                result.profile[f"{member}_dense_strain"] = dense.strain
        for ts in shape_times:
            try:
                k = traj.index(ts)
            except KeyError:
                continue
            result.shapes[ts] = tuple(
                along_member(system, traj.q[k], member, points_per_element=4).position for member in ("AB", "BC")
            )
    return result


# ----------------------------------------------------------------------------------------------
# Converged references


@dataclass
class Reference:
    """The converged joint strains at B of one problem, how they were obtained, and the checks."""

    key: tuple
    strain_left: float
    strain_right: float
    step: float
    elements: int
    converged: bool
    spread: float  # largest relative change of either side over the last two halvings
    ladder: list  # [(h, left, right, kin_left, kin_right, steps, reductions, wall)]
    checks: dict = field(default_factory=dict)  # name -> (left, right, kin left, kin right, wall, completed, halv.)
    wall_time_s: float = 0.0
    failures: list = field(default_factory=list)
    kinematic_left: float = math.nan  # method C's kinematic strains at the reference step
    kinematic_right: float = math.nan

    @property
    def uncertainty(self) -> float:
        """The larger of the ladder's spread and the mesh checks' differences (method C, Lobatto)."""
        u = [self.spread]
        for name, (fl, fr, *_rest) in self.checks.items():
            if name.startswith("C lobatto"):
                u += [_rel(fl, self.strain_left), _rel(fr, self.strain_right)]
        u = [x for x in u if math.isfinite(x)]
        return max(u) if u else math.nan


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b) if b != 0 else math.inf


def _reference_case(key: tuple, step: float = STEP) -> Case:
    """The reference's run of a problem (method C, Lobatto), up to the report instant only."""
    problem, par = key
    base = Case(
        problem,
        "constraint",
        "lobatto",
        REFERENCE[problem]["elements"],
        par if problem == "straight" else FOLDED["height"],
        0.0 if problem == "straight" else par,
        step=step,
        details=False,
    )
    return replace(base, t_end=base.t_report)  # nothing after the report instant matters


def converge_reference(key: tuple, tol: float = REFERENCE_TOL) -> Reference:
    """Halve the step (method C, Lobatto, 32 elements) until the force-balance joint strains settle."""
    cfg = REFERENCE[key[0]]
    start = time.perf_counter()
    base = _reference_case(key)
    ladder, changes, failures = [], [], []
    converged = False
    for k in range(cfg["max_halvings"] + 1):
        r = run_case(replace(base, step=STEP / 2**k))
        (fl, fr), (kl, kr) = r.strain["force"], r.strain["kinematic"]
        ladder.append((r.case.step, fl, fr, kl, kr, r.steps, r.step_reductions, r.wall_time_s))
        if not r.completed:
            failures.append(f"h = {r.case.step:.3g} s: {r.message}")
        if not (math.isfinite(fl) and math.isfinite(fr)):
            continue  # a failed level is reported and left out of the comparisons
        done = [row for row in ladder[:-1] if math.isfinite(row[1]) and math.isfinite(row[2])]
        if done:
            _, pl, pr, *_ = done[-1]
            changes.append(max(_rel(fl, pl), _rel(fr, pr)))
        # all three levels of the last two changes must resolve the axial vibration
        resolved = len(done) >= 2 and done[-2][0] <= cfg["max_first_step"]
        if resolved and len(changes) >= 2 and max(changes[-2:]) < tol:
            converged = True
            break
    good = [row for row in ladder if math.isfinite(row[1]) and math.isfinite(row[2])]
    h, fl, fr, kl, kr, *_ = good[-1] if good else ladder[-1]
    spread = max(changes[-2:]) if len(changes) >= 2 else math.inf
    return Reference(
        key,
        fl,
        fr,
        h,
        cfg["elements"],
        converged,
        spread,
        ladder,
        wall_time_s=time.perf_counter() - start,
        failures=failures,
        kinematic_left=kl,
        kinematic_right=kr,
    )


def reference_checks(ref: Reference) -> list[tuple[str, Case]]:
    """Runs at the reference's step that test the choice of mesh, method and integration."""
    cfg = REFERENCE[ref.key[0]]
    base = _reference_case(ref.key, ref.step)
    return [
        (f"C lobatto {cfg['check_elements']} el.", replace(base, elements=cfg["check_elements"])),
        (f"C lobatto {cfg['elements'] // 2} el.", replace(base, elements=cfg["elements"] // 2)),
        (f"T lobatto {cfg['elements']} el.", replace(base, method="transformation")),
        (f"C gauss {cfg['elements']} el.", replace(base, integration="gauss")),
    ]


# ----------------------------------------------------------------------------------------------
# The study


def study_cases(
    heights: Iterable[float] = HEIGHTS,
    straight_elements: Iterable[int] = STRAIGHT_ELEMENTS,
    folded_elements: Iterable[int] = FOLDED_ELEMENTS,
    angles: Iterable[float] = ANGLES,
    methods: Iterable[str] = METHODS,
    integrations: Iterable[str] = INTEGRATIONS,
) -> list[Case]:
    """Every run of the study (a subset with the arguments)."""
    cases = []
    for integ in integrations:
        for m in methods:
            for H2 in heights:
                for n in straight_elements:
                    cases.append(Case("straight", m, integ, n, H2))
            for a in angles:
                for n in folded_elements:
                    cases.append(Case("folded", m, integ, n, FOLDED["height"], a))
    return cases


class _Progress:
    """One line per finished run on stderr, with its wall time and the elapsed time."""

    def __init__(self, total: int, enabled: bool, stream=None):
        self.total, self.enabled, self.done = total, enabled, 0
        self.stream = stream or sys.stderr
        self.start = time.perf_counter()

    def __call__(self, text: str) -> None:
        self.done += 1
        if self.enabled:
            w = len(str(self.total))
            print(
                f"[{self.done:{w}d}/{self.total}] {text}  (elapsed {time.perf_counter() - self.start:6.1f} s)",
                file=self.stream,
                flush=True,
            )


def _describe(r: RunResult) -> str:
    flag = "" if r.completed else "  FAILED"
    return (
        f"{r.case.label()}  {r.wall_time_s:6.2f} s  {r.newton_iterations:5d} it  {r.step_reductions:3d} halvings{flag}"
    )


def warm_up_kinds(cases: Sequence[Case]) -> None:
    """Compile, or load from Numba's cache, the kernels of every kind of case (one per problem, joint
    method and integration rule), so that no run's wall time includes them."""
    kinds = {}
    for c in cases:
        kinds.setdefault((c.problem, c.method, c.integration), c)
    for c in kinds.values():
        warm_up(c.structure(), c.integration, "dynamic", step=c.step)


def _map(fn: Callable, items: Sequence, workers: int, on_done: Callable, warm: Sequence[Case] = ()) -> list:
    """fn over items (in a process pool if workers > 1), in the items' order; on_done(result) as each
    ends. Each worker process first loads the kernels of the cases `warm` (warm_up_kinds)."""
    if workers <= 1 or len(items) <= 1:
        out = []
        for it in items:
            out.append(fn(it))
            on_done(out[-1])
        return out
    results = [None] * len(items)
    with ProcessPoolExecutor(max_workers=workers, initializer=warm_up_kinds, initargs=(warm,)) as pool:
        futures = {pool.submit(fn, it): j for j, it in enumerate(items)}
        from concurrent.futures import as_completed

        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            on_done(results[futures[fut]])
    return results


def _map_on_dask(client, fn: Callable, items: Sequence, on_done: Callable) -> list:
    """fn over items as tasks of a dask.distributed cluster, in the items' order; on_done as each ends."""
    from dask.distributed import as_completed

    futures = {client.submit(fn, it, pure=False): j for j, it in enumerate(items)}
    results = [None] * len(items)
    for future in as_completed(futures):
        results[futures[future]] = future.result()
        on_done(results[futures[future]])
    return results


@contextmanager
def _runner(workers: int, warm: Sequence[Case], scheduler: str | None):
    """map(fn, items, on_done) for the study: in this process (workers <= 1), a process pool of
    `workers`, or the Dask cluster at `scheduler` ("local": a LocalCluster of `workers` processes),
    each worker first loading the kernels of the cases `warm` (warm_up_kinds)."""
    if scheduler is None:
        yield lambda fn, items, on_done: _map(fn, items, workers, on_done, warm)
        return
    from ancf.sweep.cluster import dask_client

    with dask_client(None if scheduler == "local" else scheduler, workers) as (client, _):
        client.run(warm_up_kinds, list(warm))
        yield lambda fn, items, on_done: _map_on_dask(client, fn, items, on_done)


def _run_check(item: tuple[str, Case]) -> tuple[str, RunResult]:
    name, case = item
    return name, run_case(case)


@dataclass
class PaperRun:
    """What run_paper produced."""

    out_dir: Path
    results: list[RunResult]
    references: dict  # key -> Reference
    rows: list[dict]
    wall_time_s: float
    study_wall_time_s: float
    reference_wall_time_s: float
    compile_wall_time_s: float = 0.0  # compiling the kernels, or loading them from the cache, first
    figures: list = field(default_factory=list)


def run_paper(
    out_dir,
    quick: bool = False,
    progress: bool = True,
    *,
    workers: int = 2,
    heights: Iterable[float] = HEIGHTS,
    straight_elements: Iterable[int] = STRAIGHT_ELEMENTS,
    folded_elements: Iterable[int] = FOLDED_ELEMENTS,
    angles: Iterable[float] = ANGLES,
    methods: Iterable[str] = METHODS,
    integrations: Iterable[str] = INTEGRATIONS,
    scheduler: str | None = None,
) -> PaperRun:
    """Run the study (quick: without the converged references) and write out_dir atomically; its
    runs in `workers` processes, or on the Dask cluster at `scheduler` ("local": a LocalCluster of
    `workers` processes; needs the sweep extra)."""
    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    cases = study_cases(heights, straight_elements, folded_elements, angles, methods, integrations)
    keys = sorted({c.key for c in cases}, key=lambda k: (k[0] != "straight", -k[1] if k[0] == "straight" else k[1]))
    n_ref = 0 if quick else len(keys) * 2  # ladders, then the checks of each (counted as one line per check below)
    n_checks = 0 if quick else len(keys) * 4
    bar = _Progress(len(cases) + (0 if quick else len(keys) + n_checks), progress)
    del n_ref
    with CompileWatch() as watch:
        warm_up_kinds(cases)
    compile_wall = time.perf_counter() - t0
    if progress:
        done_how = f"compiled in {watch.seconds:.1f} s" if watch.count else "loaded from the cache"
        print(f"kernels {done_how} ({compile_wall:.1f} s, in no run's time below)", file=sys.stderr, flush=True)
    with _runner(workers, cases, scheduler) as map_:
        t_study = time.perf_counter()
        order = sorted(range(len(cases)), key=lambda j: -cases[j].cost())
        done = map_(run_case, [cases[j] for j in order], lambda r: bar(_describe(r)))
        results = [None] * len(cases)
        for j, r in zip(order, done):
            results[j] = r
        study_wall = time.perf_counter() - t_study

        references: dict = {}
        t1 = time.perf_counter()
        if not quick:

            def ladder_done(ref: Reference):
                h = ref.step
                state = "converged" if ref.converged else "NOT converged"
                bar(
                    f"reference {ref.key[0]} {ref.key[1]:g}: {state} at h={h:.3g} (spread {100 * ref.spread:.2f} %)"
                    f"  {ref.wall_time_s:6.2f} s" + (f"  {len(ref.failures)} FAILED runs" if ref.failures else "")
                )

            # the folded ladders are the longest: start them first
            order_k = sorted(keys, key=lambda k: k[0] == "straight")
            refs = map_(converge_reference, order_k, ladder_done)
            references = {r.key: r for r in refs}
            checks = [(k, item) for k in order_k for item in reference_checks(references[k])]
            checks.sort(key=lambda c: -c[1][1].cost())
            check_results = map_(
                _run_check, [c[1] for c in checks], lambda nr: bar(f"check {nr[0]:18s} {_describe(nr[1])}")
            )
            for (k, _), (name, r) in zip(checks, check_results):
                (fl, fr), (kl, kr) = r.strain["force"], r.strain["kinematic"]
                references[k].checks[name] = (fl, fr, kl, kr, r.wall_time_s, r.completed, r.step_reductions)
        ref_wall = time.perf_counter() - t1

    rows = csv_rows(results, references)
    run = PaperRun(out_dir, results, references, rows, 0.0, study_wall, ref_wall, compile_wall)
    _write_atomically(out_dir, lambda tmp: _write_outputs(tmp, run, quick))
    run.wall_time_s = time.perf_counter() - t0
    if progress:
        print(
            f"wrote {out_dir}/ in {run.wall_time_s:.1f} s (kernels {compile_wall:.1f} s, study {study_wall:.1f} s, "
            f"references {ref_wall:.1f} s)",
            file=sys.stderr,
        )
    return run


def csv_rows(results: list[RunResult], references: dict) -> list[dict]:
    """One row per run and recovery, with the deviation from the converged reference if there is one."""
    rows = []
    for r in results:
        c = r.case
        ref = references.get(c.key)
        for rec in RECOVERIES:
            left, right = r.strain[rec]
            row = dict(
                problem=c.problem,
                method=c.method,
                integration=c.integration,
                recovery=rec,
                H2=c.H2,
                elements_per_member=c.elements,
                t=r.t,
                strain_left=left,
                strain_right=right,
                ratio=right / left if left != 0 else math.nan,
                joint_angle=c.angle,
                step=c.step,
                t_end=c.span,
                newton_iterations=r.newton_iterations,
                steps=r.steps,
                step_reductions=r.step_reductions,
                wall_time_s=r.wall_time_s,
                energy_error=r.energy_error,
                completed=r.completed,
                reference_strain_left=ref.strain_left if ref else None,
                reference_strain_right=ref.strain_right if ref else None,
                deviation_left=(left - ref.strain_left) / ref.strain_left if ref else None,
                deviation_right=(right - ref.strain_right) / ref.strain_right if ref else None,
                reference_uncertainty=ref.uncertainty if ref else None,
            )
            rows.append(row)
    return rows


def _fmt_csv(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.10g}"
    return str(v)


def write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for row in rows:
            w.writerow([_fmt_csv(row[c]) for c in COLUMNS])


def _write_atomically(out_dir: Path, build: Callable[[Path], None]) -> None:
    """build(tmp) into a temporary directory beside out_dir, then put it in out_dir's place."""
    out_dir = out_dir.absolute()
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    try:
        build(tmp)
        os.chmod(tmp, 0o755)
        if out_dir.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old-", dir=out_dir.parent))
            os.rename(out_dir, old / out_dir.name)
            os.rename(tmp, out_dir)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _write_outputs(tmp: Path, run: PaperRun, quick: bool) -> None:
    from ancf.studies import paper_figures

    write_csv(tmp / "joint_strains.csv", run.rows)
    run.figures = paper_figures.make_figures(run.results, run.references, REFERENCE_TOL, tmp)
    (tmp / "report.md").write_text(report_markdown(run, quick))


# ----------------------------------------------------------------------------------------------
# The report


def _e(v) -> str:
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.4e}"


def _r(v) -> str:
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.4f}"


def _p(v) -> str:
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{100 * v:+.2f} %"


def _table(header: list[str], lines: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(out)


def _by(rows, **kw):
    return [r for r in rows if all(r[k] == v for k, v in kw.items())]


def _max_abs(values) -> float:
    vals = [abs(v) for v in values if v is not None and math.isfinite(v)]
    return max(vals) if vals else math.nan


def findings(run: PaperRun) -> list[str]:
    """Sentences about what the runs show, computed from the numbers."""
    rows = [r for r in run.rows if r["completed"]]
    H1 = STEPPED["H1"]
    out = []
    failed = [r for r in run.results if not r.completed]
    if failed:
        out.append(
            "**Failed runs:** "
            + "; ".join(f"{r.case.label().split()} ({r.message})" for r in failed)
            + ". Their strains are missing from the tables."
        )
    T_kin = _by(rows, method="transformation", recovery="kinematic")
    if T_kin:
        dev = _max_abs([r["ratio"] - 1.0 for r in T_kin])
        out.append(
            f"Method T's kinematic ratio strain_right/strain_left is 1 for every case ({len(T_kin)} runs, "
            f"largest |ratio − 1| = {dev:.1e}): the transformation forces equal slope lengths on both sides "
            "of B, so its kinematic joint strain cannot show the jump. This is the method's flaw, not physics."
        )
    st_force = _by(rows, problem="straight", recovery="force")
    if st_force:
        dev = _max_abs([r["ratio"] / (H1 / r["H2"]) - 1.0 for r in st_force])
        out.append(
            f"On the stepped beam the force-balance ratio is H1/H2 (2, 4, 8) to {dev:.1e} (relative) for every "
            f"run ({len(st_force)} runs: both methods, both integrations, every mesh). For collinear members this "
            "holds by construction: the joint node's position equations make the two end forces equal and "
            "opposite (to the Newton tolerance), so N_left = N_right and the strain ratio is EA1/EA2 = H1/H2. "
            "That the axial force is continuous across B is the physics; what the recovery adds is the correct "
            "*values* on both sides from any method (see the deviations from the references)."
        )
    pairs = []
    for r in _by(rows, recovery="force", method="transformation"):
        c = _by(
            rows,
            recovery="force",
            method="constraint",
            problem=r["problem"],
            integration=r["integration"],
            H2=r["H2"],
            joint_angle=r["joint_angle"],
            elements_per_member=r["elements_per_member"],
        )
        if c:
            pairs.append(
                (max(_rel(r["strain_left"], c[0]["strain_left"]), _rel(r["strain_right"], c[0]["strain_right"])), r)
            )
    if pairs:
        d, r = max(pairs, key=lambda p: p[0])
        out.append(
            f"Method T's force-balance strains agree with method C's (same mesh and integration) within "
            f"{100 * d:.2f} % in every case (worst: {r['problem']}, {r['integration']}, "
            + (f"H2 = {r['H2']:g}" if r["problem"] == "straight" else f"angle {r['joint_angle']:+g}°")
            + f", {r['elements_per_member']} elements): the motions of the two methods are nearly the same; "
            "they differ in what the slope length can express at B."
        )
    for integ in INTEGRATIONS:
        ck = _by(rows, problem="straight", method="constraint", recovery="kinematic", integration=integ)
        if ck:
            devs = [(r["ratio"] / (H1 / r["H2"]) - 1.0, r) for r in ck]
            worst, wr = max(devs, key=lambda d: abs(d[0]))
            off = (
                f"by up to a factor {wr['ratio'] / (H1 / wr['H2']):.1f}"
                if abs(worst) > 1
                else f"by at most {100 * abs(worst):.1f} %"
            )
            out.append(
                f"Method C's kinematic ratio with {integ} integration deviates from H1/H2 {off} "
                f"(worst: H2 = {wr['H2']:g}, {wr['elements_per_member']} elements, "
                f"ratio {wr['ratio']:.3f} instead of {H1 / wr['H2']:g})"
                + (
                    "; that is membrane locking: the 5-point Gauss rule penalizes the bending-induced parasitic "
                    "axial strain of the cubic element, which then pollutes the nodal strain (a discretization "
                    "artefact that shrinks only slowly with the mesh)."
                    if abs(worst) > 0.05
                    else "."
                )
            )
    worst = None
    for r in run.results:
        p = r.profile
        if not p or r.case.problem != "straight":
            continue
        for member in ("AB", "BC"):
            sampled = np.max(np.abs(p[f"{member}_strain"]))
            dense = np.max(np.abs(p[f"{member}_dense_strain"]))
            if sampled > 0 and (worst is None or dense / sampled > worst[0]):
                worst = (dense / sampled, dense, sampled, r, member)
    if worst is not None and worst[0] > 1.5:
        f, dense, sampled, r, member = worst
        c = r.case
        out.append(
            f"Between the points where the axial rule samples it, the interpolated strain of the cubic element "
            f"is polluted by bending: worst case {SHORT[c.method]}, {c.integration}, H2 = {c.H2:g}, "
            f"{c.elements} elements, member {member}: |ε| up to {dense:.2e} between those points against "
            f"{sampled:.2e} at them ({f:.0f}×). The strain figures therefore plot the strain at the element ends "
            "and the axial rule's points only (for Lobatto: ends and midpoints), where the energy sees it; the "
            "pollution in between is a discretization artefact (the parasitic strain of the cubic "
            "interpolation, which the 3-point rule does not penalize: that is how it avoids the locking), not physics."
        )
    fo = _by(rows, problem="folded", method="constraint")
    if fo:
        ratios = [r["ratio"] for r in fo]
        out.append(
            f"On the folded beam method C gives different strains on the two sides of B (ratios "
            f"{min(ratios):.3f} to {max(ratios):.3f}: the members carry different axial forces); method T's "
            "force-balance strains recover the same jump from a motion with equal slope lengths."
        )
        for integ in INTEGRATIONS:
            pairs = []
            for r in _by(fo, recovery="kinematic", integration=integ):
                f = _by(
                    fo,
                    recovery="force",
                    integration=integ,
                    joint_angle=r["joint_angle"],
                    elements_per_member=r["elements_per_member"],
                )
                if f:
                    pairs.append(
                        max(_rel(r["strain_left"], f[0]["strain_left"]), _rel(r["strain_right"], f[0]["strain_right"]))
                    )
            if pairs:
                out.append(
                    f"Folded beam, method C, {integ}: the kinematic and force-balance joint strains agree within "
                    f"{100 * _max_abs(pairs):.2f} %."
                )
    if run.references:
        out += _deviation_findings(run, rows)
    return out


def _row_dev(r) -> float:
    """The larger relative deviation of a row's two sides from the reference."""
    return max(abs(r["deviation_left"]), abs(r["deviation_right"]))


def _where(r) -> str:
    par = f"H2 = {r['H2']:g}" if r["problem"] == "straight" else f"angle {r['joint_angle']:+g}°"
    return f"{SHORT[r['method']]}, {r['integration']}, {par}, {r['elements_per_member']} el."


def _deviation_findings(run: PaperRun, rows: list[dict]) -> list[str]:
    """What the deviations from the converged references say, per problem, recovery and integration."""
    out = []
    rows = [r for r in rows if r["deviation_left"] is not None and math.isfinite(r["deviation_left"])]
    for key, ref in run.references.items():
        sel = [r for r in rows if (r["problem"], r["H2"] if r["problem"] == "straight" else r["joint_angle"]) == key]
        if not sel:
            continue
        h001 = ref.ladder[0][1:3]
        if not all(math.isfinite(x) for x in h001):  # the ladder's first run failed: the study's run
            same = [
                r
                for r in sel
                if r["method"] == "constraint"
                and r["integration"] == "lobatto"
                and r["recovery"] == "force"
                and r["elements_per_member"] == ref.elements
            ]
            h001 = (same[0]["strain_left"], same[0]["strain_right"]) if same else (math.nan, math.nan)
        e_h = max(_rel(h001[0], ref.strain_left), _rel(h001[1], ref.strain_right))
        allow = max(0.5 * e_h, ref.uncertainty if math.isfinite(ref.uncertainty) else 0.0, 0.002)
        parts = []
        for integ in INTEGRATIONS:
            f = [r for r in sel if r["recovery"] == "force" and r["integration"] == integ]
            if not f:
                continue
            lo, hi = min(map(_row_dev, f)), max(f, key=_row_dev)
            text = f"{integ}: {100 * lo:.1f}–{100 * _row_dev(hi):.1f} %"
            if _row_dev(hi) - e_h <= allow:
                text += " (consistent with the time-step error alone)"
            else:
                text += (
                    f" (up to {100 * (_row_dev(hi) - e_h):.1f} points beyond the time-step error, worst "
                    f"{_where(hi)}, {hi['step_reductions']} step halvings)"
                )
            parts.append(text)
        out.append(
            f"{name_of(key)}: the step h = {STEP} s alone (32 elements, method C, Lobatto) is off the reference "
            f"by {100 * e_h:.1f} % (reference uncertainty {100 * ref.uncertainty:.1f} %); the force-balance "
            f"strains of the h = {STEP} s runs (both methods, every mesh) deviate by " + "; ".join(parts) + "."
        )
        bits = []
        for method in METHODS:
            for integ in INTEGRATIONS:
                k = [
                    r
                    for r in sel
                    if r["recovery"] == "kinematic" and r["method"] == method and r["integration"] == integ
                ]
                if not k:
                    continue
                dl = [100 * r["deviation_left"] for r in k]
                dr = [100 * r["deviation_right"] for r in k]
                bits.append(
                    f"{SHORT[method]} {integ} {min(dl):+.1f} to {max(dl):+.1f} % (left), "
                    f"{min(dr):+.1f} to {max(dr):+.1f} % (right)"
                )
        if bits:
            out.append(f"{name_of(key)}, kinematic strains against the reference: " + "; ".join(bits) + ".")
    return out


def _signed(a: float, b: float) -> float:
    return (a - b) / b if b != 0 else math.nan


def _reference_section(run: PaperRun) -> list[str]:
    refs = run.references
    lines = [
        "## Converged references",
        "",
        f"Method C, Lobatto integration, 32 elements per member, force-balance strain, each run to the report "
        f"instant only. The step is halved from {STEP} s until two successive halvings change both joint "
        f"strains by less than {100 * REFERENCE_TOL:g} % (relative), counting only steps of at most an eighth "
        "of the lowest axial period (0.58 ms for the stepped beam, 1 ms for the folded beam), so that the "
        "axial vibration is resolved. The finest step's value is the reference; *spread* is the largest change "
        "over those two halvings. At that step the mesh (16 and 64 elements per member), the method (T, force "
        "balance) and the integration (Gauss, force balance) are then checked; *uncertainty* is the larger of "
        "the spread and the mesh checks' differences, and is what the deviations in the tables above should "
        "be read against.",
        "",
    ]
    body = []
    for key, ref in refs.items():
        body.append(
            [
                name_of(key),
                _e(ref.strain_left),
                _e(ref.strain_right),
                _r(ref.strain_right / ref.strain_left),
                f"{ref.step:.3g}",
                str(ref.elements),
                f"{100 * ref.spread:.2f} %",
                f"{100 * ref.uncertainty:.2f} %",
                "yes" if ref.converged else "**no**",
                f"{ref.wall_time_s:.1f}",
            ]
        )
    header = ["problem", "ε left", "ε right", "ratio", "h [s]", "n", "spread", "uncertainty"]
    header += [f"spread < {100 * REFERENCE_TOL:g} %", "ladder wall [s]"]
    lines += [_table(header, body), ""]
    failures = [f"{name_of(k)}: {f}" for k, ref in refs.items() for f in ref.failures]
    if failures:
        lines += [
            "**Failed reference runs** (a level that fails is left out of the comparisons): " + "; ".join(failures),
            "",
        ]
    lines += ["Checks at the reference step, (check − reference) / reference, left / right:", ""]
    names = list(next(iter(refs.values())).checks)
    body = []
    worst = {}
    for key, ref in refs.items():
        cells = [name_of(key)]
        kin = (_signed(ref.kinematic_left, ref.strain_left), _signed(ref.kinematic_right, ref.strain_right))
        cells.append(f"{_p(kin[0])} / {_p(kin[1])}")
        worst.setdefault("C kinematic", []).extend(kin)
        for c in names:
            fl, fr, _, _, _, completed, _ = ref.checks.get(c, (math.nan,) * 5 + (False, 0))
            d = (_signed(fl, ref.strain_left), _signed(fr, ref.strain_right))
            worst.setdefault(c, []).extend(d)
            cells.append(f"{_p(d[0])} / {_p(d[1])}" + ("" if completed else " (failed)"))
        body.append(cells)
    lines += [_table(["problem", "C kinematic"] + [f"{c} (force)" for c in names], body), ""]
    w = {c: _max_abs(v) for c, v in worst.items()}
    mesh = max((w[c] for c in w if c.startswith("C lobatto")), default=math.nan)
    other = {c: w[c] for c in w if not c.startswith("C lobatto") and c != "C kinematic"}
    lines += [
        f"So at the converged step method C's force-balance strain changes by at most {100 * mesh:.2f} % when "
        "the mesh is halved or doubled, "
        + ", ".join(f"the {c} run's force-balance strain differs by at most {100 * v:.2f} %" for c, v in other.items())
        + f", and method C's kinematic strain agrees with its force-balance strain within "
        f"{100 * w['C kinematic']:.2f} %. Method C with the force-balance strain is a sound reference: it is "
        f"mesh-robust to {100 * mesh:.1f} %; once the step resolves the axial waves, every recovery "
        "and both methods agree to about that. The residual mesh dependence at tiny steps is itself "
        "dynamics: each mesh has its own high axial modes, which the sudden start excites and which a small "
        "step no longer damps.",
        "",
        "Step ladders (force-balance strains of method C, Lobatto):",
        "",
    ]
    for key, ref in refs.items():
        body = []
        prev = None
        for h, fl, fr, _, _, steps, red, wall in ref.ladder:
            ok = math.isfinite(fl) and math.isfinite(fr)
            ch = "" if prev is None or not ok else _p(max(_rel(fl, prev[0]), _rel(fr, prev[1]))).lstrip("+")
            body.append([f"{h:.3g}", _e(fl), _e(fr), _r(fr / fl), ch, str(steps), str(red), f"{wall:.2f}"])
            if ok:
                prev = (fl, fr)
        lines += [
            f"*{name_of(key)}* ({ref.elements} elements per member)",
            "",
            _table(["h [s]", "ε left", "ε right", "ratio", "change", "steps", "halv.", "wall [s]"], body),
            "",
        ]
    return lines


def name_of(key: tuple) -> str:
    return f"straight H2={key[1]:g}" if key[0] == "straight" else f"folded {key[1]:+g}°"


def report_markdown(run: PaperRun, quick: bool) -> str:
    rows = run.rows
    lines = [
        "# Slope discontinuities: the reference study (Zhang & Cheng 2019)",
        "",
        "Generated by `ancf paper`" + (" --quick (no converged references)." if quick else "."),
        f"Kernels compiled (or loaded from Numba's cache) first: {run.compile_wall_time_s:.1f} s, in no run's time. "
        f"Study runs: {len(run.results)} in {run.study_wall_time_s:.1f} s"
        + ("" if quick else f"; converged references: {run.reference_wall_time_s:.1f} s")
        + ".",
        "",
        "Method T: coordinate transformation (one joint slope, constant rotations). Method C: one slope per "
        "member end and a nonlinear constraint on their directions (Lagrange multipliers). Joint strains at B: "
        "*kinematic* = Green–Lagrange strain of the end node's slope length; *force* = axial component of the "
        "force the member's end element exerts on the joint (elastic + inertia − gravity share) / EA. "
        "Left = end of AB at B, right = start of BC at B; ratio = right / left.",
        "",
        "## What the runs show",
        "",
    ]
    lines += [f"- {s}" for s in findings(run)]
    lines += [
        "",
        "Physics versus artefacts: the strain jump at B (ratio H1/H2 on the stepped beam, ≠ 1 on the folded "
        "beam) and its recovery from the force balance are physics. Method T's ratio of 1 is the method's "
        "constraint on the slope length; method C's kinematic ratios far from H1/H2 with Gauss integration are "
        "membrane locking; the differences between meshes of the force-balance strains and between h = 0.01 s "
        "and the converged reference are discretization and integrator artefacts (the lowest axial periods, "
        "≈4.6 ms and ≈8 ms, are at or below the step, so generalized-α with ρ∞ = 0.8 damps the axial vibration "
        "that the sudden start excites; the folded beam at t = 0.1 s has taken only 10 steps). Runs with step "
        "halvings (column *halv.*) were integrated on a locally finer grid, which changes their unresolved "
        "vibration and so their strains at h = 0.01 s.",
        "",
    ]

    # parameters
    lines += [
        "## Parameters",
        "",
        f"Stepped beam: L1 = L2 = {STEPPED['L1']} m, width {STEPPED['width']} m, H1 = {STEPPED['H1']} m, "
        f"density {STEPPED['density']} kg/m³, E = {STEPPED['E'] / 1e9:g} GPa, pinned at A, gravity 9.81 m/s² "
        f"in −y, {STEPPED['t_end']} s, strains at t = {STEPPED['t_report']} s.",
        f"Folded beam: L1 = L2 = {FOLDED['L1']} m, section {FOLDED['width']} × {FOLDED['height']} m, density "
        f"{FOLDED['density']} kg/m³, E = {FOLDED['E'] / 1e9:g} GPa, pinned at A, {FOLDED['t_end']} s, strains at "
        f"t = {FOLDED['t_report']} s; joint angle −90° (BC hangs down) and +90° (BC points up).",
        f"Every study run: generalized-α, ρ∞ = 0.8, h = {STEP} s (halved automatically where Newton fails or a "
        "step would raise the energy), Newton rtol 1e-8, xtol 1e-10, full Newton. Integration *lobatto*: "
        "3-point Lobatto (axial) + 2-point Gauss (bending); *gauss*: 5-point + 3-point Gauss. "
        "*energy err.*: max |E(t) − E(0)| over the run divided by max(|T| + |U| + |V|) (mostly the "
        "integrator's numerical dissipation).",
        "",
    ]

    # tables
    has_ref = bool(run.references)
    for problem in ("straight", "folded"):
        sel = _by(rows, problem=problem)
        if not sel:
            continue
        title = "Stepped straight beam, t = 0.6 s" if problem == "straight" else "Folded beam, t = 0.1 s"
        lines += [f"## {title}", ""]
        par = "H2 [m]" if problem == "straight" else "angle"
        header = ["method", "integr.", par, "n", "recovery", "ε left", "ε right", "ratio"]
        if has_ref:
            header += ["dev. left", "dev. right"]
        header += ["Newton it.", "halv.", "energy err.", "wall [s]"]
        body = []
        for r in sel:
            line = [
                SHORT[r["method"]],
                r["integration"],
                f"{r['H2']:g}" if problem == "straight" else f"{r['joint_angle']:+g}°",
                str(r["elements_per_member"]),
                r["recovery"],
                _e(r["strain_left"]),
                _e(r["strain_right"]),
                _r(r["ratio"]),
            ]
            if has_ref:
                line += [_p(r["deviation_left"]), _p(r["deviation_right"])]
            line += [
                str(r["newton_iterations"]),
                str(r["step_reductions"]),
                f"{r['energy_error']:.1e}",
                f"{r['wall_time_s']:.2f}",
            ]
            body.append(line)
        lines += [_table(header, body), ""]

    # references
    if has_ref:
        lines += _reference_section(run)

    # figures
    if run.figures:
        lines += ["## Figures", ""]
        for name, caption in run.figures:
            lines += [f"**{caption}**", "", f"![{caption}]({name})", ""]
    return "\n".join(lines) + "\n"
