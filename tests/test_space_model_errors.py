"""Model files in space, key by key: each bad value a clean one-line error naming the file, the key
path and the cause, as the planar keys get (tests/test_hostile_input.py); exit code 2 from `ancf run`,
nothing written. Every case is refused by the reader, before anything is compiled."""

import json
import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import ancf
from ancf.cli import main
from ancf.io import read_model
from ancf.plausibility import disagreeing_joint_strains
from ancf.sweep.spec import read_sweep
from ancf.sweep.task import Task, run_task
from ancf.time_functions import TimeFunction
from ancf.warm_up import GENTLE, _gently_loaded

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TRIPOD = (EXAMPLES / "tripod.toml").read_text()
PENDULUM = (EXAMPLES / "pendulum_3d.toml").read_text()
L_FRAME = (EXAMPLES / "l_frame.toml").read_text()
SPIN_UP = (EXAMPLES / "spin_up.toml").read_text()

FOOT = "start = [1.0, 0.0, 0.0]"  # leg_a's foot, the first member's start
TOP = "end = [0.0, 0.0, 1.5]"
SPIN = "angular_velocity = [0.0, 0.0, 4.0]"
PIN = '[[supports]]\npoint = [0.0, 0.0, 0.0]\nkind = "pinned"'
AXIS = "axis = [0.0, 0.0, 1.0]"
HUB_ANGLE = 'angle = { kind = "spin_up", omega = 4.0, duration = 1.0 }'
HUB = f"[[drives]]\npoint = [0.0, 0.0, 0.0]\n{HUB_ANGLE}\n{AXIS}"
RAMP = '{ kind = "ramp", start = 0.0, end = 1.0 }'
TOP_JOINT = '\n[[joints]]\npoint = [0.0, 0.0, 1.5]\nmethod = "{}"\n'
MOMENT = "\n[[loads.moment]]\npoint = [{}]\nmoment = {}\n"
PLANAR_STEP = 'type = "static"\nload_steps = 2'  # the L-frame's analysis


def edited(text, *pairs):
    """text with each (old, new) replaced once; old must be there."""
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


DRIVEN = edited(PENDULUM, (PIN, HUB), (SPIN, ""))  # the pendulum's pin turned by a hub about z
PLANAR_DYNAMIC = edited(L_FRAME, (PLANAR_STEP, 'type = "dynamic"\nt_end = 0.01\nstep = 0.005'))

