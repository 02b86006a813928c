"""Long runs: peak memory against the number of steps, and what a progress callback costs.

    .venv/bin/python benchmarks/long_runs.py [--steps 10000 100000 1000000]

Each size runs in a fresh process (peak resident memory, ru_maxrss), the stepped beam of 2 x 2
elements with one output instant, as `ancf run` does it (step_history=False). The progress cost is
the median of 3 alternating pairs of runs of 1e5 steps with and without a callback.
"""

import argparse
import json
import statistics
import subprocess
import sys
import time

RUN = """
import json, resource, sys, time
import ancf
from ancf.studies.benchmarks import stepped_beam
steps, history = int(sys.argv[1]), sys.argv[2] == "1"
system = ancf.System(stepped_beam("constraint", 0.004, 2))
ancf.solve_dynamic(system, 1e-4, 1e-5, output_times=[1e-4])  # compiled (or loaded) first
start = time.perf_counter()
traj = ancf.solve_dynamic(system, steps * 1e-5, 1e-5, output_times=[steps * 1e-5], step_history=history)
wall = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"steps": traj.n_steps, "wall_s": wall, "peak_MiB": peak}))
"""


def peak_memory(steps: int, history: bool) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", RUN, str(steps), "1" if history else "0"], capture_output=True, text=True
    )
    if out.returncode:
        raise RuntimeError(out.stderr)
    return json.loads(out.stdout)


def progress_cost(steps: int = 100_000, pairs: int = 3) -> tuple[float, float]:
    import ancf
    from ancf.studies.benchmarks import stepped_beam

    system = ancf.System(stepped_beam("constraint", 0.004, 2))
    t_end = steps * 1e-5

    def run(progress):
        start = time.perf_counter()
        ancf.solve_dynamic(system, t_end, 1e-5, output_times=[t_end], progress=progress, step_history=False)
        return time.perf_counter() - start

    run(None), run(lambda t: None)  # compiled first
    plain, watched = [], []
    for _ in range(pairs):
        plain.append(run(None))
        watched.append(run(lambda t: None))
    return statistics.median(plain), statistics.median(watched)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    args = parser.parse_args(argv)
    print(f"python {sys.version.split()[0]}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print("| steps | history | peak memory [MiB] | wall [s] |\n|---|---|---|---|")
    for history in (False, True):
        for steps in args.steps:
            r = peak_memory(steps, history)
            print(
                f"| {r['steps']} | {'kept' if history else 'counts only'} | {r['peak_MiB']:.1f} | {r['wall_s']:.2f} |"
            )
    plain, watched = progress_cost()
    cost = 100 * (watched / plain - 1)
    print(f"\nprogress callback, 1e5 steps: {plain:.3f} s without, {watched:.3f} s with ({cost:+.1f} %)")


if __name__ == "__main__":
    main()
