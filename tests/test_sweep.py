"""ancf sweep: key paths, sweep files, and sweeps run on a real Dask LocalCluster (2 worker
processes, started once for the module) checked against serial runs of the same models."""

import argparse
import math
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("dask.distributed")
pytest.importorskip("pandas")
pytest.importorskip("pyarrow")
pytest.importorskip("tomli_w")

import pandas as pd  # noqa: E402

from ancf.errors import ModelError  # noqa: E402
from ancf.sweep import add_parser, read_sweep, run_sweep  # noqa: E402
from ancf.sweep.keypaths import KeyPathError, set_value  # noqa: E402

EXAMPLES = Path(__file__).parent.parent / "examples"
L_FRAME = str(EXAMPLES / "l_frame.toml")
SMALL_GRID = {
    "base": L_FRAME,
    "grid": {"model.joint_method": ["transformation", "constraint"], "members[*].elements": [2, 4]},
    "collect": {"points": [[0.6, 0.8]]},
}


@pytest.fixture(scope="module")
def scheduler():
    """The address of a LocalCluster of 2 single-threaded worker processes."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        yield cluster.scheduler_address


def run_command(*argv) -> int:
    """`ancf sweep ARGV` through add_parser, as the ancf command will run it."""
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    args = parser.parse_args(["sweep", *map(str, argv)])
    return args.command(args)


# key paths


def document():
    return {
        "model": {"joint_method": "transformation"},
        "sections": [{"height": 0.02}, {"height": 0.015}],
        "members": [{"elements": 4}, {"elements": 4}],
        "analysis": {"type": "dynamic", "step": 0.01, "output_times": [0.1, 0.6]},
    }


@pytest.mark.parametrize(
    "path, value, expected",
    [
        (
            "sections[1].height",
            0.01,
            lambda d: d["sections"][1]["height"] == 0.01 and d["sections"][0]["height"] == 0.02,
        ),
        ("members[*].elements", 8, lambda d: [m["elements"] for m in d["members"]] == [8, 8]),
        ("analysis.step", 0.005, lambda d: d["analysis"]["step"] == 0.005),
        ("analysis.output_times[1]", 0.5, lambda d: d["analysis"]["output_times"] == [0.1, 0.5]),
        ("model", {"joint_method": "constraint"}, lambda d: d["model"]["joint_method"] == "constraint"),
    ],
)
def test_set_value_at_a_key_path(path, value, expected):
    d = document()
    set_value(d, path, value)
    assert expected(d)


@pytest.mark.parametrize(
    "path, message",
    [
        ("sections[2].height", "sections[2]: no such entry, sections has 2 (indices 0 to 1)"),
        ("sections[0].hieght", "sections[0].hieght: no such key in the base model (sections[0] has height)"),
        ("joints[0].method", "joints: no such key in the base model"),
        ("model[0].joint_method", "model is a table in the base model, not an array"),
        ("members.elements", "members is an array in the base model, not a table"),
        ("members[x].elements", "not a key path: 'members[x]'"),
        ("analysis..step", "not a key path: ''"),
    ],
)
def test_bad_key_paths_say_where(path, message):
    with pytest.raises(KeyPathError, match=message.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")[:60]):
        set_value(document(), path, 1)


# sweep files


def test_grid_is_the_cartesian_product_last_key_fastest():
    sweep = read_sweep(SMALL_GRID)
    assert sweep.parameters == ("model.joint_method", "members[*].elements")
    assert [tuple(run.values()) for run in sweep.runs] == [
        ("transformation", 2), ("transformation", 4), ("constraint", 2), ("constraint", 4),
    ]  # fmt: skip
    text = tomllib.loads(sweep.model_text(sweep.runs[3]))
    assert text["model"]["joint_method"] == "constraint" and [m["elements"] for m in text["members"]] == [4, 4]


def test_cases_times_grid_and_dotted_keys():
    sweep = read_sweep(
        {
            "base": L_FRAME,
            "cases": [{"sections[1].height": 0.01}, {"sections[1]": {"height": 0.02}, "analysis.load_steps": 4}],
            "grid": {"analysis": {"type": ["static"]}, "model.joint_method": ["transformation", "constraint"]},
        }
    )
    assert sweep.parameters == ("sections[1].height", "analysis.load_steps", "analysis.type", "model.joint_method")
    assert len(sweep.runs) == 4
    assert sweep.runs[3] == {
        "sections[1].height": 0.02,
        "analysis.load_steps": 4,
        "analysis.type": "static",
        "model.joint_method": "constraint",
    }


def test_random_samples_are_seeded_and_in_range():
    spec = {
        "base": L_FRAME,
        "random": {
            "seed": 7,
            "count": 50,
            "sections[0].height": {"uniform": [0.015, 0.025]},
            "model.joint_method": {"choice": ["transformation", "constraint"]},
        },
    }
    runs = read_sweep(spec).runs
    assert runs == read_sweep(spec).runs and len(runs) == 50
    heights = [run["sections[0].height"] for run in runs]
    assert all(0.015 <= h < 0.025 for h in heights) and len(set(heights)) == 50
    assert {run["model.joint_method"] for run in runs} == {"transformation", "constraint"}
    assert read_sweep(spec | {"random": spec["random"] | {"seed": 8}}).runs != runs


@pytest.mark.parametrize(
    "change, message",
    [
        ({"base": None}, "base: missing required key"),
        ({"base": "nowhere.toml"}, "base: cannot read"),
        ({"grid": None}, "nothing to vary"),
        ({"gird": {}}, "gird: unknown key; did you mean 'grid'?"),
        ({"grid": {"members[*].elements": []}}, 'grid."members[*].elements": must be a non-empty array'),
        ({"grid": {"sections[5].height": [0.01]}}, 'grid."sections[5].height": sections[5]: no such entry'),
        ({"grid": {"joints[0].method": ["hinge"]}}, 'grid."joints[0].method": joints: no such key'),
        ({"cases": [{"model.joint_method": "x"}]}, 'grid."model.joint_method": varied in [cases] too'),
        ({"random": {"seed": 1, "x.y": {"uniform": [0, 1]}}}, "random.count: missing or not an integer from 1 to"),
        ({"random": {"seed": 1, "count": 2, "model.joint_method": {"uniform": [1, 0]}}}, "low < high"),
        ({"random": {"seed": 1, "count": 2, "model.joint_method": {"normal": [1, 0]}}}, "must be { uniform"),
        ({"collect": {"times": "end"}}, "collect.times: must be a non-empty array of numbers"),
        ({"collect": {"point": [[0, 0]]}}, "collect.point: unknown key; did you mean 'points'?"),
        ({"collect": {"energies": 1}}, "collect.energies: must be true or false"),
    ],
)
def test_bad_sweep_files_give_one_line_naming_file_and_key(tmp_path, change, message):
    import tomli_w

    spec = {key: value for key, value in (SMALL_GRID | change).items() if value is not None}
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(spec))
    with pytest.raises(ModelError) as err:
        read_sweep(path)
    assert str(err.value).startswith(f"{path}: ") and message in str(err.value) and "\n" not in str(err.value)
    assert run_command(path, "--out", tmp_path / "out") == 2
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("path", sorted((EXAMPLES / "sweeps").glob("*.toml")), ids=lambda p: p.name)
def test_the_example_sweeps_read(path):
    sweep = read_sweep(path)
    assert len(sweep.runs) == 6 and sweep.base.exists()


def test_not_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("grid = [")
    with pytest.raises(ModelError, match=f"{path}: not valid TOML"):
        read_sweep(path)


# sweeps on the cluster


def serial_joint_sides(sweep, run: dict, tmp_path: Path):
    """The joint sides of one run computed here, without the sweep's runner."""
    from ancf.io import read_model
    from ancf.post import joint_sides
    from ancf.solvers.static import solve_static

    path = tmp_path / "serial.toml"
    path.write_text(sweep.model_text(run))
    model = read_model(path)
    sol = solve_static(model.system, load_steps=model.analysis.load_steps, newton=model.analysis.newton)
    return joint_sides(model.system, sol.q)


