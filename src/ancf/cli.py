"""The `ancf` command: run the analysis of a model file, and plot its results.

Exit codes: 0 success; 1 the solver failed; 2 bad model file, bad usage or unusable paths; 130
interrupted (Ctrl-C); 141 the output was closed early (`ancf run ... | head -1`: nothing more is
printed, as for SIGPIPE).

The imports at the top are light (no Numba, SciPy or NumPy: `ancf --help` and `ancf --version` are
quick); each command imports what it needs.
"""

import argparse
import json
import math
import os
import re
import shutil
import signal
import sys
import threading
import time
import uuid
import warnings
from contextlib import contextmanager, suppress
from dataclasses import replace
from pathlib import Path

from ancf import __version__
from ancf.errors import MechanismWarning, ModelError, SolverError, caused_by_ctrl_c
from ancf.sweep import add_parser as add_sweep_parser

DESCRIPTION = """\
ancf analyses planar frames of ANCF beams with rigid joints (slope discontinuities),
described in a TOML model file (format: docs/model-file.md, examples: examples/*.toml)."""

EPILOG = """\
examples:
  ancf run examples/stepped_beam.toml --out results/stepped
  ancf run examples/folded_beam.toml --out results/folded --t-end 0.1
  ancf plot results/stepped/results.h5 --out results/stepped/figures
  ancf animate results/stepped/results.h5 --out results/stepped/shape.gif
  ancf paper --out results/paper --quick
  ancf sweep examples/sweeps/folded_angles.toml --out results/folded_angles

exit codes: 0 success, 1 the solver failed, 2 bad model file or usage, 130 interrupted (Ctrl-C)

The first run compiles the kernels (up to a minute or so; 'ancf warm-up' does it ahead); later
runs load them from Numba's cache."""

RUN_HELP = """\
Run the analysis of MODEL (static, dynamic or modal, as its [analysis] table says) and write to DIR:
  results.h5    coordinates, energies, multipliers; strain, curvature, axial force and moment
                along every member at its sample points; every joint side; the modes (HDF5)
  summary.json  joint-side strains (force balance: the joint strain; kinematic: the element's
                own) at each output instant, the frequencies, and the run's statistics
  shape.pvd     VTK collection of vtk/shape_NNNN.vtp, one per output instant (open in ParaView);
                joints.pvd the joint sides' values, modes.pvd the mode shapes
Only these files are replaced, those of the earlier run that this one has not are deleted, and
every other file in DIR stays (figures, notes, the model file). They are moved in once complete: a
run killed before leaves the earlier results as they were, one killed while moving them in is
finished by the next run on DIR. A dynamic analysis that fails or is interrupted (Ctrl-C, exit
code 130) writes the output instants it reached, marked incomplete in summary.json. Two runs on
one DIR at a time: the second fails at once.

The first run of a kind of model (element types, banded or sparse solver, statics or dynamics)
compiles the kernels first, up to a minute or so, and says so; the time reported for the
analysis leaves that out (summary.json: statistics.wall_time_s the analysis, compile_time_s the
compiling)."""

WARM_UP_HELP = """\
Compile the kernels of the kinds of model a new user meets (beams in a chain, frames of beams, and
of beams and bars; statics and dynamics; the banded and the sparse solver) and store them in
Numba's cache, so that the first 'ancf run' does not spend a minute compiling. 'make' runs this
once at set-up. Where the cache is: next to ancf's sources, or, if that is not writable and
NUMBA_CACHE_DIR is not set, in $XDG_CACHE_HOME/ancf (~/.cache/ancf)."""

COMPILING = "ancf: compiling the kernels for this kind of model (first run only; up to a minute or so) ..."


MAX_PRINTED_INSTANTS = 5


class UsageError(Exception):
    """A problem with the command line or the paths given (exit code 2)."""


class Stopped(Exception):
    """A run that ended before its analysis did: the message says why and what was written."""

    def __init__(self, message: str, exit_code: int):
        super().__init__(message)
        self.exit_code = exit_code


INTERRUPTED = "interrupted"