# (id, file, key path, cause: a regex searched in the message after "FILE: KEY: ")
CASES = [
    # members
    ("end of two numbers", edited(TRIPOD, (TOP, "end = [0.0, 0.0]")), "members[0].end",
     r"^must be three numbers \[x, y, z\] \(the model's dimension is 3\), got an array \(\[0.0, 0.0\]\)$"),
    ("end of four numbers", edited(TRIPOD, (TOP, "end = [0.0, 0.0, 1.5, 0.0]")), "members[0].end",
     r"^must be three numbers \[x, y, z\] .*got an array \(\[0.0, 0.0, 1.5, 0.0\]\)$"),
    ("three numbers in a planar file", edited(L_FRAME, ("start = [0.0, 0.0]", "start = [0.0, 0.0, 0.0]")),
     "members[0].start", r"^must be a pair of numbers \[x, y\] \(the model's dimension is 2\)"),
    ("start nan", edited(TRIPOD, (FOOT, "start = [nan, 0.0, 0.0]")), "members[0].start",
     r"^must be a finite number, got nan$"),
    ("start a string", edited(TRIPOD, (FOOT, 'start = ["1.0", 0.0, 0.0]')), "members[0].start",
     r"^must be a number, got a string \('1.0'\)$"),
    ("length and angle in space", edited(TRIPOD, (TOP, "length = 1.8\nangle = 30.0")), "members[0]",
     r"^give end = \[x, y, z\] \(length and angle are for planar models\)$"),
    # joints: method T at a kink in space, named by the key that chose it
    ("method T by the model", edited(TRIPOD, ('joint_method = "constraint"', 'joint_method = "transformation"')),
     "model.joint_method", r"^the joint at \(0.0, 0.0, 1.5\): method T \('transformation'\) of slopes in space is "
     r"not objective .* \(a model file refuses it; the Python API warns\)$"),
    ("method T by default", edited(TRIPOD, ('joint_method = "constraint"\n', "")), "model.joint_method",
     r"^the joint at \(0.0, 0.0, 1.5\): method T"),
    ("method T by a joints entry", TRIPOD + TOP_JOINT.format("transformation"), "joints[0].method",
     r"^the joint at \(0.0, 0.0, 1.5\): method T"),
    ("joint point of two numbers", TRIPOD + '\n[[joints]]\npoint = [0.0, 1.5]\nmethod = "hinge"\n', "joints[0].point",
     r"^must be three numbers \[x, y, z\]"),
    ("a hinge's axis", TRIPOD + TOP_JOINT.format("hinge") + "axis = [1.0, 0.0, 0.0]\n", "joints[0].axis",
     r"^unknown key; allowed keys are point, method, members$"),
    # supports
    ("support of two numbers", edited(TRIPOD, ("point = [1.0, 0.0, 0.0]", "point = [1.0, 0.0]")), "supports[0].point",
     r"^must be three numbers \[x, y, z\]"),
    ("support at inf", edited(TRIPOD, ("point = [1.0, 0.0, 0.0]", "point = [1.0, inf, 0.0]")), "supports[0].point",
     r"^must be a finite number, got inf$"),
    # loads
    ("gravity of three numbers in a planar file", L_FRAME.replace("[[loads.point]]", "[loads]\ngravity = [0.0, -9.81, "
     "0.0]\n\n[[loads.point]]"), "loads.gravity", r"^must be a pair of numbers \[x, y\]"),
    ("gravity nan", edited(TRIPOD, ("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, nan, -9.81]")), "loads.gravity",
     r"^must be a finite number, got nan$"),
    ("an amplitude without gravity", edited(TRIPOD, ("gravity = [0.0, 0.0, -9.81]", f"gravity_amplitude = {RAMP}")),
     "loads.gravity_amplitude", r"^an amplitude without gravity = \[gx, gy, gz\]$"),
    ("force of two numbers", edited(TRIPOD, ("force = [0.0, 0.0, -2000.0]", "force = [0.0, -2000.0]")),
     "loads.point[0].force", r"^must be three numbers \[x, y, z\]"),
    ("force per length nan",
     TRIPOD + '\n[[loads.distributed]]\nmember = "leg_a"\nforce_per_length = [0.0, nan, -1.0]\n',
     "loads.distributed[0].force_per_length", r"^must be a finite number, got nan$"),
    ("moment a number in space", TRIPOD + MOMENT.format("0.0, 0.0, 1.5", "5.0"), "loads.moment[0].moment",
     r"^must be three numbers \[x, y, z\] \(the model's dimension is 3\), got a number \(5.0\)$"),
    ("moment a vector in the plane", L_FRAME + MOMENT.format("0.6, 0.8", "[0.0, 0.0, 5.0]"), "loads.moment[0].moment",
     r"^must be a number, got an array"),
    ("moment nan", TRIPOD + MOMENT.format("0.0, 0.0, 1.5", "[0.0, nan, 5.0]"), "loads.moment[0].moment",
     r"^must be a finite number, got nan$"),
    ("moment at a hinge", edited(TRIPOD, ('joint_method = "constraint"', 'joint_method = "hinge"'))
     + MOMENT.format("0.0, 0.0, 1.5", "[0.0, 1.0, 0.0]"), "loads.moment[0]",
     r"^moment at \(0.0, 0.0, 1.5\): the members \['leg_a', 'leg_b', 'leg_c'\] meet in a hinge there: name the one"),
    # drives
    ("axis of two numbers", edited(DRIVEN, (AXIS, "axis = [0.0, 1.0]")), "drives[0].axis",
     r"^must be three numbers \[x, y, z\]"),
    ("axis nan", edited(DRIVEN, (AXIS, "axis = [0.0, nan, 1.0]")), "drives[0].axis",
     r"^must be a finite number, got nan$"),
    ("axis zero", edited(DRIVEN, (AXIS, "axis = [0.0, 0.0, 0.0]")), "drives[0]",
     r"^drive at \(0.0, 0.0, 0.0\): axis must not be zero$"),
    ("axis along the member", edited(DRIVEN, (AXIS, "axis = [2.0, 0.0, 0.0]")), "drives[0]",
     r"^drive at \(0.0, 0.0, 0.0\): the axis lies along the member's slope there, and turning a cable about its own"),
    ("axis without an angle", edited(DRIVEN, (HUB_ANGLE + "\n", "")), "drives[0]",
     r"^drive at \(0.0, 0.0, 0.0\): an axis without an angle turns nothing: give an angle or no axis$"),
    ("axis of a pinned drive", edited(DRIVEN, (HUB_ANGLE, 'kind = "pinned"')), "drives[0]",
     r"an axis without an angle turns nothing"),
    ("angle without an axis", edited(DRIVEN, (AXIS + "\n", "")), "drives[0]",
     r"^drive at \(0.0, 0.0, 0.0\): in space an angle turns the slope about an axis: give an axis"),
    ("z a step", edited(DRIVEN, (AXIS, AXIS + '\nz = { kind = "step", at = 0.5 }')), "drives[0]",
     r"^drive at \(0.0, 0.0, 0.0\): z is a step, a jump that no support can follow"),
    ("z in a planar file", edited(SPIN_UP, ('kind = "clamped"', 'kind = "clamped"\nz = { kind = "rate", rate = 1.0 }')),
     "drives[0].z", r"^unknown key; allowed keys are point, kind, x, y, angle$"),
    # initial conditions
    ("angular velocity a number in space", edited(PENDULUM, (SPIN, "angular_velocity = 4.0")),
     "analysis.angular_velocity", r"^must be three numbers \[x, y, z\] .*got a number \(4.0\)$"),
    ("angular velocity a vector in the plane", PLANAR_DYNAMIC + "angular_velocity = [0.0, 0.0, 4.0]\n",
     "analysis.angular_velocity", r"^must be a number, got an array"),
    ("angular velocity inf", edited(PENDULUM, (SPIN, "angular_velocity = [0.0, 0.0, inf]")),
     "analysis.angular_velocity", r"^must be a finite number, got inf$"),
    ("spin about the cable's own axis", edited(PENDULUM, (SPIN, "angular_velocity = [4.0, 0.0, 0.0]")),
     "analysis.angular_velocity", r"^the rotation moves nothing: every member lies on its axis through `about`"),
    ("velocity nan", edited(PENDULUM, (SPIN, SPIN + "\nvelocity = [nan, 0.0, 0.0]")), "analysis.velocity",
     r"^must be a finite number, got nan$"),
    ("about of two numbers", edited(PENDULUM, (SPIN, SPIN + "\nabout = [0.0, 0.0]")), "analysis.about",
     r"^must be three numbers \[x, y, z\]"),
    ("about nan", edited(PENDULUM, (SPIN, SPIN + "\nabout = [0.0, nan, 0.0]")), "analysis.about",
     r"^must be a finite number, got nan$"),
    ("velocity against the pin", edited(PENDULUM, (SPIN, "velocity = [1.0, 0.0, 0.0]")), "analysis.velocity",
     r"^the supports keep the structure from this rigid motion \(it would move the fixed coordinates at "
     r"\(0, 0, 0\)\)$"),
    ("a modal analysis's velocity", edited(TRIPOD, ('type = "static"\nload_steps = 2', 'type = "modal"\nvelocity = '
     "[0.0, 0.0, 0.0]")), "analysis.velocity", r"^unknown key; allowed keys are type, modes, about$"),
]  # fmt: skip