def test_sweep_on_a_cluster_matches_serial_runs_to_the_bit(scheduler, tmp_path):
    table = run_sweep(SMALL_GRID, tmp_path / "out", scheduler=scheduler, progress=False)
    sweep = read_sweep(SMALL_GRID)
    assert list(table["run"]) == [0, 1, 2, 3] and table["error"].isna().all()
    assert list(table["model.joint_method"]) == ["transformation"] * 2 + ["constraint"] * 2
    assert list(table["members[*].elements"]) == [2, 4, 2, 4]
    for i, run in enumerate(sweep.runs):
        for side in serial_joint_sides(sweep, run, tmp_path):
            assert table.loc[i, f"force_strain[{side.member}.{side.end}]@end"] == side.force_strain
            assert table.loc[i, f"strain[{side.member}.{side.end}]@end"] == side.strain
    assert (table["newton_iterations"] > 0).all() and (table["wall_time_s"] > 0).all()
    assert table["x[0.6,0.8]@end"].between(0.6001, 0.601).all()


def test_failed_runs_are_rows_with_their_error(scheduler, tmp_path):
    spec = {
        "base": L_FRAME,
        "cases": [{"members[0].elements": 0}, {"members[0].elements": 2}, {"loads.point[0].force": [0.0, -1e9]}],
    }
    table = run_sweep(spec, tmp_path / "out", scheduler=scheduler, progress=False)
    assert len(table) == 3
    assert table.loc[0, "error"].startswith("l_frame.toml: members[0]: member 'column': number of elements")
    assert pd.isna(table.loc[1, "error"]) and not math.isnan(table.loc[1, "force_strain[beam.start]@end"])
    assert table.loc[2, "error"].startswith("solver failed: ")
    assert math.isnan(table.loc[0, "force_strain[beam.start]@end"])
    assert run_command(tmp_path / "sweep.toml", "--out", tmp_path / "x") == 2  # no such sweep file


