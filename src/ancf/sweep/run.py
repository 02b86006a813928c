"""run_sweep: a sweep's runs on Dask, into one table (and, if asked, every run's results.h5).

The runs already in the output directory's table (matched by their parameters' values) are
skipped, so running the same sweep again goes on where it stopped; the table is rewritten every
FLUSH_SECONDS while the runs come back, and at the end, also when the sweep is interrupted.
"""

import sys
import time
from pathlib import Path

from ancf.sweep.spec import Sweep, read_sweep
from ancf.sweep.table import (
    as_frame,
    read_table,
    results_file,
    run_key,
    table_value,
    write_results_file,
    write_table,
)
from ancf.sweep.task import Outcome, Task, describe_error, run_task

FLUSH_SECONDS = 10.0
NEEDED = {  # module: the package that has it
    "dask": "dask[distributed]",
    "distributed": "dask[distributed]",
    "pandas": "pandas",
    "pyarrow": "pyarrow",
    "tomli_w": "tomli-w",
}


class UsageError(ValueError):
    """A problem with the arguments of a sweep (the output directory, the cluster, the options)."""


class MissingDependency(ImportError):
    """ancf's `sweep` extra is not installed."""


def require_dependencies(keep_results: bool = False) -> None:
    """Raise MissingDependency naming what is missing and the extra to install."""
    import importlib.util

    needed = NEEDED | ({"h5py": "h5py"} if keep_results else {})
    missing = dict.fromkeys(package for module, package in needed.items() if importlib.util.find_spec(module) is None)
    if missing:
        extras = "ancf[sweep,io]" if "h5py" in missing else "ancf[sweep]"
        raise MissingDependency(f"ancf sweeps need {', '.join(missing)}, not installed: pip install '{extras}'")


def run_sweep(
    sweep,
    out=None,
    scheduler: str | None = None,
    workers: int | None = None,
    *,
    keep_results: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
):
    """Run a sweep (a sweep file's path, a dict of the same keys, or a Sweep) on Dask and return
    its table as a pandas DataFrame, one row per run.

    out: the output directory (None: nothing is written): runs.parquet and runs.csv, and with
    keep_results every run's results/run-NNNN.h5; the runs already in its table are skipped
    (retry_failed: except those with an error). scheduler: the address of a running Dask
    scheduler; else a LocalCluster of `workers` processes (default one per core) is started
    and stopped. progress: the runs done and an estimate of the time left, on stderr."""
    require_dependencies(keep_results)
    if not isinstance(sweep, Sweep):
        sweep = read_sweep(sweep)
    out = None if out is None else Path(out)
    _check_arguments(out, scheduler, workers, keep_results)
    rows, parameters = _earlier_rows(out, sweep)
    tasks = _tasks_to_run(sweep, rows, parameters, out, keep_results, retry_failed)
    again = {task.run for task in tasks}  # earlier runs run again replace their rows
    rows = [row for row in rows if row["run"] not in again]
    if tasks:
        _run_tasks(tasks, rows, parameters, out, scheduler, workers, sweep, progress)
    elif progress:
        _say(f"{sweep.source}: all {len(sweep.runs)} runs are in {out / 'runs.parquet'} already")
    return as_frame(rows, parameters) if out is None else write_table(rows, parameters, out)


def _check_arguments(out: Path | None, scheduler, workers, keep_results: bool) -> None:
    if out is not None and out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    if out is None and keep_results:
        raise UsageError("keep_results needs an output directory (out)")
    if workers is not None and scheduler is not None:
        raise UsageError("--workers is for the LocalCluster; the cluster at --scheduler has its own workers")
    if workers is not None and workers < 1:
        raise UsageError(f"--workers must be at least 1, got {workers}")


def _earlier_rows(out: Path | None, sweep: Sweep) -> tuple[list[dict], tuple[str, ...]]:
    """The rows of the table in out and the key paths of both its and this sweep's parameters."""
    if out is None:
        return [], sweep.parameters
    try:
        rows, earlier = read_table(out)
    except ValueError as err:
        raise UsageError(err) from None
    return rows, tuple(dict.fromkeys([*earlier, *sweep.parameters]))


def _tasks_to_run(sweep: Sweep, rows, parameters, out, keep_results: bool, retry_failed: bool) -> list[Task]:
    """A task for each run of the sweep not yet in the table (or there with an error, if
    retry_failed; or without its results file, if keep_results): the run keeps its number if it
    has one, new runs are numbered on from the largest."""
    done = {run_key(parameters, row): row for row in rows}
    next_run = max((row["run"] for row in rows), default=-1) + 1
    tasks = []
    for values in sweep.runs:
        row = done.get(run_key(parameters, {path: table_value(v) for path, v in values.items()}))
        if row is not None:
            failed = row["error"] is not None
            missing = keep_results and not failed and not results_file(out, row["run"]).exists()
            if not (failed and retry_failed or missing):
                continue
        run = next_run if row is None else row["run"]
        next_run += row is None
        tasks.append(Task(run, sweep.base.name, sweep.model_text(values), values, sweep.collect, keep_results))
    return tasks


def _run_tasks(tasks: list[Task], rows: list[dict], parameters, out, scheduler, workers, sweep, progress) -> None:
    """Submit the tasks to Dask and add a row to rows for each as it comes back (a task that
    Dask itself could not run, say its worker died, is a row with that error); write the table
    now and then, and when stopped early, by Ctrl-C or anything (run_sweep writes the last)."""
    from dask.distributed import as_completed

    from ancf.sweep.cluster import dask_client
    from ancf.sweep.progress import Progress

    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    with dask_client(scheduler, workers) as (client, where):
        if progress:
            earlier = len(sweep.runs) - len(tasks)
            runs = f"{len(tasks)} run" + ("s" if len(tasks) > 1 else "")
            _say(f"{sweep.source}: {runs} ({earlier} done earlier) {where}")
        shown = Progress(len(tasks), progress)
        futures = {client.submit(run_task, task, pure=False): task for task in tasks}
        flushed = time.perf_counter()
        try:
            for future in as_completed(futures):
                task = futures.pop(future)
                try:
                    outcome = future.result()
                except Exception as err:  # the task never ran to its end: its worker died, say
                    outcome = Outcome(task.run, {"task_time_s": float("nan"), "error": describe_error(err)})
                if outcome.results_h5 is not None:
                    write_results_file(out, outcome.run, outcome.results_h5)
                values = {path: table_value(task.parameters.get(path)) for path in parameters}
                rows.append({"run": task.run, **values, **outcome.row})
                shown.update(failed=outcome.row["error"] is not None)
                if out is not None and time.perf_counter() - flushed > FLUSH_SECONDS:
                    write_table(rows, parameters, out)
                    flushed = time.perf_counter()
        except BaseException:  # Ctrl-C, say: keep what came back
            client.cancel(list(futures))
            if out is not None:
                write_table(rows, parameters, out)
            raise


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)
