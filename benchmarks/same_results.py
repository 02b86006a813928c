"""Do two source trees of ancf compute the same results, bit for bit? The check for refactors.

A refactor must change no result: not a digit of a joint strain, not the last bit of a
coordinate. This script runs the same analyses with two trees (each a directory holding the
`ancf` package, a checkout's `src`) in fresh processes with PYTHONPATH=<tree>, one tree after
the other, and compares what they wrote:

1. every model file at the top of examples/ (`ancf run FILE --out DIR`): every dataset and
   attribute of results.h5, summary.json, and any CSV file;
2. the reference study (`ancf paper --out DIR`, with --quick: `ancf paper --quick`, without the
   converged references): joint_strains.csv;
3. the benchmark structures through the public API: the chains (the stepped beam, 32 and 512
   elements per member, 0.5 s at h = 0.01 s) and the grid frames (2 and 6 bays, 0.01 s at
   h = 1e-3 s), both joint methods, with the joint sides at the chains' last instant; a static
   solve and six linear modes of the 2-bay frame of each method.

Arrays must have the same dtype and shape and be np.array_equal (NaN equal to NaN; like
array_equal, 0.0 equal to -0.0); texts must be the same characters. Wall times and paths are
left out (EXCLUDED_* below). It prints a line per compared item, OK or DIFFERENT with how many
entries differ and the largest absolute and relative difference, and exits with 1 if anything
differs or a run failed. For example, with a `git worktree` of the commit before the change:

    git worktree add ../baseline HEAD
    python benchmarks/same_results.py --before ../baseline/src --after src --quick

With warm Numba caches the check takes 3.5 to 4.5 minutes on 2 (shared) cores, --quick half a
minute less: the study's runs dominate. A tree's first run compiles its kernels, a minute or more
per kind of model. Compare trees whose caches are both warm (run the check twice, or `ancf
warm-up` with each tree first): a process that compiles the sparse solver's kernels itself gets
results that differ in the last bits from one that loads them from the cache (the frames and
examples/braced_frame, by 1e-15 in q; seen in every version, also a tree against itself). The
model files come from the examples/ directory beside the --after tree (--examples DIR).
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

# Left out, because they are not results: wall times, which differ between two runs of the same code,
# and paths (those of the model files are the same for both trees, but they say where, not what).
EXCLUDED_HDF5_ATTRIBUTES = {
    "/": {"model_file"},  # the model file's path as given to `ancf run`
    "/statistics": {"wall_time_s", "compile_time_s"},  # the analysis' wall time and Numba's compile time
}
EXCLUDED_SUMMARY_KEYS = {
    ("model", "file"),  # the model file's path
    ("statistics", "wall_time_s"),  # as in results.h5
    ("statistics", "compile_time_s"),
}
EXCLUDED_CSV_COLUMNS = {"wall_time_s"}  # joint_strains.csv: each run's wall time

STDERR_LINES = 25  # of a failed run, printed
NEW_KEY = "unknown key"  # how a tree refuses a model file that uses keys it does not have

# Runs in a fresh process with PYTHONPATH=<tree>, writing to the directory sys.argv[1]; the public API
# only (ancf.__init__'s names, and the benchmark structures), so that it runs unchanged on both trees.
SOLVE_STRUCTURES = r"""
import sys
import numpy as np
import ancf
from ancf.studies.benchmarks import grid_frame, stepped_beam

JOINT_SIDE_FIELDS = ("joint", "xy", "method", "member", "end", "strain", "curvature", "moment", "force_axial",
                     "force_strain", "force")


def solve(system, t_end, step, output_times):
    trajectory = ancf.solve_dynamic(system, t_end, step, ancf.GeneralizedAlpha(0.8),
                                    ancf.Newton(rtol=1e-8, xtol=1e-10), output_times=output_times)
    arrays = {name: getattr(trajectory, name) for name in ("t", "q", "v", "a", "lam", "kinetic", "strain",
                                                           "potential", "work", "constraint_residual")}
    arrays["counts"] = np.array([trajectory.n_steps, trajectory.n_iterations, trajectory.n_step_reductions,
                                 trajectory.n_factorizations])
    return trajectory, arrays