# What `ancf run` keeps in --out besides its results: all named .ancf-*, hidden, and never a user's.
LOCK = ".ancf-lock"  # holds the flock of the run writing --out, and its pid
STAGING = ".ancf-new-"  # + a random suffix: a run's results while they are written
READY = ".ancf-ready"  # complete results being moved in (a run killed then: the next one finishes)
SUMMARY = "summary.json"  # written last; its "files" are the manifest of what `ancf run` wrote


def _is_ancf_entry(path: Path) -> bool:
    """Whether path is one of the hidden entries above (left by a killed run, perhaps)."""
    return path.name.startswith(".ancf-")


def _check_output_dir(out: Path) -> None:
    """Refuse a file, or a directory that `ancf run` did not write with anything in it but .ancf-* entries."""
    from ancf.io.results import is_results_dir

    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    if not out.is_dir() or is_results_dir(out) or (out / READY).is_dir():
        return
    if any(not _is_ancf_entry(p) for p in out.iterdir()):
        raise UsageError(
            f"--out {out}: the directory is not empty and was not written by 'ancf run' (it has no ancf "
            "summary.json); choose a new or an earlier results directory"
        )


@contextmanager
def _locked(out: Path, shown: Path):
    """Create the directory out if needed and hold its lock for the run: another run on it fails at
    once (the lock is a flock, so a killed run holds it no longer).

    The lock file is removed while it is still locked: a run that opened it just before then finds,
    once it has the lock, that the path no longer names its file, and locks the new one instead."""
    import fcntl

    path = out / LOCK
    while True:
        try:
            out.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise UsageError(
                f"--out {shown}: cannot create the directory or write in it ({err.strerror or err})"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise UsageError(f"{shown} is being written by another ancf run (pid {pid})") from None
        if path.exists() and os.path.samestat(os.fstat(fd), path.stat()):
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield
    finally:
        path.unlink(missing_ok=True)
        os.close(fd)


def _manifest(directory: Path) -> list[str]:
    """The files (paths relative to directory) that `ancf run` wrote there, from its summary.json;
    none if it has none (or is older than the manifest), never a path outside directory."""
    try:
        files = json.loads((directory / SUMMARY).read_text(encoding="utf-8")).get("files", [])
    except (OSError, ValueError, AttributeError):
        return []
    return [f for f in files if isinstance(f, str) and not Path(f).is_absolute() and ".." not in Path(f).parts]


def _files_in(directory: Path) -> list[str]:
    """Every file under directory, as a path relative to it."""
    return sorted(p.relative_to(directory).as_posix() for p in directory.rglob("*") if p.is_file())


def _install(ready: Path, out: Path) -> None:
    """Move the complete results in `ready` into out: delete the files of the earlier run that the new
    one has not, replace the others, summary.json last (until then it is the earlier run's manifest,
    so that these steps can be repeated after a kill), then remove `ready`. Other files stay."""
    if (ready / SUMMARY).exists():  # else all was moved and only `ready` itself is left
        new = _manifest(ready)
        for name in set(_manifest(out)) - set(new):
            (out / name).unlink(missing_ok=True)
        for name in sorted(new, key=lambda name: name == SUMMARY):
            if (ready / name).exists():
                (out / name).parent.mkdir(parents=True, exist_ok=True)
                os.replace(ready / name, out / name)
    shutil.rmtree(ready)


def _recover(out: Path) -> None:
    """Finish what a killed run left in out: install its results if they were complete, delete
    those it was still writing."""
    if (out / READY).is_dir():
        _install(out / READY, out)
    for staging in out.glob(f"{STAGING}*"):
        shutil.rmtree(staging)


@contextmanager
def _interrupts_ignored():
    """Ignore Ctrl-C while the results are written and moved in, which takes a moment: a second Ctrl-C
    would lose the partial results that an interrupted run writes, and one while they are moved in
    would leave a mix of old and new files until the next run."""
    if threading.current_thread() is not threading.main_thread():  # where signals are never handled
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _write_results(results, model, out: Path, incomplete: str | None, warnings: list[str]) -> None:
    """Write the results into a hidden directory in out, then, when they are complete, rename it
    to .ancf-ready (the point from which the new results count) and move them in."""
    from ancf.io import write_hdf5, write_summary, write_vtk

    with _interrupts_ignored():
        staging = out / f"{STAGING}{uuid.uuid4().hex[:12]}"
        staging.mkdir()
        try:
            write_hdf5(results, model, staging / "results.h5")
            write_vtk(results, staging)
            files = [*_files_in(staging), SUMMARY]
            write_summary(results, model, staging / SUMMARY, files=files, incomplete=incomplete, warnings=warnings)
            os.replace(staging, out / READY)
            _install(out / READY, out)
        finally:
            shutil.rmtree(staging, ignore_errors=True)


def _compiling(quiet: bool):
    """The callback of a CompileWatch: say, in one line, that Numba is compiling (and why every run, if so)."""
    if quiet:
        return None

    def notice():
        from ancf import compile_cache

        if compile_cache.NOTICE:  # no cache to keep them in
            print(f"ancf: {compile_cache.NOTICE}; compiling them now (up to a minute or so) ...", file=sys.stderr)
        else:
            print(COMPILING, file=sys.stderr, flush=True)

    return notice


def _solve(model, quiet: bool, watch, out: Path, resume: bool = False, checkpoint_every: float = 60.0):
    """Run the model's analysis: (Results at its output instants, None), or for a dynamic analysis
    that stopped early (the Results up to then or None, Stopped saying why).

    The kernels are compiled (or loaded from the cache) first, by a warm-up on the same structure
    (ancf.warm_up.warm_up_for), so that the time of the analysis leaves compiling out; what
    Numba still compiles during the analysis is taken off its time too."""
    from ancf.io.checkpoint import checkpoint_path, load_checkpoint, save_checkpoint
    from ancf.io.results import Results
    from ancf.warm_up import warm_up_for

    system, analysis = model.system, model.analysis
    warm_up_for(system, analysis)
    compiled, start = watch.seconds, time.perf_counter()

    def timed(results):
        results.statistics["wall_time_s"] = time.perf_counter() - start - watch.compiled_since(compiled)
        return results

    if analysis.kind != "dynamic":
        return timed(model.solve()), None
    shown = not quiet and sys.stderr.isatty()
    saved = checkpoint_path(out)
    try:
        with _ctrl_c_as_keyboard_interrupt():
            results = model.solve(
                progress=_progress(analysis.t_end) if shown else None,
                checkpoint=lambda state: save_checkpoint(saved, model.source, state),
                checkpoint_seconds=checkpoint_every,
                resume=load_checkpoint(saved, model.source) if resume else None,
            )
        saved.unlink(missing_ok=True)  # the run is whole: nothing to resume
    except (SolverError, KeyboardInterrupt) as err:
        kept = getattr(err, "trajectory", None)  # solve_dynamic keeps the output reached (SolverError, Interrupted)
        partial = timed(Results.from_trajectory(kept)) if kept is not None and len(kept.t) else None
        return partial, _stopped(err)
    finally:
        if shown:
            print(file=sys.stderr)
    return timed(results), None


@contextmanager
def _ctrl_c_as_keyboard_interrupt():
    """Let a Ctrl-C come out as KeyboardInterrupt also when Numba turned it into SystemErrors (when
    it arrived in Python code that a compiled function called)."""
    try:
        yield
    except SystemError as err:
        if not caused_by_ctrl_c(err):
            raise
        raise KeyboardInterrupt from None


def _progress(t_end: float):
    """The progress display of a dynamic run at a terminal: t of t_end."""

    def progress(t):
        print(f"\r  t = {t:.4g} s of {t_end:g} s", end="", file=sys.stderr, flush=True)

    return progress


def _stopped(err: BaseException) -> "Stopped":
    """Why a run stopped early, for its message and exit code: the solver failed (1) or Ctrl-C (130)."""
    if isinstance(err, KeyboardInterrupt):
        return Stopped(INTERRUPTED, 130)
    message = re.sub(r"\s*Output instants kept in err\.trajectory: \d+\.?$", "", str(err)).rstrip(".")
    return Stopped(f"solver failed: {message}", 1)


def _statistics(results) -> str:
    st = results.statistics
    if results.kind == "modal":
        work = f"{st['modes']} modes"
        if "load_steps" in st:
            work += f" about the equilibrium after {st['load_steps']} load steps"
    elif results.kind == "static":
        work = f"{st['load_steps']} load steps, {st['newton_iterations']} Newton iterations"
    else:
        work = f"{st['steps']} steps, {st['newton_iterations']} Newton iterations"
        work += f", {st['step_reductions']} step halvings"
        if st.get("step_reductions_why"):
            work += f" ({st['step_reductions_why']})"
    return f"{results.kind} analysis, {work}, {st['wall_time_s']:.3g} s"


def _print_summary(model, results, out: Path) -> None:
    """Statistics, the frequencies of a modal analysis and the joint strains, at the output instants
    or, if there are many, at the last one."""
    print(f"{model.name}: {_statistics(results)}")
    compile_time = results.statistics.get("compile_time_s", 0.0)
    if compile_time > 0.0:
        from ancf import compile_cache

        kept = "not cached: no writable cache directory" if compile_cache.NOTICE else "cached for later runs"
        print(f"  compiling the kernels first: {compile_time:.3g} s (not in the time above; {kept})")
    solver = model.system.linear_solver()
    print(f"  linear solver: {solver.describe()} ({solver.reason})")
    if results.modes is not None:
        about = "the reference state" if results.modes.about is None else "the static equilibrium"
        print(f"modes about {about}:")
        for k, (f, w) in enumerate(zip(results.modes.frequency, results.modes.omega), start=1):
            print(f"  mode {k:2d}  {f:12.6g} Hz  {w:12.6g} rad/s")
    shown = range(len(results.t)) if len(results.t) <= MAX_PRINTED_INSTANTS else [len(results.t) - 1]
    if results.modes is not None and results.modes.about is None:
        shown = []  # the undeformed reference: no joint strains to show
    any_sides = False
    for i in shown:
        t, sides = results.t[i], results.sides.at(i)
        when = f"t = {t:g} s" if results.kind == "dynamic" else f"load factor {t:g}"
        if sides:
            any_sides = True
            print(f"{when}, joint strains:\n  {'':<38s} {'kinematic':>13s}  {'force balance':>13s}")
        for d in sides:
            where = f"joint {d.joint} ({', '.join(f'{x:g}' for x in d.xy)}) {d.member} {d.end}"
            print(f"  {where:<38s} {d.strain:13.5e}  {d.force_strain:13.5e}")
    if any_sides:
        print(
            "  the joint strain is the force-balance one (from the joint's equilibrium, right for every\n"
            "  method); the kinematic one is the element's own strain at its end, shown for comparison"
        )
    manifest = json.loads((out / SUMMARY).read_text(encoding="utf-8"))["files"]  # what was written
    files = ", ".join(f for f in manifest if "/" not in f)
    print(f"wrote {out}/: {files} ({len(results.t)} output instants)")


def _what_was_written(partial, kind: str, out: Path, existed: bool) -> str:
    """The end of the message of a run that stopped early: what it wrote to out, or why nothing."""
    if partial is not None:
        instants = f"{len(partial.t)} output instant" + ("s" if len(partial.t) > 1 else "")
        marked = '"complete": false in summary.json'
        return f"Wrote the {instants} up to t = {partial.t[-1]:g} s to {out}/, marked incomplete ({marked})"
    why = "no output instant was reached" if kind == "dynamic" else f"a {kind} analysis has no partial results"
    where = f"the earlier {out} is left as it was" if existed else f"{out} was not created"
    return f"No results were written ({why}); {where}"


def _solve_and_write(model, args, watch, out: Path, told: list[str]):
    """Run the analysis and write to out what it computed, if anything, with the warnings about the
    model and its results: (Results or None, Stopped or None)."""
    from ancf.plausibility import plausibility_warnings

    if args.resume and model.analysis.kind != "dynamic":
        raise UsageError(f"--resume: {model.path} describes a {model.analysis.kind} analysis; only dynamic ones resume")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MechanismWarning)
        try:
            with _ctrl_c_as_keyboard_interrupt():
                results, stopped = _solve(model, args.quiet, watch, out, args.resume, args.checkpoint_every)
        except (SolverError, KeyboardInterrupt) as err:  # a static or modal analysis keeps nothing
            results, stopped = None, _stopped(err)
        except ValueError as err:  # the model's (its start, its supports), or with --resume a checkpoint of another run
            if args.resume and not isinstance(err, ModelError):
                raise UsageError(f"--resume: {err}") from None
            raise ModelError(str(err)) from None
    for w in caught:  # a free motion is told like the model's warnings, the others as they came
        if issubclass(w.category, MechanismWarning):
            told = told + [f"{model.path}: {w.message}"]
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if results is not None:
        rho_inf = model.analysis.integrator.rho_inf if model.analysis.kind == "dynamic" else None
        told = told + plausibility_warnings(results, rho_inf)
    for warning in told:
        print(f"ancf: warning: {warning}", file=sys.stderr)
    if results is not None:
        results.statistics["compile_time_s"] = watch.seconds
        _write_results(results, model, out, None if stopped is None else str(stopped), told)
    return results, stopped


