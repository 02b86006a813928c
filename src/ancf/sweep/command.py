"""The `ancf sweep` command: add_parser adds it to the `ancf` command's subcommands."""

import argparse
import sys

SWEEP_HELP = """\
Run every combination of the parameters that the sweep file SWEEP varies in its base model file,
as tasks on Dask, and write one table with a row per run to DIR (format: docs/sweep.md):
  runs.parquet, runs.csv   run, the parameters (a column per key path), the collected quantities,
                           task_time_s, error (empty if the run succeeded)
  results/run-NNNN.h5      each run's results (with --keep-results)
By default a LocalCluster of one single-threaded worker process per core is started, and stopped
at the end; --scheduler runs the sweep on an existing cluster instead (its workers need ancf).
Running the same command again skips the runs already in DIR's table (matched by their
parameters' values): an interrupted sweep goes on where it stopped, an extended one runs the new
combinations only.

exit codes: 0 every run succeeded, 1 some run failed (its row has the error), 2 bad sweep file or
usage, 130 interrupted (the runs done are in the table)"""


def add_parser(commands) -> argparse.ArgumentParser:
    """Add the `sweep` subcommand to an argparse subparsers object; its `command` default runs it."""
    p = commands.add_parser(
        "sweep",
        help="run a parameter study of a model file on Dask: a table with a row per run",
        description=SWEEP_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("sweep", metavar="SWEEP", help="the sweep file (TOML)")
    p.add_argument("--out", metavar="DIR", required=True, help="output directory (created if needed)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    p.add_argument(
        "--workers", type=int, metavar="N", help="worker processes of the LocalCluster (default: one per core)"
    )
    p.add_argument("--keep-results", action="store_true", help="also write each run's results.h5 to DIR/results/")
    p.add_argument("--retry-failed", action="store_true", help="run again the runs whose row in DIR has an error")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(command=sweep_command)
    return p


def sweep_command(args) -> int:
    """`ancf sweep`: run the sweep and say where its table is; the exit code."""
    from ancf.errors import ModelError
    from ancf.sweep.run import MissingDependency, UsageError, run_sweep

    try:
        table = run_sweep(
            args.sweep,
            args.out,
            args.scheduler,
            args.workers,
            keep_results=args.keep_results,
            retry_failed=args.retry_failed,
            progress=not args.quiet,
        )
    except (ModelError, UsageError, MissingDependency, OSError) as err:
        print(f"ancf: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ancf: interrupted; the runs done are in {args.out}/runs.parquet (run again to go on)", file=sys.stderr)
        return 130
    failed = int(table["error"].notna().sum())
    if not args.quiet:
        print(f"{args.sweep}: {len(table)} runs, {failed} failed; wrote {args.out}/runs.parquet and runs.csv")
        for row in table[table["error"].notna()].head(5).itertuples():
            print(f"  run {row.run}: {row.error}", file=sys.stderr)
    return 1 if failed else 0