def test_resume_skips_the_runs_done_and_numbers_new_ones_on(scheduler, tmp_path, capsys):
    out = tmp_path / "out"
    first = run_sweep(SMALL_GRID, out, scheduler=scheduler)
    assert "4 runs (0 done earlier)" in capsys.readouterr().err
    again = run_sweep(SMALL_GRID, out, scheduler=scheduler)
    assert "all 4 runs are in" in capsys.readouterr().err
    pd.testing.assert_frame_equal(again, first)  # task_time_s too: nothing ran again
    wider = SMALL_GRID | {"grid": SMALL_GRID["grid"] | {"members[*].elements": [2, 4, 8]}}
    third = run_sweep(wider, out, scheduler=scheduler)
    assert "2 runs (4 done earlier)" in capsys.readouterr().err
    assert list(third["run"]) == [0, 1, 2, 3, 4, 5]
    pd.testing.assert_frame_equal(third.iloc[:4], first)
    assert list(third["members[*].elements"][4:]) == [8, 8]
    assert not list(out.glob(".*.partial"))


def test_parquet_and_csv_agree_and_the_command_exit_codes(scheduler, tmp_path):
    import tomli_w

    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps(SMALL_GRID | {"cases": [{"analysis.load_steps": 2}, {"analysis.load_steps": 0}]}))
    out = tmp_path / "out"
    assert run_command(path, "--out", out, "--scheduler", scheduler, "--keep-results", "-q") == 1  # load_steps 0 fails
    parquet = pd.read_parquet(out / "runs.parquet")
    csv = pd.read_csv(out / "runs.csv")
    assert len(parquet) == 8 and parquet["error"].notna().sum() == 4
    pd.testing.assert_frame_equal(parquet.fillna({"error": ""}), csv.fillna({"error": ""}), check_dtype=False)
    kept = sorted(p.name for p in (out / "results").iterdir())
    assert kept == [f"run-{r:04d}.h5" for r in parquet["run"][parquet["error"].isna()]]
    assert run_command(path, "--out", out, "--scheduler", scheduler, "-q") == 1  # the earlier failures stay
    good = tmp_path / "good.toml"
    good.write_text(tomli_w.dumps(SMALL_GRID))
    assert run_command(good, "--out", tmp_path / "good", "--scheduler", scheduler, "-q") == 0
    assert run_command(good, "--out", path, "--scheduler", scheduler, "-q") == 2  # --out is a file


