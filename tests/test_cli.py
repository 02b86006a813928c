"""The `ancf` command as a user runs it, in a subprocess: outputs, exit codes, messages, no-overwrite."""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest
from specializations import SPECIALIZATIONS

import ancf
from ancf import cli, compile_cache
from ancf.io import read_model
from ancf.warm_up import COMMON

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
L_FRAME = EXAMPLES / "l_frame.toml"
STEPPED = EXAMPLES / "stepped_beam.toml"


def ancf_cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "ancf", *map(str, args)], capture_output=True, text=True, timeout=300, cwd=cwd
    )


def python(code: str, *args, env=None, cwd=None):
    """Run Python code in a fresh interpreter (args in sys.argv[1:])."""
    return subprocess.run(
        [sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, timeout=300, env=env, cwd=cwd
    )


def without_compiling(stderr: str) -> list[str]:
    """The lines of stderr but the notice that Numba is compiling (when the cache lacks a kernel)."""
    return [line for line in stderr.splitlines() if line != cli.COMPILING]


def edited(source: Path, tmp_path: Path, *pairs, name="model.toml") -> Path:
    text = source.read_text()
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def snapshot(directory: Path) -> dict:
    return {p.relative_to(directory): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def assert_clean_error(proc, code, *fragments):
    assert proc.returncode == code, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


@pytest.fixture(scope="module")
def static_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("static") / "out"
    proc = ancf_cli("run", L_FRAME, "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_help_explains_the_commands():
    top = ancf_cli("--help")
    assert top.returncode == 0
    for text in ("run", "plot", "model file", "exit codes", "examples/stepped_beam.toml"):
        assert text in top.stdout
    run = ancf_cli("run", "--help")
    assert run.returncode == 0
    for text in ("results.h5", "summary.json", "shape.pvd", "--t-end", "--out DIR", "ParaView"):
        assert text in run.stdout
    paper = ancf_cli("paper", "--help")
    assert paper.returncode == 0
    for text in ("joint_strains.csv", "report.md", "--quick", "results/paper"):
        assert text in paper.stdout


def test_static_run_prints_the_joint_strains(static_run):
    out, proc = static_run
    assert sorted(p.name for p in out.iterdir()) == ["joints.pvd", "results.h5", "shape.pvd", "summary.json", "vtk"]
    assert "static analysis" in proc.stdout and "column end" in proc.stdout and "beam start" in proc.stdout
    assert "the joint strain is the force-balance one" in proc.stdout
    assert not list(out.parent.glob(".out.*")), "temporary directories left behind"


def test_summary_json_has_both_joint_strains(static_run):
    out, _ = static_run
    summary = json.loads((out / "summary.json").read_text())
    model = read_model(L_FRAME)
    assert summary["format"] == "ancf-results" and summary["model"]["name"] == model.name
    assert summary["analysis"] == model.analysis.settings()
    assert summary["statistics"]["load_steps"] == 2 and summary["statistics"]["newton_iterations"] >= 2
    (output,) = summary["outputs"]
    column, beam = output["joint_sides"]
    assert (column["member"], column["end"], beam["member"], beam["end"]) == ("column", "end", "beam", "start")
    assert (column["x"], column["y"]) == (0.0, 0.8)
    # method T: equal kinematic strains; force balance: the column carries the 1 N load, the beam the 0.3 N
    assert column["strain"] == beam["strain"]
    EA_column, EA_beam = (model.structure.member(n).EA for n in ("column", "beam"))
    assert column["force_strain"] == pytest.approx(-1.0 / EA_column, rel=0.01)
    assert beam["force_strain"] == pytest.approx(0.3 / EA_beam, rel=0.01)


def test_hdf5_holds_what_post_processing_gives(static_run):
    out, _ = static_run
    system = read_model(L_FRAME).system
    with h5py.File(out / "results.h5") as f:
        assert f.attrs["format"] == "ancf-results" and f.attrs["analysis"] == "static"
        assert f.attrs["model_source"] == L_FRAME.read_text()
        assert f["time"][:].tolist() == [1.0]
        q = f["q"][0]
        assert f["q"].shape == (1, system.n) and f["lam"].shape == (1, system.m)
        for m in system.structure.members:
            assert np.array_equal(f[f"members/{m.name}/node_coordinates"][0], ancf.member_nodes(system, q, m.name))
            assert np.array_equal(f[f"members/{m.name}/node_reference"][[0, -1], :2], [m.start, m.end])
        beam = ancf.member_values(system, q, "beam", ancf.sample_points(system, "beam"))
        assert np.array_equal(f["members/beam/s"][:], beam.s)
        assert np.allclose(f["members/beam/strain"][0], beam.strain, rtol=0, atol=1e-15)
        assert f["members/beam/strain"].attrs["units"] == "1" and f["members/beam/moment"].attrs["units"] == "N m"
        assert np.allclose(f["members/beam/moment"][0], beam.moment)
        assert np.allclose(f["members/beam/position"][0], beam.position)
        assert f["members/beam"].attrs["index"] == 1
        assert f["energy/strain"][0] == pytest.approx(system.energies(q, 0 * q)[1])
        assert f["energy/total"][0] == pytest.approx(f["energy/strain"][0] + f["energy/potential"][0])
        # linear statics: the strain energy is half the work of the load, F.(q - q0) = -(V - V0)
        work = -(f["energy/potential"][0] + system.external_force @ system.q0)
        assert f["energy/strain"][0] == pytest.approx(0.5 * work, rel=1e-3)
        sides = ancf.joint_sides(system, q)
        assert list(f["joint_sides"].attrs["member"]) == [s.member for s in sides]
        assert np.allclose(f["joint_sides/force_strain"][0], [s.force_strain for s in sides])


def read_vtp(path: Path):
    """A .vtp file read by VTK's own XML reader (what ParaView uses)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, path
    data = reader.GetOutput()
    arrays = data.GetPointData()
    point_data = {arrays.GetArrayName(i): vtk_to_numpy(arrays.GetArray(i)) for i in range(arrays.GetNumberOfArrays())}
    return data, vtk_to_numpy(data.GetPoints().GetData()), point_data


def test_vtk_collection_and_files_parse(static_run):
    out, _ = static_run
    collection = ET.parse(out / "shape.pvd").getroot()
    datasets = collection.findall("Collection/DataSet")
    assert [float(d.get("timestep")) for d in datasets] == [1.0]
    data, points, point_data = read_vtp(out / datasets[0].get("file"))
    with h5py.File(out / "results.h5") as f:
        members = ("column", "beam")
        sampled = [f[f"members/{m}"] for m in members]  # the sample points, where the strain means something
        position = np.vstack([g["position"][0] for g in sampled])
        reference = np.vstack([g["reference_position"][:] for g in sampled])
        strain = np.concatenate([g["strain"][0] for g in sampled])
        sides_force_strain = f["joint_sides/force_strain"][0]
    assert data.GetNumberOfPoints() == len(position) and data.GetNumberOfLines() == 2
    np.testing.assert_array_equal(points[:, :2], position)
    np.testing.assert_allclose(points[:, :2] - point_data["displacement"][:, :2], reference, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(point_data["strain"], strain)
    assert {"axial_force", "curvature", "moment"} <= point_data.keys()
    joints = ET.parse(out / "joints.pvd").getroot().findall("Collection/DataSet")
    joint_data, joint_points, joint_values = read_vtp(out / joints[0].get("file"))
    assert joint_data.GetNumberOfPoints() == 2  # the two member ends at the corner
    np.testing.assert_allclose(joint_points[:, :2], [[0.0, 0.8], [0.0, 0.8]], atol=1e-3)
    np.testing.assert_array_equal(joint_values["force_strain"], sides_force_strain)


def test_dynamic_run_shortened_with_t_end(tmp_path):
    out = tmp_path / "out"
    proc = ancf_cli("run", STEPPED, "--out", out, "--t-end", "0.05", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    summary = json.loads((out / "summary.json").read_text())
    assert [o["time"] for o in summary["outputs"]] == [0.05]  # 0.6 and 2.5 dropped, t_end added
    assert summary["statistics"]["steps"] == 5 and summary["analysis"]["t_end"] == 0.05
    with h5py.File(out / "results.h5") as f:
        assert f.attrs["analysis"] == "dynamic"
        assert f["time"][:].tolist() == [0.05]
        assert f["lam"].shape == (1, 1) and np.all(np.isfinite(f["a"][:]))
        assert f["energy/kinetic"][0] > 0
        assert f["constraint_residual"][0] < 1e-8


@pytest.mark.parametrize(
    "pairs, fragments",
    [
        ((("elements = 4", "elements = = 4"),), ["not valid TOML", "line"]),
        ((("elements = 4", "elemnts = 4"),), ["members[0].elemnts: unknown key; did you mean 'elements'?"]),
        ((('section = "beam"', 'section = "girder"'),), ["members[1].section: no section called 'girder'"]),
        (
            (("[[supports]]", '[[joints]]\npoint = [0.6, 0.0]\nmethod = "constraint"\n\n[[supports]]'),),
            ["joints[0]: joint at (0.6, 0.0): no member ends there"],
        ),  # fmt: skip
        ((("load_steps = 2", "load_steps = 0"),), ["analysis.load_steps: must be at least 1"]),
    ],
)
def test_bad_model_file_exit_code_2_names_file_and_key(tmp_path, pairs, fragments):
    path = edited(L_FRAME, tmp_path, *pairs)
    proc = ancf_cli("run", path, "--out", tmp_path / "out")
    assert_clean_error(proc, 2, "ancf: error: ", str(path), *fragments)
    assert not (tmp_path / "out").exists()


def test_output_instant_beyond_t_end(tmp_path):
    path = edited(STEPPED, tmp_path, ("output_times = [0.6, 2.5]", "output_times = [0.6, 3.0]"))
    proc = ancf_cli("run", path, "--out", tmp_path / "out")
    assert_clean_error(proc, 2, str(path), "analysis.output_times[1]: the instant 3.0 is outside [0, t_end = 2.5]")


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["run", "missing.toml", "--out", "out"], "missing.toml: cannot read the model file"),
        (["run", L_FRAME, "--out", "out", "--t-end", "0.1"], "--t-end: "),
        (["run", STEPPED, "--out", "out", "--t-end", "inf"], "--t-end must be a positive number of seconds, got inf"),
        (["run", STEPPED, "--out", "out", "--t-end", "nan"], "--t-end must be a positive number of seconds, got nan"),
        (["run", STEPPED, "--out", "a_file"], "--out a_file: exists and is not a directory"),
        (["plot", L_FRAME, "--out", "figs"], "cannot open as HDF5"),
        (["plot", STEPPED, "--out", "a_file"], "cannot open as HDF5"),
    ],
)
def test_usage_errors_exit_code_2(tmp_path, args, fragment):
    (tmp_path / "a_file").write_text("keep me")
    proc = ancf_cli(*args, cwd=tmp_path)
    assert_clean_error(proc, 2, fragment)
    assert (tmp_path / "a_file").read_text() == "keep me"


def test_missing_arguments_are_usage_errors():
    proc = ancf_cli("run", L_FRAME)
    assert proc.returncode == 2 and "--out" in proc.stderr and "Traceback" not in proc.stderr


def failing_model(tmp_path):
    """The L-frame under a load far too large for one load step of two Newton iterations."""
    return edited(
        L_FRAME,
        tmp_path,
        ("force = [0.3, -1.0]", "force = [0.0, -1.0e7]"),
        ("load_steps = 2", "load_steps = 1\nmax_iterations = 2"),
        name="failing.toml",
    )


def test_a_failed_run_leaves_the_earlier_results_as_they_were(tmp_path):
    out = tmp_path / "results"
    first = ancf_cli("run", STEPPED, "--out", out, "--t-end", "0.03", "-q")
    assert first.returncode == 0, first.stderr
    before = snapshot(out)
    assert sorted(p.name for p in (out / "vtk").iterdir()) == ["joints_0000.vtp", "shape_0000.vtp"]
    failed = ancf_cli("run", failing_model(tmp_path), "--out", out)
    assert_clean_error(failed, 1, "ancf: solver failed: statics: the load step", "load_steps")
    assert failed.stderr.strip().endswith(
        f"No results were written (a static analysis has no partial results); the earlier {out} is left as it was"
    )
    assert snapshot(out) == before
    bad = edited(L_FRAME, tmp_path, ("kind = ", "knd = "), name="bad.toml")
    assert_clean_error(ancf_cli("run", bad, "--out", out), 2, "supports[0].knd")
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "failing.toml", "results"]
    # a successful run replaces the files of the earlier one
    again = ancf_cli("run", STEPPED, "--out", out, "--t-end", "0.03", "-q")
    assert again.returncode == 0 and snapshot(out).keys() == before.keys()
    third = ancf_cli("run", L_FRAME, "--out", out, "-q")
    assert third.returncode == 0, third.stderr
    assert json.loads((out / "summary.json").read_text())["model"]["name"] == "L-frame under a tip load"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "failing.toml", "results"]


def test_a_directory_that_ancf_did_not_write_is_not_replaced(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    proc = ancf_cli("run", L_FRAME, "--out", tmp_path)
    assert_clean_error(proc, 2, "not written by 'ancf run'")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_plot_makes_png_figures(static_run, tmp_path):
    out, _ = static_run
    proc = ancf_cli("plot", out / "results.h5", "--out", tmp_path / "figs", "--scale", "1000")
    assert proc.returncode == 0, proc.stderr
    for name in ("strain.png", "shape.png"):
        assert (tmp_path / "figs" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_into_a_file_is_a_usage_error(static_run, tmp_path):
    (tmp_path / "a_file").write_text("keep me")
    proc = ancf_cli("plot", static_run[0] / "results.h5", "--out", tmp_path / "a_file")
    assert_clean_error(proc, 2, "a_file: cannot write the figures there")
    assert (tmp_path / "a_file").read_text() == "keep me"


def test_an_internal_error_is_one_line_and_its_traceback_on_request(tmp_path):
    """A bug of ours (here: a broken model reader, patched in) is one line, exit 1; ANCF_TRACEBACK=1 shows it."""
    code = (
        "import sys, ancf.io.model_file as m\n"
        "def broken(path): raise ZeroDivisionError('division by zero')\n"
        "import ancf.io; ancf.io.read_model = broken\n"
        "from ancf.cli import main; sys.exit(main(sys.argv[1:]))\n"
    )
    proc = python(code, "run", L_FRAME, "--out", tmp_path / "out")
    assert_clean_error(proc, 1, "ancf: internal error: ZeroDivisionError: division by zero", "ANCF_TRACEBACK=1")
    shown = python(code, "run", L_FRAME, "--out", tmp_path / "out", env={**os.environ, "ANCF_TRACEBACK": "1"})
    assert shown.returncode == 1 and "Traceback" in shown.stderr


def test_animate_writes_a_gif_of_the_loading_and_refuses_other_suffixes(static_run, tmp_path):
    out, _ = static_run
    gif = tmp_path / "movies" / "shape.gif"
    proc = ancf_cli("animate", out / "results.h5", "--out", gif, "--scale", "1000", "--fps", "5")
    assert proc.returncode == 0, proc.stderr
    assert gif.read_bytes()[:6] == b"GIF89a"
    assert f"wrote {gif}" in proc.stdout
    proc = ancf_cli("animate", out / "results.h5", "--out", tmp_path / "shape.avi")
    assert_clean_error(proc, 2, "shape.avi", ".gif or .mp4")
    proc = ancf_cli("animate", out / "results.h5", "--out", tmp_path / "shape.gif", "--fps", "0")
    assert_clean_error(proc, 2, "--fps")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["movies"]


def test_a_modal_run_prints_and_writes_the_frequencies(tmp_path):
    model = edited(L_FRAME, tmp_path, ('type = "static"', 'type = "modal"\nmodes = 3\nabout = "static"'))
    proc = ancf_cli("run", model, "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    hz = [m["frequency_hz"] for m in summary["modes"]]
    assert len(hz) == 3 and hz == sorted(hz) and hz[0] > 0
    for k, f in enumerate(hz, start=1):
        assert f"mode {k:2d}  {f:12.6g} Hz" in proc.stdout
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        assert f["modes"].attrs["about"] == "static"
        np.testing.assert_allclose(f["modes"]["frequency"][:], hz, rtol=1e-12)
    assert (tmp_path / "out" / "modes.pvd").exists()


def test_modes_about_the_reference_print_no_joint_strains(tmp_path):
    proc = ancf_cli("run", EXAMPLES / "portal_modes.toml", "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    assert "modes about the reference state:" in proc.stdout and "joint strains" not in proc.stdout


def test_console_script():
    script = Path(sys.executable).with_name("ancf")
    if not script.exists():
        pytest.skip("the ancf console script is not installed next to this Python")
    proc = subprocess.run([script, "--version"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == f"ancf {ancf.__version__}"


# What a new user meets: `python -m ancf`, a quick --help, a closed pipe, a failed run, compiling.


def test_python_dash_m_ancf_is_the_command():
    version = ancf_cli("--version")
    assert version.returncode == 0 and version.stdout.strip() == f"ancf {ancf.__version__}"
    usage = ancf_cli()
    assert usage.returncode == 2 and usage.stderr.startswith("usage: ancf ")


HEAVY = ("numba", "scipy", "numpy", "h5py", "matplotlib")


def test_help_and_version_import_neither_numba_nor_scipy():
    code = f"""
import sys
from ancf import cli
for argv in (["--help"], ["run", "--help"], ["warm-up", "--help"], ["--version"]):
    try:
        cli.main(argv)
    except SystemExit as exit:
        assert exit.code == 0, (argv, exit.code)
print("loaded:", [m for m in {HEAVY!r} if m in sys.modules])
"""
    proc = python(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "loaded: []"


def test_the_console_scripts_help_imports_no_numba():
    script = Path(sys.executable).with_name("ancf")
    if not script.exists():
        pytest.skip("the ancf console script is not installed next to this Python")
    env = dict(os.environ, PYTHONPROFILEIMPORTTIME="1")
    proc = subprocess.run([script, "--help"], capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode == 0 and "usage: ancf" in proc.stdout
    imported = [line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines() if line.startswith("import time:")]
    assert "ancf.cli" in imported
    assert [m for m in imported if m.split(".")[0] in HEAVY] == []


def test_a_closed_pipe_ends_ancf_run_quietly(tmp_path):
    """(argparse's --help already ignores a closed pipe.)"""
    args = ["run", L_FRAME, "--out", tmp_path / "out"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "ancf", *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    proc.stdout.close()  # the reader has gone before ancf prints (`ancf run ... | true`, `| head -1` of more)
    try:
        stderr = proc.stderr.read()
        code = proc.wait(timeout=300)
    finally:
        proc.kill()
    assert without_compiling(stderr) == [], stderr  # no BrokenPipeError, no traceback
    assert code == 141  # as for SIGPIPE
    # the results are written before the summary is printed
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["format"] == "ancf-results"


def test_ancf_run_piped_into_head(tmp_path):
    if shutil.which("bash") is None or shutil.which("head") is None:
        pytest.skip("needs bash and head")
    command = f"set -o pipefail; '{sys.executable}' -m ancf run '{L_FRAME}' --out '{tmp_path / 'out'}' | head -1"
    proc = subprocess.run(["bash", "-c", command], capture_output=True, text=True, timeout=300)
    assert proc.stdout.startswith("L-frame under a tip load: static analysis, ")
    assert len(proc.stdout.splitlines()) == 1
    assert without_compiling(proc.stderr) == [], proc.stderr
    assert proc.returncode in (0, 141)


def failing_dynamic_model(tmp_path, output_times="[0.6, 2.5]"):
    """The stepped beam with a Newton that cannot converge: it fails at t = 0 after 30 halvings."""
    return edited(
        STEPPED,
        tmp_path,
        ("rho_inf = 0.8", "rho_inf = 0.8\nmax_iterations = 1\nnewton_rtol = 1e-300\nnewton_xtol = 1e-300"),
        ("output_times = [0.6, 2.5]", f"output_times = {output_times}"),
        name="failing_dynamic.toml",
    )


@pytest.mark.parametrize("output_times, kept", [("[0.6, 2.5]", 0), ("[0.0, 0.6, 2.5]", 1)])
def test_a_failed_dynamic_solve_says_what_err_trajectory_keeps(tmp_path, output_times, kept):
    model = read_model(failing_dynamic_model(tmp_path, output_times))
    a = model.analysis
    with pytest.raises(ancf.SolverError) as info:
        ancf.solve_dynamic(model.system, a.t_end, a.step, a.integrator, a.newton, output_times=a.output_times)
    message = str(info.value)
    assert message.startswith("dynamics: Newton failed at t = 0 s") and "up to t =" not in message
    assert len(info.value.trajectory.t) == kept
    assert message.endswith(f"Output instants kept in err.trajectory: {kept}.")


def test_a_failed_dynamic_run_says_that_it_wrote_nothing_when_no_instant_was_reached(tmp_path):
    model, out = failing_dynamic_model(tmp_path), tmp_path / "results"
    proc = ancf_cli("run", model, "--out", out)
    assert_clean_error(
        proc,
        1,
        "ancf: solver failed: dynamics: Newton failed at t = 0 s",
        f"No results were written (no output instant was reached); {out} was not created",
    )
    assert "kept" not in proc.stderr and "err.trajectory" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["failing_dynamic.toml"]
    assert ancf_cli("run", STEPPED, "--out", out, "--t-end", "0.02", "-q").returncode == 0
    before = snapshot(out)
    proc = ancf_cli("run", model, "--out", out)
    assert_clean_error(proc, 1, f"No results were written (no output instant was reached); the earlier {out} is left")
    assert snapshot(out) == before


def test_a_failed_dynamic_run_writes_the_instants_it_reached_marked_incomplete(tmp_path):
    model, out = failing_dynamic_model(tmp_path, "[0.0, 0.6, 2.5]"), tmp_path / "results"
    proc = ancf_cli("run", model, "--out", out)
    assert_clean_error(
        proc,
        1,
        "ancf: solver failed: dynamics: Newton failed at t = 0 s",
        f'Wrote the 1 output instant up to t = 0 s to {out}/, marked incomplete ("complete": false in summary.json)',
    )
    assert "kept" not in proc.stderr and "err.trajectory" not in proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["error"].startswith("solver failed: dynamics: Newton failed")
    assert [o["time"] for o in summary["outputs"]] == [0.0]
    with h5py.File(out / "results.h5") as f:
        assert f["time"][:].tolist() == [0.0]
    complete = ancf_cli("run", STEPPED, "--out", out, "--t-end", "0.02", "-q")
    assert complete.returncode == 0 and json.loads((out / "summary.json").read_text())["complete"] is True


def test_the_run_reports_compiling_apart_from_the_analysis(static_run, tmp_path):
    """Whether the cache had the kernels or not, the first run says so consistently; the next run of
    the same kind of model finds them cached."""
    out, first = static_run
    compiled = json.loads((out / "summary.json").read_text())["statistics"]["compile_time_s"]
    assert (cli.COMPILING in first.stderr) == (compiled > 0) == ("compiling the kernels first: " in first.stdout)
    again = ancf_cli("run", L_FRAME, "--out", tmp_path / "again")
    assert again.returncode == 0 and again.stderr == ""
    statistics = json.loads((tmp_path / "again" / "summary.json").read_text())["statistics"]
    assert statistics["compile_time_s"] == 0.0 and "compiling the kernels" not in again.stdout
    assert 0.0 < statistics["wall_time_s"] < 5.0


COMPILING_RUN = """
import sys
import numpy as np
from numba import njit
import ancf.analysis
import ancf.warm_up
from ancf import cli

@njit  # not cached: compiled in this process, once for each signature
def fresh(a, b):
    return np.linalg.solve(a, b)

warm_up, solve_static = ancf.warm_up.warm_up, ancf.analysis.solve_static

def warm_up_compiling(*args, **kwargs):
    fresh(np.eye(2), np.ones(2))
    return warm_up(*args, **kwargs)

def solve_static_compiling(*args, **kwargs):  # the analysis's: what a warm-up missed is compiled there
    fresh(np.eye(2, dtype=np.complex128), np.ones(2, dtype=np.complex128))
    return solve_static(*args, **kwargs)

ancf.warm_up.warm_up, ancf.analysis.solve_static = warm_up_compiling, solve_static_compiling
sys.exit(cli.main(sys.argv[1:]))
"""


def test_compiling_is_announced_once_and_timed_apart_from_the_analysis(tmp_path):
    out = tmp_path / "out"
    proc = python(COMPILING_RUN, "run", L_FRAME, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [cli.COMPILING]  # at the first compilation, once
    statistics = json.loads((out / "summary.json").read_text())["statistics"]
    # the two compilations take a second or more; the analysis of the L-frame milliseconds
    assert statistics["compile_time_s"] > 1.0
    assert statistics["wall_time_s"] < 0.5
    assert f"compiling the kernels first: {statistics['compile_time_s']:.3g} s (not in the time above" in proc.stdout
    quiet = python(COMPILING_RUN, "run", L_FRAME, "--out", out, "-q")
    assert quiet.returncode == 0 and quiet.stdout == quiet.stderr == ""


COVERAGE = (
    SPECIALIZATIONS
    + """
from dataclasses import replace
from ancf.warm_up import warm_up_for
from ancf.io import read_model

model = read_model(sys.argv[1])
s, a = model.system, model.analysis
assert warm_up_for(s, a)
before = specializations()
if a.kind == "dynamic":
    model = replace(model, analysis=a.until(3 * a.step))
    for progress in (None, lambda t: None):  # `ancf run` shows progress in a terminal, not in a pipe
        model.solve(progress=progress)
else:
    model.solve()
print("specialized during the analysis:", {k: n for k, n in specializations().items() if n != before.get(k, 0)})
"""
)


@pytest.mark.parametrize("example", ["stepped_beam", "folded_beam", "l_frame", "braced_frame", "portal_modes"])
def test_the_warm_up_of_a_run_has_every_kernel_its_analysis_calls(example):
    """In a fresh process the warm-up of `ancf run` loads (or compiles) every specialization of the
    compiled functions that the analysis then calls: none is added during the analysis."""
    proc = python(COVERAGE, EXAMPLES / f"{example}.toml")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "specialized during the analysis: {}"


@pytest.mark.parametrize("description, structure, kind", COMMON, ids=[c[0] for c in COMMON])
def test_the_warm_up_structures_are_what_they_say(description, structure, kind):
    s = structure()
    system = ancf.System(s)
    if kind == "static":  # (the chain of the dynamic one swings about its pin)
        system.check_supported()
    solver = "sparse" if "(sparse solver)" in description else "banded"
    assert system.linear_solver().describe().startswith(solver)
    assert {m.kind for m in s.members} == ({"beam", "bar"} if "bars" in description else {"beam"})
    assert description.endswith(f"{kind}s")


def test_ancf_warm_up_compiles_and_then_finds_the_kernels_cached():
    first = ancf_cli("warm-up")
    assert first.returncode == 0, first.stderr
    for description, _, _ in COMMON:
        assert f"  {description}: " in first.stdout
    last = first.stdout.splitlines()[-1]
    assert last.startswith(("ancf warm-up: compiled the kernels in ", "ancf warm-up: the kernels were cached already"))
    assert (cli.COMPILING in first.stderr) == last.startswith("ancf warm-up: compiled")
    again = ancf_cli("warm-up")
    assert again.returncode == 0 and again.stderr == ""
    assert again.stdout.splitlines()[-1].startswith("ancf warm-up: the kernels were cached already")


def test_make_warms_the_cache_at_set_up():
    if shutil.which("make") is None:
        pytest.skip("needs make")
    proc = subprocess.run(["make", "-n", "-B", ".venv/.installed"], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    install = next(i for i, line in enumerate(lines) if "pip install" in line and "-e" in line)
    warm_up = next(i for i, line in enumerate(lines) if line.endswith("ancf warm-up"))
    stamp = next(i for i, line in enumerate(lines) if line.startswith("touch"))
    assert install < warm_up < stamp


def test_the_cache_dir_is_left_alone_when_set_or_writable(tmp_path):
    env = {"NUMBA_CACHE_DIR": "/somewhere"}
    assert compile_cache.configure_cache_dir(read_only_package(tmp_path), env) is None
    assert env == {"NUMBA_CACHE_DIR": "/somewhere"}
    (tmp_path / "writable").mkdir()
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
    assert compile_cache.configure_cache_dir(tmp_path / "writable", env) is None
    assert "NUMBA_CACHE_DIR" not in env  # Numba's default: next to the sources


def read_only_package(tmp_path) -> Path:
    """A package directory in which nothing can be cached, for root too: its __pycache__ is a file."""
    package = tmp_path / "site" / "pkg"
    package.mkdir(parents=True, exist_ok=True)
    (package / "__pycache__").write_text("")
    return package


def test_a_read_only_install_caches_in_the_user_cache_dir(tmp_path, monkeypatch):
    package = read_only_package(tmp_path)
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
    assert compile_cache.configure_cache_dir(package, env) is None
    assert env["NUMBA_CACHE_DIR"] == str(tmp_path / "xdg" / "ancf")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for env in ({}, {"XDG_CACHE_HOME": "relative/paths/are/ignored"}):
        assert compile_cache.configure_cache_dir(package, env) is None
        assert env["NUMBA_CACHE_DIR"] == str(tmp_path / "home" / ".cache" / "ancf")


def test_with_nothing_writable_the_kernels_are_compiled_every_run(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(compile_cache, "NOTICE", None)
    package = read_only_package(tmp_path)
    (tmp_path / "a_file").write_text("")
    env = {"XDG_CACHE_HOME": str(tmp_path / "a_file" / "cache")}  # cannot be created
    notice = compile_cache.configure_cache_dir(package, env)
    assert notice == compile_cache.NOTICE and "they are compiled on every run" in notice
    assert str(package / "__pycache__") in notice and str(tmp_path / "a_file" / "cache" / "ancf") in notice
    temporary = Path(env["NUMBA_CACHE_DIR"])
    assert temporary.is_dir() and temporary.parent == Path(tempfile.gettempdir())
    shutil.rmtree(temporary)
    # the command says so when it compiles, in one line; -q: nothing
    assert cli._compiling(quiet=True) is None
    cli._compiling(quiet=False)()
    assert capsys.readouterr().err.splitlines() == [f"ancf: {notice}; compiling them now (up to a minute or so) ..."]


IMPORT_REPORT = """
import os
import ancf
from ancf.system import energies  # a cached kernel: Numba sets up its cache when it is defined
print(ancf.__file__)
print(os.environ.get("NUMBA_CACHE_DIR"))
print(energies._cache._cache_path)
print(ancf.compile_cache.NOTICE)
"""


@pytest.mark.parametrize("user_cache", ["writable", "not writable"])
def test_a_read_only_install_imports_and_caches_where_it_can(tmp_path, user_cache):
    site = tmp_path / "site"
    shutil.copytree(ROOT / "src" / "ancf", site / "ancf", ignore=shutil.ignore_patterns("__pycache__"))
    for package in [site / "ancf", *(p for p in (site / "ancf").rglob("*") if p.is_dir())]:
        (package / "__pycache__").write_text("")  # nothing can be written next to the sources
    (tmp_path / "a_file").write_text("")
    xdg = tmp_path / "xdg" if user_cache == "writable" else tmp_path / "a_file" / "cache"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(xdg), PYTHONDONTWRITEBYTECODE="1")
    proc = python(IMPORT_REPORT, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    file, cache_dir, kernel_cache, notice = proc.stdout.splitlines()
    assert Path(file) == site / "ancf" / "__init__.py"
    assert kernel_cache.startswith(cache_dir)
    if user_cache == "writable":
        assert cache_dir == str(xdg / "ancf") and notice == "None"
    else:
        assert Path(cache_dir).parent == Path(tempfile.gettempdir()) and "compiled on every run" in notice
        assert not Path(cache_dir).exists()  # removed at exit


def test_the_licence_is_an_spdx_expression():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    project = pyproject["project"]
    assert project["license"] == "BSD-3-Clause" and project["license-files"] == ["LICENSE"]
    assert (ROOT / "LICENSE").read_text().startswith("BSD 3-Clause License")
    assert "setuptools>=77" in pyproject["build-system"]["requires"]  # the first to read these fields


PULLED_ROD = """
[[materials]]
name = "rubbery"
E = 1.0e9
density = 1000.0

[[sections]]
name = "S"
width = 0.01
height = 0.01

[[members]]
name = "rod"
start = [0.0, 0.0]
end = [1.0, 0.0]
section = "S"
material = "rubbery"
elements = 2

[[supports]]
point = [0.0, 0.0]
kind = "clamped"

[[loads.point]]
point = [1.0, 0.0]
force = [2000.0, 0.0]

[analysis]
type = "static"
load_steps = 4
"""


def test_warnings_are_told_on_stderr_and_kept_in_the_summary(tmp_path):
    """A rod pulled to 2 % strain: the run works (exit 0) but beyond the linear material's range; a
    member crossing another without a joint is allowed, and told."""
    path = tmp_path / "rod.toml"
    path.write_text(PULLED_ROD)
    proc = ancf_cli("run", path, "--out", tmp_path / "rod", "-q")
    assert proc.returncode == 0, proc.stderr
    told = [line for line in without_compiling(proc.stderr) if line.startswith("ancf: warning: ")]
    assert len(told) == 1 and "member rod: axial strain 0.0196" in told[0] and "beyond 1%" in told[0], proc.stderr
    summary = json.loads((tmp_path / "rod" / "summary.json").read_text())
    assert [f"ancf: warning: {w}" for w in summary["warnings"]] == told
    tie = 'name = "tie"\nstart = [0.5, -0.2]\nend = [0.5, 0.2]\nsection = "S"\nmaterial = "rubbery"\nelements = 2\n'
    held = '[[supports]]\npoint = [0.5, -0.2]\nkind = "clamped"\n\n[[supports]]\npoint = [0.5, 0.2]\nkind = "pinned"\n'
    crossing = PULLED_ROD.replace("[[supports]]", f"[[members]]\n{tie}\n{held}\n[[supports]]", 1)
    path.write_text(crossing.replace("2000.0", "20.0"))
    proc = ancf_cli("run", path, "--out", tmp_path / "crossing", "-q")
    assert proc.returncode == 0, proc.stderr
    assert any("'rod' and 'tie' cross at (0.5, 0)" in line for line in without_compiling(proc.stderr)), proc.stderr
    assert "GeometryWarning" not in proc.stderr


def test_the_summary_line_names_the_files_written_and_no_others(tmp_path):
    """A model without joints (the L-frame's column alone) writes no joints.pvd, and ancf run says so."""
    text = L_FRAME.read_text()
    second = text.index("[[members]]", text.index("[[members]]") + 1)
    column = text[:second] + text[text.index("[[supports]]") :].replace("point = [0.6, 0.8]", "point = [0.0, 0.8]")
    model = tmp_path / "column.toml"
    model.write_text(column)
    out = tmp_path / "out"
    proc = ancf_cli("run", model, "--out", out)
    assert proc.returncode == 0, proc.stderr
    line = next(s for s in proc.stdout.splitlines() if s.startswith("wrote "))
    assert line == f"wrote {out}/: results.h5, shape.pvd, summary.json (1 output instants)"
    assert sorted(p.name for p in out.iterdir() if p.is_file()) == ["results.h5", "shape.pvd", "summary.json"]


def test_plot_puts_three_members_a_row_and_draws_no_reference_state_of_a_modal_analysis(tmp_path):
    """The braced frame's five members: strain.png two rows of panels (three members a row, not five
    side by side); the portal's modes about its reference: modes.png only (strain and shape are zero)."""
    from PIL import Image

    for model, name in ((EXAMPLES / "braced_frame.toml", "braced"), (EXAMPLES / "portal_modes.toml", "modes")):
        assert ancf_cli("run", model, "--out", tmp_path / name, "--quiet").returncode == 0
        assert ancf_cli("plot", tmp_path / name / "results.h5", "--out", tmp_path / f"{name}-figs").returncode == 0
    width, height = Image.open(tmp_path / "braced-figs" / "strain.png").size
    assert width == 3 * 4.5 * 120 and height == 4 * 3.25 * 120
    assert sorted(p.name for p in (tmp_path / "modes-figs").iterdir()) == ["modes.png"]


def test_the_figures_axes_show_zero_and_values_without_an_offset():
    """A constant curvature of 2 pi with a wiggle of 0.5 %, as a roll-up gives: drawn on an axis from
    zero, it stays flat, and its tick labels are the values themselves (no offset text)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ancf.io.figures import _readable

    fig, ax = plt.subplots()
    ax.plot([0, 1, 2, 3], [6.273, 6.303, 6.273, 6.303])
    _readable(ax)
    fig.canvas.draw()
    low, high = ax.get_ylim()
    assert low <= 0.0 < 6.303 <= high
    assert ax.yaxis.get_offset_text().get_text() == ""
    plt.close(fig)