def run(args) -> int:
    """`ancf run`: read, compile, solve, write into a hidden directory in --out, then move the files in."""
    from ancf.compile_cache import CompileWatch

    with CompileWatch(on_first=_compiling(args.quiet)) as watch:
        return _run(args, watch)


def _remove_if_new(target: Path, existed: bool) -> None:
    """Remove the --out directory if this run created it and wrote nothing into it."""
    if not existed:
        with suppress(OSError):
            target.rmdir()


def _run(args, watch) -> int:
    from ancf.io import read_model

    try:
        import h5py  # noqa: F401
    except ImportError:
        raise UsageError("'ancf run' writes HDF5 with h5py, which is not installed: pip install 'ancf[io]'") from None
    out = Path(args.out)
    _check_output_dir(out)
    with warnings.catch_warnings(record=True) as caught:  # told on stderr and in summary.json
        warnings.simplefilter("always", UserWarning)  # the geometry's, a moment's along a cable, ...
        model = read_model(args.model)
    told = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    if args.t_end is not None:
        if model.analysis.kind != "dynamic":
            raise UsageError(f"--t-end: {model.path} describes a static analysis; --t-end is for dynamic ones")
        if not 0 < args.t_end < math.inf:
            raise UsageError(f"--t-end must be a positive number of seconds, got {args.t_end}")
        model = replace(model, analysis=model.analysis.until(args.t_end))
    target = out.resolve()
    existed = target.exists()
    try:
        with _locked(target, out):
            try:
                _recover(target)
            except OSError as err:
                raise UsageError(f"--out {out}: cannot finish what a killed run left there ({err})") from None
            try:
                results, stopped = _solve_and_write(model, args, watch, target, told)
            except ModelError as err:
                raise ModelError(f"{model.path}: {err}") from None
            except OSError as err:
                raise UsageError(f"--out {out}: cannot write the results ({err})") from None
    except ModelError:  # refused as its analysis started (its start, its supports): nothing was written
        _remove_if_new(target, existed)
        raise
    if stopped is not None:
        if results is None:
            _remove_if_new(target, existed)
        written = _what_was_written(results, model.analysis.kind, out, existed)
        raise Stopped(f"{stopped}. {written}", stopped.exit_code)
    if not args.quiet:
        _print_summary(model, results, out)
    return 0


