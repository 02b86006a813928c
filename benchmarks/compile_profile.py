"""Where a model's cold compile goes: Numba's compile time per compiled function, for one `ancf run`
with an empty cache.

Numba reports every compilation as an event (numba.core.event, kind "numba:compile"); a function's
time here is its own, less the compilations it set off (its callees'). The cache is a fresh
temporary NUMBA_CACHE_DIR, so everything compiles; run it once per tree to compare two trees:

    PYTHONPATH=<tree>/src python benchmarks/compile_profile.py examples/stepped_beam.toml [--top 30]
"""

import argparse
import collections
import os
import tempfile
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model")
    parser.add_argument("--top", type=int, default=30, help="how many functions to list")
    args = parser.parse_args()
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="ancf-compile-")  # before Numba is imported
    from numba.core import event

    from ancf.cli import main as ancf_main

    wall, cpu = time.perf_counter(), time.process_time()
    with event.install_recorder("numba:compile") as recorder:
        try:
            ancf_main(["run", args.model, "--out", tempfile.mkdtemp(prefix="ancf-compile-out-"), "--quiet"])
        except SystemExit:
            pass
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    own, count, open_ = collections.Counter(), collections.Counter(), []
    for stamp, ev in recorder.buffer:
        function = ev.data["dispatcher"].py_func
        name = f"{function.__module__}.{function.__qualname__}"
        if ev.is_start:
            open_.append([name, stamp, 0.0])
            continue
        name, started, callees = open_.pop()
        own[name] += stamp - started - callees
        count[name] += 1
        if open_:
            open_[-1][2] += stamp - started
    total = sum(own.values())
    print(f"wall {wall:.1f} s, CPU {cpu:.1f} s, compiling {total:.1f} s in {sum(count.values())} compilations")
    for name, seconds in own.most_common(args.top):
        print(f"{seconds:7.2f} s  x{count[name]:<3d} {name}")


if __name__ == "__main__":
    main()
