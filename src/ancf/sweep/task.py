"""One run of a sweep, as a Dask worker runs it: model text in, a row of numbers out.

A task carries the model file's text (the base with the run's parameters applied), never a
System: a worker reads it with ancf.io.read_model, which checks everything, runs the analysis its
[analysis] table asks for, and sends back only the collected numbers (and, if asked, the bytes of
its results.h5). Any failure becomes the row's `error`: a sweep never loses a run to one.
"""

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from ancf.sweep.collect import Collect, collected_values

_WARMED_UP: set[tuple] = set()  # the kinds of model whose kernels this worker process has compiled or loaded


@dataclass(frozen=True)
class Task:
    """One run: its number, the base model file's name (for messages), the model's TOML text, the
    parameter values applied to it (key path -> value), what to collect, and whether to send
    back its results.h5."""

    run: int
    file_name: str
    model_text: str
    parameters: dict
    collect: Collect
    keep_results: bool = False


@dataclass(frozen=True)
class Outcome:
    """What comes back from a task: the row (collected values, `error`, `task_time_s`) and the
    bytes of its results.h5 (None unless kept)."""

    run: int
    row: dict
    results_h5: bytes | None = None


def run_task(task: Task) -> Outcome:
    """Read, solve and collect one run; any exception is caught into the row's `error`."""
    start = time.perf_counter()
    row: dict = {}
    results_h5 = None
    try:
        with tempfile.TemporaryDirectory(prefix="ancf-sweep-") as tmp:
            model = _read_model_text(task, Path(tmp))
            results = _solve(model)
            row = collected_values(results, task.collect)
            if task.keep_results:
                results_h5 = _results_file_bytes(results, Path(tmp))
        error = None
    except Exception as err:  # whatever fails, the sweep keeps the run as a row
        error = describe_error(err)
    row.update(task_time_s=time.perf_counter() - start, error=error)
    return Outcome(task.run, row, results_h5)


def describe_error(err: BaseException) -> str:
    """A one-line message for a run's `error` column."""
    from ancf.errors import ModelError, SolverError

    if isinstance(err, ModelError):
        message = str(err)
    elif isinstance(err, SolverError):
        message = f"solver failed: {err}"
    else:
        message = f"{type(err).__name__}: {err}"
    return " ".join(message.split())


def _read_model_text(task: Task, directory: Path):
    """ancf.io.read_model on the task's text, written under the base file's name; its messages
    name that file, not the temporary one."""
    from ancf.errors import ModelError
    from ancf.io import read_model

    path = directory / task.file_name
    path.write_text(task.model_text, encoding="utf-8")
    try:
        return read_model(path)
    except ModelError as err:
        raise ModelError(str(err).replace(str(path), task.file_name)) from None


def _warm_up_once(model) -> None:
    """Compile (or load from Numba's cache) the kernels of this kind of model, once per worker
    process: later runs of the same kind find them in memory."""
    from ancf.warm_up import warm_up_for

    system, analysis = model.system, model.analysis
    if analysis.kind == "modal" and analysis.about == "reference":
        return  # no Newton solve: nothing to warm up
    key = (
        analysis.kind,
        system.integration,
        tuple(group.element_type.name for group in system.mesh.groups),
        frozenset(joint.method for joint in system.cmap.joints),
        type(system.linear_solver()).__name__,
    )
    if key in _WARMED_UP:
        return
    warm_up_for(system, analysis)
    _WARMED_UP.add(key)


def _solve(model):
    """Run the analysis the model's [analysis] table asks for (as `ancf run` does) and return its
    Results; the statistics' wall_time_s leaves out compiling, compile_time_s is that."""
    from ancf.compile_cache import CompileWatch

    with CompileWatch() as watch:
        _warm_up_once(model)
        compiled, start = watch.seconds, time.perf_counter()
        results = model.solve()
        results.statistics["wall_time_s"] = time.perf_counter() - start - watch.compiled_since(compiled)
    results.statistics["compile_time_s"] = watch.seconds
    return results


def _results_file_bytes(results, directory: Path) -> bytes:
    """The run's results.h5 (ancf.save), as bytes to send back: the workers of a cluster need not
    share a file system with the command."""
    import ancf

    return ancf.save(results, directory / "results.h5").read_bytes()
