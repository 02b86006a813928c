"""Model files: what a valid file builds, and one clear error, with file and key path, for each kind of mistake."""

import re
from pathlib import Path

import numpy as np
import pytest

import ancf
from ancf.analysis import DynamicAnalysis, StaticAnalysis
from ancf.io import read_model

DOCS = Path(__file__).resolve().parents[1] / "docs" / "model-file.md"

BASE = """
[model]
name = "two members"
joint_method = "constraint"

[[materials]]
name = "alu"
E = 7.0e10
density = 2700.0

[[sections]]
name = "thick"
width = 0.02
height = 0.01

[[sections]]
name = "thin"
A = 1.0e-4
I = 2.0e-10

[[members]]
name = "AB"
start = [0.0, 0.0]
end = [1.0, 0.0]
section = "thick"
material = "alu"
elements = 4

[[members]]
name = "BC"
start = [1.0, 0.0]
length = 0.5
angle = 90.0
section = "thin"
material = "alu"
elements = 2

[[joints]]
point = [1.0, 0.0]
method = "transformation"
members = ["AB", "BC"]

[[supports]]
point = [0.0, 0.0]
kind = "clamped"

[loads]
gravity = [0.0, -9.81]

[[loads.point]]
point = [1.0, 0.5]
force = [1.0, 0.0]

[[loads.distributed]]
member = "AB"
force_per_length = [0.0, -2.0]

[analysis]
type = "dynamic"
t_end = 1.0
step = 0.01
rho_inf = 0.5
output_times = [0.25, 1.0]
"""