def test_a_local_cluster_started_by_the_sweep(tmp_path):
    table = run_sweep({"base": L_FRAME, "cases": [{"members[*].elements": 2}]}, workers=1, progress=False)
    assert len(table) == 1 and table["error"].isna().all()


def test_the_core_imports_none_of_the_sweep_dependencies():
    import subprocess
    import sys

    code = "import sys, ancf, ancf.sweep; print(sorted({'dask', 'pandas', 'pyarrow', 'tomli_w'} & set(sys.modules)))"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip() == "[]"


def test_a_missing_dependency_names_the_extra(monkeypatch):
    import importlib.util

    from ancf.sweep.run import MissingDependency, require_dependencies

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pyarrow" else real(name, *a))
    with pytest.raises(MissingDependency, match=r"need pyarrow, not installed: pip install 'ancf\[sweep\]'"):
        require_dependencies()


def test_retry_failed_runs_the_failed_ones_again_under_their_numbers(scheduler, tmp_path, capsys):
    spec = {"base": L_FRAME, "grid": {"analysis.load_steps": [0, 2, 3]}}
    first = run_sweep(spec, tmp_path, scheduler=scheduler)
    assert list(first["error"].notna()) == [True, False, False]
    run_sweep(spec, tmp_path, scheduler=scheduler)
    assert "all 3 runs are in" in capsys.readouterr().err
    again = run_sweep(spec, tmp_path, scheduler=scheduler, retry_failed=True)
    assert "1 run (2 done earlier)" in capsys.readouterr().err
    assert list(again["run"]) == [0, 1, 2] and again.loc[0, "error"] == first.loc[0, "error"]
    pd.testing.assert_frame_equal(again.iloc[1:], first.iloc[1:])


def test_progress_estimates_the_time_left():
    import io

    from ancf.sweep.progress import Progress

    stream = io.StringIO()
    progress = Progress(4, stream=stream)
    progress.start -= 30.0  # as if the first run had taken 30 s
    progress.update(failed=False)
    assert progress.line() == "  1/4 runs done, 0 failed, 30 s, about 1 min 30 s left"
    for failed in (True, False, False):
        progress.update(failed)
    assert stream.getvalue().endswith("\r  4/4 runs done, 1 failed, 30 s\n")


def test_a_sweep_over_the_keys_of_a_model_in_space(scheduler, tmp_path):
    """A sweep of the tripod (a model in space) over its load vector and the legs' meshes: every run
    done, the top's x, y and z collected, and the extra sag of the extra 1000 N that of the truss of
    its legs, 1000 N L / (3 EA cos^2 alpha) (the legs: 2 cm steel squares, L = sqrt(3.25) m)."""
    spec = {
        "base": str(EXAMPLES / "tripod.toml"),
        "grid": {
            "loads.gravity": [[0.0, 0.0, 0.0]],  # (the legs' weight bends them, and a bent leg is softer)
            "members[*].elements": [2, 4],
            "loads.point[0].force": [[0.0, 0.0, -1000.0], [0.0, 0.0, -2000.0]],
        },
        "collect": {"points": [[0.0, 0.0, 1.5]]},
    }
    table = run_sweep(spec, tmp_path / "out", scheduler=scheduler, progress=False)
    assert table["error"].isna().all() and len(table) == 4
    assert (table["x[0,0,1.5]@end"].abs() < 1e-9).all() and (table["y[0,0,1.5]@end"].abs() < 1e-9).all()
    z = table["z[0,0,1.5]@end"].to_numpy().reshape(2, 2)  # (meshes, loads), the last key fastest
    L = math.sqrt(3.25)
    truss = 1000.0 * L / (3 * 2e11 * 0.02**2 * (1.5 / L) ** 2)
    assert (z[:, 0] - z[:, 1]) == pytest.approx([truss, truss], rel=1e-4)