def warm_up_command(args) -> int:
    """`ancf warm-up`: compile the kernels of the common kinds of model into Numba's cache."""
    from ancf.compile_cache import CompileWatch
    from ancf.warm_up import warm_up_common

    def report(description, seconds):
        if not args.quiet:
            print(f"  {description}: {seconds:.3g} s", flush=True)

    with CompileWatch(on_first=_compiling(args.quiet)) as watch:
        warm_up_common(report)
    if not args.quiet:
        from ancf import compile_cache

        where = os.environ.get("NUMBA_CACHE_DIR") or "the __pycache__ directories of ancf's sources"
        if compile_cache.NOTICE:
            print(f"ancf warm-up: compiled the kernels in {watch.seconds:.3g} s, but they are not cached")
        elif watch.count:
            print(f"ancf warm-up: compiled the kernels in {watch.seconds:.3g} s; cached in {where}")
        else:
            print(f"ancf warm-up: the kernels were cached already, in {where}")
    return 0


def _matplotlib_for(command: str) -> None:
    """Matplotlib without a display (files only), or a usage error saying how to install it."""
    try:
        import matplotlib

        matplotlib.use("Agg")
    except ImportError:
        raise UsageError(
            f"'ancf {command}' needs matplotlib, which is not installed: pip install 'ancf[plot]'"
        ) from None


