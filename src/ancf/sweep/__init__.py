"""Parameter studies: a sweep file varies key paths of a base model file; every run is a Dask
task, and the results come back as one table (docs/sweep.md).

    ancf sweep SWEEP.toml --out DIR [--scheduler ADDRESS] [--workers N] [--keep-results]

    from ancf.sweep import run_sweep
    table = run_sweep("examples/sweeps/folded_angles.toml")  # a pandas DataFrame

Modules: keypaths (setting model-file key paths), spec (reading sweep files), collect (the
quantities per run), task (one run on a worker), cluster (the Dask client), progress, table
(runs.parquet and runs.csv), run (run_sweep), command (`ancf sweep`). Dask, pandas, pyarrow and
tomli-w (the `sweep` extra) are imported only when a sweep runs.
"""

from ancf.sweep.command import add_parser
from ancf.sweep.run import run_sweep
from ancf.sweep.spec import read_sweep

__all__ = ["add_parser", "read_sweep", "run_sweep"]
