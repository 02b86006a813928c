"""What Dask gives a sweep on this machine: the speed-up of 2 worker processes over 1, and the
cost of one task.

1. A grid of the folded beam (examples/folded_beam.toml, dynamics): the joint method, the joint
   angle, the mesh and the time step, 2 x 2 x 2 x 2 = 16 runs of 0.3 s to about 1 s each (6000 to
   12000 steps), on a LocalCluster of 1 worker process and then of 2 (one thread each). Each
   cluster runs the grid cold (the workers' first runs load the kernels from Numba's cache),
   then warm (a fresh output directory, the same workers; the fastest of `--repeats`).
2. The per-task overhead: `--trivial` runs (default 200) of a one-element cantilever, statics in
   one load step, on the 1-worker cluster, warm: the sweep's time per run against the time the
   task took on its worker (task_time_s: reading the model text, solving, collecting).

    .venv/bin/python benchmarks/sweep_speedup.py [--repeats 2] [--trivial 200] [--json FILE]

Other jobs on the machine share its cores: /proc/loadavg is printed before and after.
"""

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
GRID = {
    "base": str(EXAMPLES / "folded_beam.toml"),
    "grid": {
        "model.joint_method": ["transformation", "constraint"],
        "members[1].angle": [-90.0, 90.0],
        "members[*].elements": [32, 64],
        "analysis.step": [1e-4, 5e-5],
    },
    "collect": {"times": [0.1, 0.6]},
}
CANTILEVER = """\
[[materials]]
name = "steel"
E = 2.0e11
density = 7800.0

[[sections]]
name = "bar"
width = 0.01
height = 0.01

[[members]]
name = "cantilever"
start = [0.0, 0.0]
end = [1.0, 0.0]
section = "bar"
material = "steel"
elements = 1

[[supports]]
point = [0.0, 0.0]
kind = "clamped"

[[loads.point]]
point = [1.0, 0.0]
force = [0.0, -1.0]

[analysis]
type = "static"
load_steps = 1
"""


def load_average() -> str:
    return Path("/proc/loadavg").read_text().split(" tid")[0].strip()


def timed_sweep(sweep, scheduler: str) -> tuple[float, object]:
    """Seconds for run_sweep of sweep on the cluster at scheduler (a fresh output directory), and the table."""
    from ancf.sweep import run_sweep

    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        table = run_sweep(sweep, out, scheduler=scheduler, progress=False)
        seconds = time.perf_counter() - start
    failed = table["error"].notna().sum()
    if failed:
        raise AssertionError(f"{failed} runs failed: {table['error'].dropna().iloc[0]}")
    return seconds, table


def grid_on(workers: int, repeats: int) -> dict:
    """The grid on a LocalCluster of `workers` processes: cold, then warm (the fastest of `repeats`)."""
    from dask.distributed import LocalCluster

    start = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        started = time.perf_counter() - start
        cold, _ = timed_sweep(GRID, cluster.scheduler_address)
        warm, table = min((timed_sweep(GRID, cluster.scheduler_address) for _ in range(repeats)), key=lambda r: r[0])
    return {
        "workers": workers,
        "cluster_start_s": started,
        "cold_s": cold,
        "warm_s": warm,
        "runs": len(table),
        "sum_task_time_s": float(table["task_time_s"].sum()),
    }


def overhead(count: int) -> dict:
    """Time per trivial run through the sweep on 1 worker, against the task's own time."""
    from dask.distributed import LocalCluster

    with tempfile.TemporaryDirectory() as folder:
        base = Path(folder) / "cantilever.toml"
        base.write_text(CANTILEVER)
        sweep = {
            "base": str(base),
            "random": {"seed": 1, "count": count, "loads.point[0].force[1]": {"uniform": [-2.0, -1.0]}},
            "collect": {"joint_strains": False},
        }
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
            timed_sweep(sweep | {"random": sweep["random"] | {"count": 4, "seed": 2}}, cluster.scheduler_address)
            seconds, table = timed_sweep(sweep, cluster.scheduler_address)
    per_run = seconds / count
    in_task = float(table["task_time_s"].mean())
    return {
        "runs": count,
        "sweep_s": seconds,
        "per_run_ms": 1e3 * per_run,
        "task_time_ms": 1e3 * in_task,
        "solve_ms": 1e3 * float(table["wall_time_s"].mean()),
        "overhead_per_task_ms": 1e3 * (per_run - in_task),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trivial", type=int, default=200, help="runs of the trivial model (default 200)")
    parser.add_argument("--repeats", type=int, default=2, help="warm runs of the grid per cluster, the fastest kept")
    parser.add_argument("--json", metavar="FILE", help="also write every number as JSON")
    args = parser.parse_args()
    print(f"cores: {os.cpu_count()}; load average before: {load_average()}")
    grids = [grid_on(1, args.repeats), grid_on(2, args.repeats)]
    for g in grids:
        print(
            f"grid of {g['runs']} runs, {g['workers']} worker(s): cold {g['cold_s']:.2f} s, warm {g['warm_s']:.2f} s "
            f"(tasks' own time {g['sum_task_time_s']:.2f} s; cluster start {g['cluster_start_s']:.2f} s)"
        )
    one, two = grids
    cold, warm = one["cold_s"] / two["cold_s"], one["warm_s"] / two["warm_s"]
    print(f"speed-up of 2 workers over 1: cold {cold:.2f}, warm {warm:.2f}")
    o = overhead(args.trivial)
    print(
        f"trivial model, {o['runs']} runs on 1 worker: {o['per_run_ms']:.1f} ms a run through the sweep, "
        f"{o['task_time_ms']:.1f} ms of it in the task ({o['solve_ms']:.2f} ms solving): "
        f"overhead {o['overhead_per_task_ms']:.1f} ms a task"
    )
    print(f"load average after: {load_average()}")
    if args.json:
        Path(args.json).write_text(json.dumps({"grids": grids, "overhead": o}, indent=2))


if __name__ == "__main__":
    main()