def _check_scale(scale: float) -> None:
    """Refuse a --scale of plot or animate that is no finite number (it drew nothing, or failed in matplotlib)."""
    if not math.isfinite(scale):
        raise UsageError(f"--scale must be a finite number, got {scale}")


def plot(args) -> int:
    """`ancf plot`: figures of a results.h5 file."""
    _check_scale(args.scale)
    _matplotlib_for("plot")
    from ancf.io.figures import write_figures

    try:
        written = write_figures(Path(args.results), Path(args.out), scale=args.scale)
    except ValueError as err:
        raise UsageError(err) from None
    except OSError as err:
        raise UsageError(f"--out {args.out}: cannot write the figures there ({err.strerror or err})") from None
    print(f"wrote {', '.join(str(p) for p in written)}")
    return 0


def animate_command(args) -> int:
    """`ancf animate`: a GIF or MP4 of a results.h5 file's deformed shape over time (or its modes)."""
    _check_scale(args.scale)
    _matplotlib_for("animate")
    from ancf.io.animation import animate

    if args.fps <= 0 or args.max_frames <= 0:
        raise UsageError(f"--fps and --max-frames must be positive, got {args.fps} and {args.max_frames}")
    try:
        written = animate(
            Path(args.results), Path(args.out), scale=args.scale, fps=args.fps, max_frames=args.max_frames
        )
    except ValueError as err:
        raise UsageError(err) from None
    except OSError as err:
        raise UsageError(f"{args.out}: cannot write the animation ({err.strerror or err})") from None
    print(f"wrote {written}")
    return 0