@pytest.mark.parametrize("text, where, cause", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_each_bad_key_in_space_is_one_error_naming_the_key_and_exit_code_2(tmp_path, capsys, text, where, cause):
    path = tmp_path / "model.toml"
    path.write_text(text)
    with pytest.raises(ancf.ModelError) as info:
        read_model(path)
    message = str(info.value)
    prefix = f"{path}: {where}: "
    assert "\n" not in message and message.startswith(prefix), message
    assert re.search(cause, message[len(prefix) :]), message
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert capsys.readouterr().err == f"ancf: error: {message}\n"
    assert not (tmp_path / "out").exists()


def test_method_t_by_the_model_is_fine_where_a_joints_entry_makes_the_kink_method_c(tmp_path):
    path = tmp_path / "model.toml"
    text = edited(TRIPOD, ('joint_method = "constraint"', 'joint_method = "transformation"'))
    path.write_text(text + TOP_JOINT.format("constraint"))
    assert read_model(path).system.cmap.joints[0].method == "constraint"


@pytest.mark.parametrize("component", [1e300, 1e-200])
def test_an_axis_of_huge_or_tiny_components_is_its_direction(tmp_path, component):
    """The axis's length used to overflow (1e300: turned into zero, then "along the member") or underflow
    (1e-200: "must not be zero")."""
    path = tmp_path / "model.toml"
    path.write_text(edited(DRIVEN, (AXIS, f"axis = [0.0, {component!r}, {component!r}]")))
    assert read_model(path).structure.drives[0].axis == pytest.approx((0.0, math.sqrt(0.5), math.sqrt(0.5)))


def test_a_moment_along_a_cable_is_told_with_the_file(tmp_path):
    path = tmp_path / "model.toml"
    path.write_text(PENDULUM + MOMENT.format("1.0, 0.0, 0.0", "[5.0, 0.0, 0.0]"))
    with pytest.warns(UserWarning) as caught:
        read_model(path)
    assert [str(w.message) for w in caught] == [
        f"{path}: moment at (1.0, 0.0, 0.0): its part 5 N m along the member's axis does no work (a cable carries "
        "no torsion); only the part normal to the axis turns it"
    ]


def test_the_warm_up_scales_moment_vectors_and_holds_every_drive_motion():
    """`ancf run` warms up on the structure gently loaded; a moment vector made it fail with a
    TypeError ("internal error") for every model in space with a moment."""
    s = ancf.Structure(dimension=3)
    s.add_member("c", (0, 0, 0), (1, 0, 0), elements=2, width=0.01, height=0.01, E=2e11, density=7800.0)
    s.add_drive((0, 0, 0), z=TimeFunction.rate(1.0), angle=TimeFunction.rate(1.0), axis=(0, 0, 1))
    s.add_moment((1, 0, 0), (0.0, 2.0, 3.0))
    gentle = _gently_loaded(s)
    assert gentle.moments[0].moment == (0.0, 2.0 * GENTLE, 3.0 * GENTLE)
    assert (gentle.drives[0].x, gentle.drives[0].y, gentle.drives[0].z, gentle.drives[0].angle) == (None,) * 4
    ancf.System(gentle)


def test_a_model_error_found_when_the_analysis_starts_names_the_file_not_resume(tmp_path, capsys):
    """A structure that the supports leave free fails when the static analysis starts: it used to be
    told as "--resume: ..." without the file."""
    path = tmp_path / "model.toml"
    path.write_text(edited(PENDULUM, (PIN, ""), ('type = "dynamic"', 'type = "static"'), *(
        (line, "") for line in ("t_end = 1.0\n", "step = 0.001\n", SPIN, "output_times = [0.0, 0.25, 0.5, 0.75, 1.0]")
    )))  # fmt: skip
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert capsys.readouterr().err == (
        f"ancf: error: {path}: the structure is not supported against rigid motion (members 'pendulum'): add a "
        "clamped support, or pinned supports at two different points\n"
    )
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "base, point, shape",
    [(TRIPOD, [0.0, 1.5], "[x, y, z]"), (L_FRAME, [0.6, 0.8, 0.0], "[x, y]")],
    ids=["plane point in space", "space point in the plane"],
)
def test_a_sweep_collecting_points_of_the_wrong_dimension_is_refused_before_it_runs(tmp_path, base, point, shape):
    path = tmp_path / "base.toml"
    path.write_text(base)
    sweep = {"base": str(path), "grid": {"analysis.type": ["static"]}, "collect": {"points": [point]}}
    with pytest.raises(ancf.ModelError) as info:
        read_sweep(sweep)
    dimension = 3 if base is TRIPOD else 2
    assert str(info.value) == (
        f"<dict>: collect.points[0]: {point} has {len(point)} coordinates; the base model's dimension is {dimension}: "
        f"give {shape}"
    )