def write(tmp_path, text, name="model.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def edited(*pairs):
    """BASE with each (old, new) replaced once; old must be there."""
    text = BASE
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def test_a_valid_file_builds_the_structure_and_the_analysis(tmp_path):
    model = read_model(write(tmp_path, BASE))
    s = model.structure
    assert model.name == "two members"
    assert [m.name for m in s.members] == ["AB", "BC"]
    assert s.joint_method == "constraint"
    assert s.joints[0].method == "transformation"
    AB, BC = s.members
    assert AB.section.A == pytest.approx(0.02 * 0.01) and AB.section.I == pytest.approx(0.02 * 0.01**3 / 12)
    assert (BC.section.A, BC.section.I) == (1.0e-4, 2.0e-10)
    assert np.allclose(BC.end, (1.0, 0.5)) and BC.elements == 2
    assert s.supports[0].kind == "clamped" and s.gravity == (0.0, -9.81)
    assert s.point_loads[0].force == (1.0, 0.0) and s.distributed_loads[0].member == "AB"
    assert model.system.m == 0  # the joint's own method (transformation) overrides the model's
    a = model.analysis
    assert isinstance(a, DynamicAnalysis)
    assert (a.t_end, a.step, a.integrator.rho_inf, a.output_times) == (1.0, 0.01, 0.5, (0.25, 1.0))


def test_without_an_analysis_table_it_is_static_with_defaults(tmp_path):
    text = BASE[: BASE.index("[analysis]")]
    model = read_model(write(tmp_path, text))
    assert model.analysis == StaticAnalysis()
    assert model.analysis.settings()["type"] == "static"


def test_output_every_and_shortening(tmp_path):
    text = edited(("output_times = [0.25, 1.0]", "output_every = 0.25"))
    a = read_model(write(tmp_path, text)).analysis
    assert np.allclose(a.output_times, [0.0, 0.25, 0.5, 0.75, 1.0])
    short = a.until(0.6)
    assert short.t_end == 0.6 and np.allclose(short.output_times, [0.0, 0.25, 0.5, 0.6])


@pytest.mark.parametrize(
    "t_end, step, expected",
    [
        (1.0, 0.01, None),  # 100 steps: every step
        (2.0, 0.01, None),  # 200 steps: still every step
        (2.5, 0.01, (0.0, 0.02, 2.5)),  # 250 steps: every 2nd, 126 instants
        (100.0, 1e-4, (0.0, 0.5, 100.0)),  # 1e6 steps: every 5000th, 201 instants
        (1.005, 0.001, (0.0, 0.006, 1.005)),  # 1005 steps: every 6th, and t_end off their grid
    ],
)
def test_a_dynamic_analysis_without_output_instants_records_at_most_200(tmp_path, t_end, step, expected):
    text = edited(
        ("output_times = [0.25, 1.0]\n", ""), ("t_end = 1.0", f"t_end = {t_end}"), ("step = 0.01", f"step = {step}")
    )
    times = read_model(write(tmp_path, text)).analysis.output_times
    if expected is None:
        assert times is None
        return
    first, every, last = expected
    assert len(times) <= 202 and (times[0], times[-1]) == (first, last) and np.all(np.diff(times) > 0)
    assert np.allclose(np.diff(times[:-1]), every, rtol=1e-9)


def test_the_example_in_the_documentation_is_valid(tmp_path):
    example = re.search(r"## Example\s+```toml\n(.*?)```", DOCS.read_text(), re.S).group(1)
    model = read_model(write(tmp_path, example))
    assert np.allclose(model.structure.member("BC").end, (1.8, 0.0))
    assert model.analysis.output_times == (0.6, 2.5)


@pytest.mark.parametrize(
    "pairs, where, problem",
    [
        ((("elements = 4", "elements = = 4"),), "", r"not valid TOML: .*\(at line 27, column 12\)"),
        ((("elements = 4", "elemnts = 4"),), "members[0].elemnts", "unknown key; did you mean 'elements'"),
        ((("[[supports]]", "[[support]]"),), "support", "unknown key; did you mean 'supports'"),
        ((("rho_inf = 0.5", "rho = 0.5"),), "analysis.rho", "unknown key; did you mean 'rho_inf'"),
        ((("elements = 4", 'elements = "four"'),), "members[0].elements", "must be an integer, got a string"),
        ((("elements = 2", "elements = 2.0"),), "members[1].elements", "must be an integer, got a number"),
        ((("start = [1.0, 0.0]", "start = [1.0]"),), "members[1].start", r"must be a pair of numbers \[x, y\]"),
        ((("gravity = [0.0, -9.81]", "gravity = 9.81"),), "loads.gravity", "must be a pair of numbers"),
        ((("t_end = 1.0\n", ""),), "analysis.t_end", "missing required key"),
        ((('material = "alu"\nelements = 4', "elements = 4"),), "members[0].material", "missing required key"),
        ((("[[members]]", "[[nomembers]]"), ("[[members]]", "[[nomembers]]")), "nomembers", "unknown key"),
        # the checks of ancf.model, wrapped with the key path
        ((("elements = 4", "elements = 0"),), "members[0]", "number of elements must be a positive integer"),
        ((("height = 0.01", "height = -0.01"),), "sections[0]", "section height must be positive"),
        ((("E = 7.0e10", "E = inf"),), "materials[0]", "Young's modulus E must be positive and finite"),
        ((("end = [1.0, 0.0]", "end = [0.0, 0.0]"),), "members[0]", "zero length"),
        ((('name = "BC"', 'name = "AB"'),), "members[1]", "a member of that name already exists"),
        ((('kind = "clamped"', 'kind = "fixed"'),), "supports[0]", "kind must be one of"),
        ((('joint_method = "constraint"', 'joint_method = "glue"'),), "model.joint_method", "must be one of"),
        ((('member = "AB"', 'member = "XY"'),), "loads.distributed[0].member", "no member called 'XY'"),
        # references between tables
        ((('section = "thin"', 'section = "thinn"'),), "members[1].section", "no section called 'thinn'"),
        ((('name = "thin"', 'name = "thick"'),), "sections[1].name", "'thick' is used twice"),
        ((("A = 1.0e-4", "width = 0.01"),), "sections[1]", "give either width and height .* or A and I"),
        ((("length = 0.5", "end = [1.0, 0.5]\nlength = 0.5"),), "members[1]", "give either end"),
        ((("length = 0.5", "length = -0.5"),), "members[1].length", "must be positive"),
        # consistency, found when the structure is built
        ((('members = ["AB", "BC"]', 'members = ["AB", "CD"]'),), "joints[0]", "no member called 'CD'"),
        ((("point = [1.0, 0.0]\nmethod", "point = [0.5, 0.5]\nmethod"),), "joints[0]", "does not end there"),
        ((("point = [1.0, 0.5]", "point = [1.0, 0.3]"),), "loads.point[0]", "no mesh node there"),
        ((("[model]", '[model]\nintegration = "x"'),), "model.integration", "must be one of 'lobatto', 'gauss'"),
        # the analysis
        ((("output_times = [0.25, 1.0]", "output_times = [0.25, 1.5]"),), "analysis.output_times[1]", "outside"),
        ((("output_times = [0.25, 1.0]", "output_times = [1.0, 0.25]"),), "analysis.output_times[1]", "increase"),
        ((("output_times", "output_every = 0.1\noutput_times"),), "analysis.output_every", "not both"),
        ((("step = 0.01", "step = -0.01"),), "analysis.step", "must be positive"),
        ((("step = 0.01", "step = 2.0"),), "analysis.step", "longer than t_end"),
        ((("rho_inf = 0.5", "rho_inf = 1.5"),), "analysis.rho_inf", r"rho_inf must be in \[0, 1\]"),
        ((('type = "dynamic"', 'type = "dynamics"'),), "analysis.type", "must be one of 'static', 'dynamic'"),
        ((('type = "dynamic"', 'type = "static"'),), "analysis.t_end", "unknown key"),
    ],
)
def test_each_mistake_gives_one_error_with_file_and_key_path(tmp_path, pairs, where, problem):
    path = write(tmp_path, edited(*pairs))
    with pytest.raises(ancf.ModelError) as info:
        read_model(path)
    message = str(info.value)
    assert "\n" not in message
    prefix = f"{path}: {where}: " if where else f"{path}: "
    assert message.startswith(prefix), message
    assert re.search(problem, message[len(prefix) :]), message


def test_a_second_support_at_the_same_point_is_named(tmp_path):
    text = edited(("[loads]", '[[supports]]\npoint = [0.0, 0.0]\nkind = "pinned"\n\n[loads]'))
    with pytest.raises(ancf.ModelError, match=r"model.toml: supports\[1\]: .*supported twice"):
        read_model(write(tmp_path, text))


def test_a_missing_file_is_a_model_error(tmp_path):
    with pytest.raises(ancf.ModelError, match=r"nothere.toml: cannot read the model file"):
        read_model(tmp_path / "nothere.toml")


TIMED = edited(
    (
        "[[loads.point]]\npoint = [1.0, 0.5]\nforce = [1.0, 0.0]",
        '[[loads.point]]\npoint = [1.0, 0.5]\nforce = [1.0, 0.0]\namplitude = { kind = "harmonic", frequency = 2.0 }',
    ),
    ("gravity = [0.0, -9.81]", 'gravity = [0.0, -9.81]\ngravity_amplitude = { kind = "ramp", start = 0.0, end = 0.5 }'),
    (
        "[analysis]",
        "[[loads.moment]]\npoint = [0.5, 0.0]\nmoment = 2.0\n"
        'amplitude = { kind = "table", times = [0.0, 0.5, 1.0], values = [0.0, 1.0, 0.0] }\n\n'
        '[[drives]]\npoint = [1.0, 0.5]\nkind = "pinned"\n'
        'x = { kind = "spin_up", omega = 0.1, duration = 1.0 }\n\n[analysis]',
    ),
)


def test_moments_drives_and_amplitudes_build_what_the_file_says(tmp_path):
    s = read_model(write(tmp_path, TIMED)).structure
    F = ancf.TimeFunction
    assert s.point_loads[0].amplitude == F.harmonic(2.0)
    assert s.gravity_amplitude == F.ramp(0.0, 0.5)
    assert s.moments[0].moment == 2.0 and s.moments[0].amplitude == F.table([0.0, 0.5, 1.0], [0.0, 1.0, 0.0])
    assert s.drives[0].kind == "pinned" and s.drives[0].x == F.spin_up(0.1, 1.0) and s.drives[0].angle is None


def test_a_static_analysis_at_a_time_takes_the_amplitudes_and_drives_of_that_time(tmp_path):
    text = TIMED[: TIMED.index("[analysis]")] + '[analysis]\ntype = "static"\ntime = 0.25\n'
    model = read_model(write(tmp_path, text))
    assert model.analysis.time == 0.25 and model.analysis.settings()["time"] == 0.25
    results = model.solve()
    assert results.amplitudes["loads.moment[0]"][0] == pytest.approx(0.5)  # the table, halfway to 1 at 0.5
    assert results.amplitudes["loads.gravity"][0] == pytest.approx(0.5)  # the ramp to 0.5 s
    x_drive = model.structure.drives[0].x(0.25)[0]
    tip = ancf.point_position(model.system, results.q[0], (1.0, 0.5))
    assert tip[0] == pytest.approx(1.0 + x_drive, abs=1e-12)
    with pytest.raises(ancf.ModelError, match=r"analysis.time: must be 0 or later"):
        read_model(write(tmp_path, text.replace("time = 0.25", "time = -1.0")))


@pytest.mark.parametrize(
    "old, new, where, problem",
    [
        ("point = [0.5, 0.0]", "point = [0.6, 0.0]", "loads.moment[0]", r"moment at \(0.6, 0.0\): no mesh node there"),
        ("times = [0.0, 0.5, 1.0]", "times = [0.0, 0.5, 0.5]", "loads.moment[0].amplitude", "times must be increasing"),
        ("point = [1.0, 0.5]\nkind", "point = [0.0, 0.0]\nkind", "drives[0]", "the point is also a support"),
        ('kind = "harmonic"', 'kind = "sine"', "loads.point[0].amplitude.kind", "must be one of 'constant'"),
        ("frequency = 2.0", "phase = 2.0", "loads.point[0].amplitude.frequency", "missing required key"),
        ("end = 0.5 }", "end = 0.5, omega = 1.0 }", "loads.gravity_amplitude.omega", "unknown key"),
        ("end = 0.5 }", "end = -0.5 }", "loads.gravity_amplitude", "a ramp must end after it starts"),
        ('kind = "spin_up", omega = 0.1, duration = 1.0', 'kind = "step", at = 0.5', "drives[0]", "x is a step"),
        (
            'kind = "pinned"',
            'kind = "pinned"\nangle = { kind = "rate", rate = 1.0 }',
            "drives[0]",
            "pinned drive leaves",
        ),
        ("moment = 2.0", 'moment = "2"', "loads.moment[0].moment", "must be a number"),
    ],
)
def test_each_mistake_in_moments_drives_and_amplitudes_is_named(tmp_path, old, new, where, problem):
    assert old in TIMED, old
    path = write(tmp_path, TIMED.replace(old, new, 1))
    with pytest.raises(ancf.ModelError) as info:
        read_model(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {where}: "), message
    assert re.search(problem, message), message
