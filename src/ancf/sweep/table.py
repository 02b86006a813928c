"""The runs table of a sweep in its output directory: runs.parquet and runs.csv, one row per run.

Columns: `run` (its number, kept when the sweep is resumed), one per parameter (named by its key
path; an array or table value as its JSON text), the collected quantities (ancf.sweep.collect),
`task_time_s` and `error` (empty if the run succeeded). Both files are written beside their
final names and renamed when complete, so a sweep killed meanwhile leaves the earlier table.
runs.parquet also keeps the parameters' key paths (schema metadata), to match runs on resuming.
"""

import json
import os
from pathlib import Path

PARQUET, CSV = "runs.parquet", "runs.csv"
RESULTS = "results"  # the kept results files: RESULTS/run-NNNN.h5
METADATA_KEY = b"ancf-sweep"
FIXED = ("run", "task_time_s", "error")


def table_value(value):
    """A parameter's value as the table holds it: scalars as they are, arrays and tables as JSON."""
    return json.dumps(value) if isinstance(value, list | dict) else value


def run_key(parameters, values: dict) -> tuple:
    """What identifies a run: its parameters' values (None where it keeps the base model's), in
    the order of `parameters`; 2 and 2.0 are one value, as are a missing one and NaN."""
    key = []
    for path in parameters:
        value = values.get(path)
        key.append(None if value is None or value != value else value)
    return tuple(key)


def results_file(out: Path, run: int) -> Path:
    return out / RESULTS / f"run-{run:04d}.h5"


def read_table(out: Path):
    """The earlier table in out as (rows, their parameters' key paths), or ([], ()) if there is none."""
    import pyarrow.parquet as pq

    path = out / PARQUET
    if not path.exists():
        return [], ()
    try:
        table = pq.read_table(path)
        metadata = json.loads((table.schema.metadata or {})[METADATA_KEY])
    except (OSError, ValueError, KeyError) as err:
        raise ValueError(f"--out {out}: {PARQUET} is not a table written by 'ancf sweep' ({err})") from None
    return table.to_pylist(), tuple(metadata["parameters"])


def write_table(rows: list[dict], parameters, out: Path):
    """Write rows (sorted by run) as runs.parquet and runs.csv, each atomically; return the DataFrame."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    frame = as_frame(rows, parameters)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    metadata = {**(table.schema.metadata or {}), METADATA_KEY: json.dumps({"parameters": list(parameters)})}
    _replace(out / PARQUET, lambda path: pq.write_table(table.replace_schema_metadata(metadata), path))
    _replace(out / CSV, lambda path: frame.to_csv(path, index=False))
    return frame


def as_frame(rows: list[dict], parameters):
    """The rows as a pandas DataFrame: run, parameters, collected values (in the order first
    met), task_time_s, error."""
    import pandas as pd

    collected = dict.fromkeys(k for row in rows for k in row if k not in FIXED and k not in parameters)
    columns = ["run", *parameters, *collected, "task_time_s", "error"]
    return pd.DataFrame(sorted(rows, key=lambda row: row["run"]), columns=columns)


def write_results_file(out: Path, run: int, data: bytes) -> None:
    """A run's results.h5, written atomically."""
    path = results_file(out, run)
    path.parent.mkdir(parents=True, exist_ok=True)
    _replace(path, lambda partial: partial.write_bytes(data))


def _replace(path: Path, write) -> None:
    """write(partial) beside path, then rename it to path."""
    partial = path.with_name(f".{path.name}.partial")
    try:
        write(partial)
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)