def test_a_sweep_setting_a_point_in_space_to_two_numbers_gets_the_keys_error_in_its_row(tmp_path):
    path = tmp_path / "tripod.toml"
    path.write_text(TRIPOD)
    sweep = read_sweep({"base": str(path), "cases": [{"members[0].start": [1.0, 0.0]}]})
    run = sweep.runs[0]
    outcome = run_task(Task(0, "tripod.toml", sweep.model_text(run), run, sweep.collect))
    assert outcome.row["error"] == (
        "tripod.toml: members[0].start: must be three numbers [x, y, z] (the model's dimension is 3), got an "
        "array ([1.0, 0.0])"
    )


def test_a_warning_about_joint_strains_in_space_gives_the_joints_three_coordinates():
    sides = SimpleNamespace(
        method=["constraint"], joint=np.array([0]), member=["leg_a"], end=["end"], xy=np.array([[0.0, 0.0, 1.5]]),
        strain=np.array([[1e-4]]), force_strain=np.array([[2e-4]]),
    )  # fmt: skip
    (warning,) = disagreeing_joint_strains(SimpleNamespace(sides=sides, kind="static", t=np.array([1.0])))
    assert warning.startswith("joint 0 (0, 0, 1.5), member leg_a end: kinematic joint strain 0.0001 and force-balance")