out = sys.argv[1]
for method in ("transformation", "constraint"):
    for elements in (32, 512):
        system = ancf.System(stepped_beam(method, 0.004, elements))
        trajectory, arrays = solve(system, 0.5, 0.01, [0.25, 0.5])
        sides = ancf.joint_sides(system, trajectory.q[-1], trajectory.a[-1], trajectory.t[-1])
        for name in JOINT_SIDE_FIELDS:
            arrays[f"joint_sides.{name}"] = np.array([getattr(side, name) for side in sides])
        np.savez(f"{out}/chain_{method}_{elements}.npz", **arrays)
    for bays in (2, 6):
        _, arrays = solve(ancf.System(grid_frame(bays, method, 4)), 0.01, 1e-3, [0.005, 0.01])
        np.savez(f"{out}/frame_{method}_{bays}_bays.npz", **arrays)
    system = ancf.System(grid_frame(2, method, 4))
    static = ancf.solve_static(system)
    modes = ancf.linear_modes(system, 6)
    np.savez(f"{out}/frame_{method}_2_bays_static_modes.npz", q=static.q, lam=static.lam,
             newton_iterations=static.newton_iterations, omega=modes.omega, frequency=modes.frequency,
             shapes=modes.shapes)
"""


@dataclass
class Run:
    """One analysis of one tree in a fresh process, writing into out."""

    name: str
    out: Path
    arguments: list[str]
    seconds: float = math.nan
    error: str = ""  # the tail of stderr, if the run failed


@dataclass
class Tally:
    """Entries of one compared item, how many differ and by how much."""

    entries: int = 0
    differing: int = 0
    largest_abs: float = 0.0
    largest_rel: float = 0.0
    worst: str = ""  # where the largest absolute difference is
    notes: list[str] = field(default_factory=list)  # differences that are not numbers: keys, dtypes, shapes, texts

    def add(self, where: str, before, after) -> None:
        """Compare before with after (dicts, lists, arrays, numbers, texts), entry by entry; where: their place."""
        if isinstance(before, dict) and isinstance(after, dict):
            for key in before.keys() ^ after.keys():
                self.notes.append(f"{_within(where, key)}: only {'before' if key in before else 'after'}")
            for key in before.keys() & after.keys():
                self.add(_within(where, key), before[key], after[key])
        elif isinstance(before, list) and isinstance(after, list) and len(before) == len(after):
            for i, (b, a) in enumerate(zip(before, after)):
                self.add(f"{where}[{i}]", b, a)
        elif isinstance(before, str | bytes) or isinstance(after, str | bytes) or type(before) is not type(after):
            self.entries += 1
            if type(before) is not type(after) or before != after:
                self.differing += 1
                self._note(where, f"{before!r:.60} -> {after!r:.60}")
                self._numbers(where, np.array([_number(before)]), np.array([_number(after)]))
        else:
            self._arrays(where, np.asarray(before), np.asarray(after))

    def _arrays(self, where: str, before: np.ndarray, after: np.ndarray) -> None:
        """Compare two arrays: dtype, shape, and every entry (NaN equal to NaN)."""
        if before.dtype != after.dtype or before.shape != after.shape:
            self.entries += max(before.size, after.size)
            self.differing += max(before.size, after.size)
            self._note(where, f"{before.dtype}{list(before.shape)} -> {after.dtype}{list(after.shape)}")
            return
        self.entries += before.size
        floating = before.dtype.kind == "f"
        if np.array_equal(before, after, equal_nan=floating):
            return
        differ = before != after
        if floating:
            differ &= ~(np.isnan(before) & np.isnan(after))
            nan_on_one_side = np.count_nonzero(np.isnan(before) != np.isnan(after))
            if nan_on_one_side:
                self._note(where, f"{nan_on_one_side} NaN on one side only")
        self.differing += np.count_nonzero(differ)
        index = np.argwhere(differ)
        if before.dtype.kind not in "biuf":  # strings and objects (h5py's lists of strings)
            first = tuple(index[0])
            self._note(_at(where, index[0]), f"{before[first]!r:.60} -> {after[first]!r:.60}")
            return
        self._numbers(where, before[differ].astype(float), after[differ].astype(float), index)

    def _numbers(self, where: str, before: np.ndarray, after: np.ndarray, index=None) -> None:
        """Record the largest absolute and relative difference of entries that differ."""
        with np.errstate(invalid="ignore", divide="ignore"):
            gap = np.abs(after - before)
            relative = gap / np.maximum(np.abs(before), np.abs(after))
        if not np.isfinite(gap).any():
            return
        worst = int(np.nanargmax(gap))
        if gap[worst] > self.largest_abs:
            self.largest_abs = float(gap[worst])
            self.worst = where if index is None else _at(where, index[worst])
        self.largest_rel = max(self.largest_rel, float(np.nanmax(relative)))

    def line(self, item: str) -> str:
        """OK or DIFFERENT, with what differs."""
        if not self.differing and not self.notes:
            return f"OK         {item}"
        text = f"DIFFERENT  {item}: {self.differing} of {self.entries} entries differ"
        if self.worst:
            text += f", largest abs {self.largest_abs:.3g} (at {self.worst}), rel {self.largest_rel:.3g}"
        shown = self.notes[:3] + ([f"... {len(self.notes) - 3} more"] if len(self.notes) > 3 else [])
        return text + "".join(f"; {note}" for note in shown)

    def _note(self, where: str, text: str) -> None:
        """Keep a difference that is not a number, said with its place."""
        self.notes.append(f"{where}: {text}" if where else text)


def _within(where: str, key: str) -> str:
    """The place of entry key of the dict at where."""
    return f"{where}.{key}" if where else key


def _at(where: str, index: np.ndarray) -> str:
    """The place of the array entry at index of the array at where."""
    return f"{where}{index.tolist()}" if index.size else where


def _number(value) -> float:
    """value as a float if it is one (a text of a number in a CSV), else NaN."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def read_hdf5(path: Path) -> dict:
    """Every dataset (values and attributes) and every group's attributes, by path in the file, less the exclusions."""

    def attributes(name: str, obj) -> dict:
        excluded = EXCLUDED_HDF5_ATTRIBUTES.get(name, set())
        return {key: value for key, value in obj.attrs.items() if key not in excluded}

    with h5py.File(path, "r") as f:
        items = {"/ (attributes)": attributes("/", f)}

        def visit(name: str, obj) -> None:
            name = f"/{name}"
            if isinstance(obj, h5py.Dataset):
                items[name] = {"values": obj[()], "attributes": attributes(name, obj)}
            else:
                items[f"{name} (attributes)"] = attributes(name, obj)

        f.visititems(visit)
    return items