def paper(args) -> int:
    """Reproduce the reference study: joint_strains.csv, figures and report.md in args.out."""
    from ancf.studies.paper2019 import run_paper

    if args.scheduler is not None:
        from ancf.sweep.run import MissingDependency, require_dependencies

        try:
            require_dependencies()
        except MissingDependency as err:
            raise UsageError(f"--scheduler: {err}") from None
    try:
        run = run_paper(
            args.out, quick=args.quick, progress=not args.quiet, workers=args.workers, scheduler=args.scheduler
        )
    except OSError as err:  # a scheduler that cannot be reached
        raise UsageError(err) from None
    failed = [r for r in run.results if not r.completed]
    for r in failed:
        print(f"ancf: run did not complete: {r}", file=sys.stderr)
    return 1 if failed else 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ancf", description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"ancf {__version__}")
    commands = parser.add_subparsers(title="commands", metavar="COMMAND", required=True)
    p = commands.add_parser(
        "run",
        help="run the analysis of a model file and write results to a directory",
        description=RUN_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("model", metavar="MODEL", help="the model file (TOML)")
    p.add_argument(
        "--out",
        metavar="DIR",
        required=True,
        help="results directory: new, empty, or from an earlier 'ancf run' (its files of that run are replaced)",
    )
    p.add_argument(
        "--t-end",
        type=float,
        metavar="T",
        help="dynamic analyses: stop at T seconds instead of the file's t_end (output instants after T are "
        "dropped, T is added); for quick checks",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="dynamic analyses: go on from the checkpoint that a killed or interrupted run on the same --out left "
        "(the same model file and options); the results are those of a run that was never stopped",
    )
    p.add_argument(
        "--checkpoint-every",
        type=float,
        default=60.0,
        metavar="SECONDS",
        help="dynamic analyses: save a checkpoint in DIR this often (wall time, default 60 s)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors and warnings")
    p.set_defaults(command=run)
    p = commands.add_parser(
        "plot",
        help="make figures (strain along members, deformed shape, energies) from a results.h5",
        description="Make PNG figures from the results.h5 that 'ancf run' wrote: strain and curvature along every "
        "member, the deformed shape, and (dynamic analyses) the energies over time.",
    )
    p.add_argument("results", metavar="RESULTS", help="results.h5 written by 'ancf run'")
    p.add_argument("--out", metavar="DIR", required=True, help="directory for the PNG files (created if needed)")
    p.add_argument("--scale", type=float, default=1.0, help="magnify displacements in the shape plot (default 1)")
    p.set_defaults(command=plot)
    p = commands.add_parser(
        "animate",
        help="animate the deformed shape over time (or the mode shapes) of a results.h5, as GIF or MP4",
        description="Write an animation of the results.h5 that 'ancf run' wrote: the deformed shape at the output "
        "instants (dynamic and static analyses) or each mode swinging in turn (modal analyses). The suffix of "
        "--out chooses the format: .gif (Pillow) or .mp4 (ffmpeg, if installed).",
    )
    p.add_argument("results", metavar="RESULTS", help="results.h5 written by 'ancf run'")
    p.add_argument("--out", metavar="FILE", required=True, help="the animation, .gif or .mp4")
    p.add_argument("--scale", type=float, default=1.0, help="magnify displacements (default 1)")
    p.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")
    p.add_argument("--max-frames", type=int, default=300, help="at most this many output instants (default 300)")
    p.set_defaults(command=animate_command)
    p = commands.add_parser(
        "paper",
        help="reproduce the reference study's two benchmark problems: CSV table, figures, report",
        description="Run the stepped straight beam and the folded beam of the reference study (Zhang & Cheng "
        "2019) with both joint methods and both axial integration rules, recover the joint strains both "
        "kinematically and from the joint's force balance, converge a reference for every case, and write "
        "joint_strains.csv, the figures and report.md to DIR (replaced only when the run has finished).",
    )
    p.add_argument("--out", metavar="DIR", default="results/paper", help="output directory (default results/paper)")
    p.add_argument("--quick", action="store_true", help="skip the converged references (a few minutes)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the study's runs on the Dask cluster at ADDRESS (tcp://host:8786), or 'local' for a LocalCluster "
        "of --workers processes (needs the sweep extra); the results are the same as without",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress display")
    p.set_defaults(command=paper)
    p = commands.add_parser(
        "warm-up",
        help="compile the kernels ahead (otherwise the first run does it, up to a minute or so)",
        description=WARM_UP_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(command=warm_up_command)
    add_sweep_parser(commands)
    return parser


def _main(argv) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.command(args)
    except (ModelError, UsageError) as err:
        print(f"ancf: error: {err}", file=sys.stderr)
        return 2
    except SolverError as err:
        print(f"ancf: solver failed: {err}", file=sys.stderr)
        return 1
    except Stopped as err:
        print(f"ancf: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"ancf: {INTERRUPTED}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader has gone: main() stops quietly
        raise
    except Exception as err:  # a bug of ours: one line, and the traceback on request
        if os.environ.get("ANCF_TRACEBACK"):
            raise
        print(
            f"ancf: internal error: {type(err).__name__}: {err} (a bug in ancf: please report it with the "
            "command; ANCF_TRACEBACK=1 shows where it happened)",
            file=sys.stderr,
        )
        return 1


def _discard_stdout() -> None:
    """Point the standard output at /dev/null: what is still buffered for a closed pipe goes nowhere
    (instead of a BrokenPipeError when Python flushes it at exit)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def main(argv=None) -> int:
    """Entry point of the `ancf` command; returns the exit code."""
    try:
        try:
            return _main(argv)
        finally:
            sys.stdout.flush()  # here, not at exit, so that a closed pipe is seen here
    except BrokenPipeError:  # the reader has gone (`ancf ... | head -1`): stop quietly, as for SIGPIPE
        _discard_stdout()
        return 141


if __name__ == "__main__":
    sys.exit(main())