def test_a_run_in_space_with_a_moment_along_its_cable_warms_up_runs_and_tells_the_warning(tmp_path, capsys):
    """Through `ancf run` (compiles the pendulum's kernels once): the warm-up used to fail on the moment
    vector, and the warning to be dropped."""
    path = tmp_path / "model.toml"
    short = ("elements = 16", "elements = 2"), ("t_end = 1.0\nstep = 0.001", "t_end = 0.002\nstep = 0.001")
    text = edited(PENDULUM, *short, ("output_times = [0.0, 0.25, 0.5, 0.75, 1.0]", ""))
    path.write_text(text + MOMENT.format("1.0, 0.0, 0.0", "[1e-6, 0.0, 0.0]"))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    told = f"{path}: moment at (1.0, 0.0, 0.0): its part 1e-06 N m along the member's axis does no work"
    assert [line for line in capsys.readouterr().err.splitlines() if "moment at" in line] == [
        f"ancf: warning: {told} (a cable carries no torsion); only the part normal to the axis turns it"
    ]
    assert any(w.startswith(told) for w in json.loads((tmp_path / "out" / "summary.json").read_text())["warnings"])


FAR = r"the magnified shape reaches .*e\+29\d m, beyond the 1e\+150 m a perspective view can draw: give a smaller scale"


@pytest.mark.parametrize(
    "command, scale, message",
    [
        ("plot", "nan", "--scale must be a finite number, got nan"),
        ("animate", "inf", "--scale must be a finite number, got inf"),
        ("animate", "1e300", FAR),
        ("plot", "1e300", FAR),
    ],
)
def test_the_figures_of_a_run_in_space_refuse_a_scale_they_cannot_draw(tmp_path, capsys, command, scale, message):
    """A NaN or inf --scale drew empty figures (plot) or failed in matplotlib (animate: 'Axis limits
    cannot be NaN or Inf'); 1e300 gave 'Singular matrix' (plot) or an internal error (animate) in space."""
    path = tmp_path / "tripod.toml"
    path.write_text(TRIPOD.replace("elements = 4", "elements = 1"))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    capsys.readouterr()
    out = tmp_path / ("figures" if command == "plot" else "tripod.gif")
    assert main([command, str(tmp_path / "out" / "results.h5"), "--out", str(out), "--scale", scale]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and re.fullmatch(f"ancf: error: {message}\n", err), err
    assert not out.exists() or command == "plot" and scale == "1e300"  # (strain.png is written before the shape)
