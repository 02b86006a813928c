"""ancf's own solve times on chains and frames from two source trees, alternately: does a change cost time?

Each round runs every case once in a fresh process for each tree (the order flips every round),
so that both see the same machine; the table gives the minimum and the median over the rounds.
The trees are directories holding the `ancf` package (a checkout's `src`), for example a
`git worktree` of the commit before a change:

    git worktree add ../base 2a31871
    python benchmarks/before_after.py --before ../base/src --after src --rounds 4

Cases, both joint methods, the comparison's Newton settings: the chains, the stepped beam (H2 =
0.004 m) at 32 and 512 elements per member for 2.5 s and at 2048 for 1.0 s, h = 0.01 s (the
banded solver); the frames, grid_frame(k, method, 4) of k x k bays for k = 4 and 12 over 0.5 s
and 0.1 s at h = 1e-3 s (the sparse solver). A warm-up solve of a few steps comes first in every
process (Numba's compilation or cache load is not timed). Both trees must
have `ancf.System`, `solve_dynamic`, `GeneralizedAlpha` and `Newton` (every version so far has).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

CHAINS = [(32, 2.5), (512, 2.5), (2048, 1.0)]  # (elements per member, t_end), h = 0.01 s
FRAMES = [(4, 0.5), (12, 0.1)]  # (bays, t_end), h = 1e-3 s
METHODS = ("transformation", "constraint")

RUN = r"""
import json, sys, time
import ancf
from ancf.studies.benchmarks import grid_frame, stepped_beam
out = {}
newton = ancf.Newton(rtol=1e-8, xtol=1e-10)
cases = [(f"chain {n}", lambda m, n=n: stepped_beam(m, 0.004, n), t_end, 0.01) for n, t_end in json.loads(sys.argv[1])]
cases += [(f"frame {k}x{k}", lambda m, k=k: grid_frame(k, m, 4), t_end, 1e-3) for k, t_end in json.loads(sys.argv[2])]
for name, structure, t_end, h in cases:
    for method in json.loads(sys.argv[3]):
        system = ancf.System(structure(method))
        ancf.solve_dynamic(system, 5 * h, h, ancf.GeneralizedAlpha(0.8), newton, output_times=[5 * h])
        t = time.perf_counter()
        ancf.solve_dynamic(system, t_end, h, ancf.GeneralizedAlpha(0.8), newton, output_times=[t_end / 2, t_end])
        out[f"{name} {method}"] = time.perf_counter() - t
print(json.dumps(out))
"""


def run(tree: str) -> dict:
    """One process importing ancf from `tree`: the solve time of every case."""
    env = dict(os.environ, PYTHONPATH=os.path.abspath(tree))
    args = [sys.executable, "-c", RUN, json.dumps(CHAINS), json.dumps(FRAMES), json.dumps(METHODS)]
    done = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"the run with {tree} failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", required=True, help="directory holding the ancf package before the change")
    ap.add_argument("--after", required=True, help="directory holding the ancf package after the change")
    ap.add_argument("--rounds", type=int, default=4)
    a = ap.parse_args(argv)
    trees = {"before": a.before, "after": a.after}
    times: dict[str, dict[str, list[float]]] = {name: {} for name in trees}
    for r in range(a.rounds):
        for name in list(trees) if r % 2 == 0 else list(trees)[::-1]:
            for case, t in run(trees[name]).items():
                times[name].setdefault(case, []).append(t)
    print(f"{'case':<28} {'before min':>11} {'median':>8} {'after min':>10} {'median':>8}  after/before: min (median)")
    for case in times["after"]:
        b, f = times["before"][case], times["after"][case]
        ratio_min, ratio_med = min(f) / min(b), statistics.median(f) / statistics.median(b)
        print(
            f"{case:<28} {min(b):11.4f} {statistics.median(b):8.4f} {min(f):10.4f} {statistics.median(f):8.4f}"
            f"  {ratio_min:.3f} ({ratio_med:.3f})"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