def read_json(path: Path) -> dict:
    """The top-level entries of a JSON file (summary.json), less the excluded keys."""
    data = json.loads(path.read_text(encoding="utf-8"))
    for section, key in EXCLUDED_SUMMARY_KEYS:
        data.get(section, {}).pop(key, None)
    return data


def read_csv(path: Path) -> dict:
    """The columns of a CSV file as lists of texts, less the excluded ones."""
    with open(path, newline="", encoding="utf-8") as f:
        header, *rows = list(csv.reader(f))
    return {name: [row[i] for row in rows] for i, name in enumerate(header) if name not in EXCLUDED_CSV_COLUMNS}


def read_npz(path: Path) -> dict:
    """The arrays of an .npz file."""
    with np.load(path, allow_pickle=False) as arrays:
        return {name: arrays[name] for name in arrays.files}


READERS = {".h5": read_hdf5, ".json": read_json, ".csv": read_csv, ".npz": read_npz}  # the files compared


def compare_outputs(name: str, before: Path, after: Path) -> list[str]:
    """Compare the files two runs wrote (those READERS reads), one line per item; DIFFERENT lines for files
    or items only one of them wrote."""
    files = {p.relative_to(root) for root in (before, after) for p in root.rglob("*") if p.suffix in READERS}
    lines = []
    for file in sorted(files):
        where = f"{name}/{file}"
        if not (before / file).exists() or not (after / file).exists():
            lines.append(f"DIFFERENT  {where}: written {'before' if (before / file).exists() else 'after'} only")
            continue
        read = READERS[file.suffix]
        items_before, items_after = read(before / file), read(after / file)
        for item in sorted(items_before.keys() | items_after.keys()):
            if item not in items_before or item not in items_after:
                lines.append(f"DIFFERENT  {where}:{item}: only {'before' if item in items_before else 'after'}")
                continue
            tally = Tally()
            tally.add("", items_before[item], items_after[item])
            lines.append(tally.line(f"{where}:{item}"))
    return lines


def planned_runs(out: Path, examples: list[Path], quick: bool) -> list[Run]:
    """The runs of one tree, each writing into its own directory in out."""
    runs = []
    for model in examples:
        model_out = out / "examples" / model.stem
        runs.append(
            Run(f"examples/{model.stem}", model_out, ["-m", "ancf", "run", str(model), "--out", str(model_out)])
        )
    paper_out = out / "paper"
    quick_option = ["--quick"] if quick else []
    runs.append(Run("paper", paper_out, ["-m", "ancf", "paper", "--out", str(paper_out), "-q", *quick_option]))
    runs.append(Run("structures", out / "structures", ["-c", SOLVE_STRUCTURES, str(out / "structures")]))
    return runs


def tree_environment(tree: Path) -> dict:
    """The environment of a process that imports ancf from tree; exits if it would import another ancf."""
    environment = dict(os.environ, PYTHONPATH=str(tree))
    where = subprocess.run(
        [sys.executable, "-c", "import ancf; print(ancf.__file__)"],
        env=environment, capture_output=True, text=True, check=False, cwd=tempfile.gettempdir(),
    )  # fmt: skip
    imported = where.stdout.strip()
    if where.returncode != 0 or not Path(imported).resolve().is_relative_to(tree):
        raise SystemExit(f"{tree}: no ancf package there (python imports {imported or where.stderr.strip()})")
    return environment


def run_tree(label: str, environment: dict, out: Path, examples: list[Path], quick: bool) -> list[Run]:
    """Every run of one tree (environment: tree_environment's), one after the other, each in a fresh process."""
    runs = planned_runs(out / label, examples, quick)
    for run in runs:
        run.out.mkdir(parents=True)
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, *run.arguments],
            env=environment,
            cwd=out,
            capture_output=True,
            text=True,
            check=False,
        )
        run.seconds = time.perf_counter() - start
        if done.returncode != 0:
            run.error = "\n".join(done.stderr.splitlines()[-STDERR_LINES:]) or f"exit code {done.returncode}"
        print(f"  {label:6s} {run.name:28s} {run.seconds:7.1f} s  {'FAILED' if run.error else 'done'}", flush=True)
    return runs


def check(before: Path, after: Path, examples: list[Path], quick: bool, out: Path) -> int:
    """Run both trees, compare, print the lines and a summary; 1 if anything differs or failed."""
    print(f"before: {before}\nafter:  {after}\nexamples: {len(examples)} model files; outputs in {out}", flush=True)
    environments = {"before": tree_environment(before), "after": tree_environment(after)}
    runs = {label: run_tree(label, environment, out, examples, quick) for label, environment in environments.items()}
    lines, failed, new = [], [], []
    for run_before, run_after in zip(runs["before"], runs["after"]):
        if run_before.error and not run_after.error and NEW_KEY in run_before.error:
            new.append(run_before.name)  # a model file of a capability the before tree lacks
            continue
        failed += [(label, run) for label, run in (("before", run_before), ("after", run_after)) if run.error]
        if not run_before.error and not run_after.error:
            lines += compare_outputs(run_before.name, run_before.out, run_after.out)
    if lines:
        print("\n" + "\n".join(lines))
    for name in new:
        print(f"NEW        {name}: the before tree does not know its keys (nothing to compare)")
    for label, run in failed:
        print(f"\nFAILED {label} {run.name}, the end of its stderr:\n{run.error}")
    different = sum(line.startswith("DIFFERENT") for line in lines)
    seconds = {label: sum(run.seconds for run in tree_runs) for label, tree_runs in runs.items()}
    print(
        f"\n{len(lines)} items compared: {len(lines) - different} OK, {different} DIFFERENT; {len(failed)} runs failed"
        f" (before {seconds['before']:.0f} s, after {seconds['after']:.0f} s)"
    )
    print("SAME RESULTS" if not different and not failed else "NOT THE SAME RESULTS")
    return 1 if different or failed else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", required=True, type=Path, help="directory holding the ancf package before")
    parser.add_argument("--after", required=True, type=Path, help="directory holding the ancf package after")
    parser.add_argument("--quick", action="store_true", help="the reference study without its converged references")
    parser.add_argument("--examples", type=Path, help="the model files' directory (default: examples/ beside --after)")
    parser.add_argument(
        "--keep", type=Path, metavar="DIR", help="write the outputs to DIR (new or empty) and keep them"
    )
    args = parser.parse_args(argv)
    before, after = args.before.resolve(), args.after.resolve()
    examples_dir = (args.examples or after.parent / "examples").resolve()
    examples = sorted(examples_dir.glob("*.toml"))
    if not examples:
        raise SystemExit(f"no model files (*.toml) in {examples_dir}")
    if args.keep is None:
        with tempfile.TemporaryDirectory(prefix="same-results-") as out:
            return check(before, after, examples, args.quick, Path(out))
    if args.keep.exists() and any(args.keep.iterdir()):
        raise SystemExit(f"--keep {args.keep}: not empty (give a new or an empty directory)")
    return check(before, after, examples, args.quick, args.keep.resolve())


if __name__ == "__main__":
    sys.exit(main())
