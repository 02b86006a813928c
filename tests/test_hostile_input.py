"""Hostile model files: each one a clean ModelError naming the file, the key path and the cause, checked
before anything large is allocated; geometry checked as an engineer would; through the CLI: exit 2, one line."""

import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import ancf
from ancf.io import read_model
from ancf.mesh import GeometryWarning

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
L_FRAME = (EXAMPLES / "l_frame.toml").read_text()
DYNAMIC = L_FRAME.replace('type = "static"\nload_steps = 2', 'type = "dynamic"\nt_end = 0.01\nstep = 0.001')

BEAM_END = ("end = [0.6, 0.8]", "point = [0.6, 0.8]")  # the beam's end and the load there


def edited(text, *pairs):
    """text with each (old, new) replaced once; old must be there."""
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def beam_end_at(x: str):
    """Pairs moving the beam's free end (and the load on it) to [x, 0.8]."""
    return [(old, old.replace("0.6", x)) for old in BEAM_END]


def translated(dx: float, dy: float) -> str:
    """The L-frame with every point moved by (dx, dy)."""

    def move(m):
        return f"{m[1]} = [{float(m[2]) + dx!r}, {float(m[3]) + dy!r}]"

    return re.sub(r"(start|end|point) = \[([-0-9.e]+), ([-0-9.e]+)\]", move, L_FRAME)


EXTRA_MEMBER = """
[[members]]
name = "extra"
start = {start}
end = {end}
section = "beam"
material = "steel"
elements = 2
"""

JOINT = """
[[joints]]
point = [0.0, 0.8]
method = "{method}"
"""


def with_member(start, end, text=L_FRAME):
    """text with a member "extra" from start to end."""
    return text + EXTRA_MEMBER.format(start=list(start), end=list(end))


CASES = [
    # representable values and safe names
    ("nested", L_FRAME.replace("[model]", "x = " + "[" * 5000 + "]" * 5000 + "\n[model]"), "", "nested too deeply"),
    *(
        (
            f"name {name!r}",
            edited(L_FRAME, ('name = "column"\nstart', f'name = "{name}"\nstart')),
            "members[0].name",
            "a name must be",
        )
        for name in (".", "..", "a/b", "a\\\\b", "a\\u0000b", "a\\tb", "a\\nb", " ", "x" * 101)
    ),
    (
        "model name",
        edited(L_FRAME, ('name = "L-frame', 'name = "L\\u0000frame')),
        "model.name",
        "one line of printable",
    ),
    (
        "height 1e200",
        edited(L_FRAME, ("height = 0.02", "height = 1e200")),
        "sections[0]",
        "height\\^3 / 12 must be positive and finite, got inf",
    ),
    (
        "height 1e-200",
        edited(L_FRAME, ("height = 0.02", "height = 1e-200")),
        "sections[0]",
        "height\\^3 / 12 must be positive and finite, got 0.0",
    ),
    (
        "E 5e-324",
        edited(L_FRAME, ("E = 2.0e11", "E = 5e-324")),
        "materials[0].E",
        r"E = 4.94066e-324 Pa is outside \[1, 1e\+14\] Pa",
    ),
    (
        "E nan",
        edited(L_FRAME, ("E = 2.0e11", "E = nan")),
        "materials[0]",
        "Young's modulus E must be positive and finite",
    ),
    ("density 1e-20", edited(L_FRAME, ("density = 7800.0", "density = 1e-20")), "materials[0].density", "outside"),
    (
        "width 1e-200",
        edited(L_FRAME, ("width = 0.01", "width = 1e-200")),
        "sections[0].width",
        "width = 1e-200 m is outside",
    ),
    ("member 1e8 m", edited(L_FRAME, *beam_end_at("1e8")), "members[1]", r"length = 1e\+08 m is outside"),
    ("member 1e-10 m", edited(L_FRAME, *beam_end_at("1e-10")), "members[1]", r"length = 1e-10 m is outside"),
    ("length overflows", with_member((-1.7e308, 0.8), (1.7e308, 0.8)), "members[2]", "its length .* overflows"),
    (
        "angle inf",
        edited(L_FRAME, ("end = [0.6, 0.8]", "length = 0.6\nangle = inf")),
        "members[1].angle",
        "must be a finite number, got inf",
    ),
    (
        "load far off",
        edited(L_FRAME, ("point = [0.6, 0.8]", "point = [0.6, -1e300]")),
        "loads.point[0]",
        "no mesh node",
    ),
    (
        "force nan",
        edited(L_FRAME, ("force = [0.3, -1.0]", "force = [nan, -1.0]")),
        "loads.point[0].force",
        "must be a finite number, got nan",
    ),
    ("rho_inf nan", DYNAMIC + "rho_inf = nan\n", "analysis.rho_inf", "must be a finite number, got nan"),
    # sizes, checked before anything is allocated
    *(
        (
            f"elements {n}",
            edited(L_FRAME, ("elements = 4", f"elements = {n}")),
            "members[0].elements",
            rf"{n} elements make .* coordinates in all, which would need about .* to set up; at most",
        )
        for n in (10**6, 10**9, 10**30)
    ),
    (
        "load_steps 1e9",
        edited(L_FRAME, ("load_steps = 2", "load_steps = 1000000000")),
        "analysis.load_steps",
        "1000000000 is more than 100000",
    ),
    ("max_iterations 1e9", L_FRAME + "max_iterations = 1000000000\n", "analysis.max_iterations", "is more than 1000"),
    (
        "step 1e-12",
        edited(DYNAMIC, ("step = 0.001", "step = 1e-12")),
        "analysis.step",
        r"gives 1e\+10 steps to t_end = 0.01 s, more than 1e\+09 \(at 10 microseconds a step",
    ),
    ("step 1e-300", edited(DYNAMIC, ("step = 0.001", "step = 1e-300")), "analysis.step", r"gives 1e\+298 steps"),
    (
        "t_end 1e300",
        edited(DYNAMIC, ("t_end = 0.01", "t_end = 1e300")),
        "analysis.step",
        r"gives 1e\+303 steps to t_end = 1e\+300 s",
    ),
    (
        "every step recorded of a big model",
        edited(DYNAMIC, ("t_end = 0.01", "t_end = 100.0\noutput_every = 0.001"), ("elements = 4", "elements = 60000")),
        "analysis.step",
        r"gives 1e\+05 steps to t_end = 100 s, 1e\+05 output instants: that would need about .* TiB",
    ),
    (
        "output_every 1e-12",
        DYNAMIC + "output_every = 1e-12\n",
        "analysis.output_every",
        "1e-12 s is shorter than the step 0.001 s",
    ),
    (
        "output instants 1e-15 apart",
        DYNAMIC + "output_times = [0.002, 0.002000000000000001, 0.005]\n",
        "analysis.output_times[1]",
        "too close to be another",
    ),
    # geometry
    (
        "far from the origin",
        translated(1e9, 0.0),
        "members[0]",
        r"coordinates up to 1e\+09 m carry a round-off of 1.2e-07 m, too coarse for the 0.15 m elements",
    ),
    (
        "4 mm elements at survey coordinates",
        edited(translated(5e5, 5e6), ("elements = 4", "elements = 400")),
        "members[0]",
        "round-off of 9.3e-10 m, too coarse for the 0.002 m elements of member 'column'",
    ),
    (
        "short for the structure",
        with_member(
            (0.6, 0.8),
            (100.6, 0.8),
            text=edited(
                L_FRAME,
                ("end = [0.0, 0.8]", "end = [0.0, 5e-6]"),
                ("start = [0.0, 0.8]", "start = [0.0, 5e-6]"),
                *beam_end_at("5e-6"),
            ),
        ),
        "members[2]",
        r"member 'column' is 5e-06 m long, under 1e-06 of the structure's extent",
    ),
    ("zero length", edited(L_FRAME, ("end = [0.6, 0.8]", "end = [0.0, 0.8]")), "members[1]", "zero length"),
    (
        "duplicate member",
        with_member((0.0, 0.8), (0.6, 0.8)),
        "members[2]",
        "members 'beam' and 'extra' are the same member twice",
    ),
    ("reversed duplicate", with_member((0.6, 0.8), (0.0, 0.8)), "members[2]", "are the same member twice"),
    (
        "overlapping members",
        with_member((0.3, 0.8), (0.9, 0.8)),
        "members[2]",
        "members 'beam' and 'extra' overlap along 0.3 m",
    ),
    (
        "a member inside another",
        with_member((0.0, 0.2), (0.0, 0.4)),
        "members[2]",
        "members 'column' and 'extra' overlap along 0.2 m",
    ),
    (
        "two joint entries at a point",
        L_FRAME + JOINT.format(method="hinge") + JOINT.format(method="constraint"),
        "joints[1]",
        r"the joint at \(0.0, 0.8\) is already given by joints\[0\] \(method 'hinge', here 'constraint'\)",
    ),
]


FILES = {case[0]: case[1] for case in CASES}


@pytest.mark.parametrize("text, where, cause", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_each_hostile_file_gives_one_model_error_with_key_path_and_cause(tmp_path, text, where, cause):
    path = tmp_path / "model.toml"
    path.write_text(text)
    with pytest.raises(ancf.ModelError) as info:
        read_model(path)
    message = str(info.value)
    prefix = f"{path}: {where}: " if where else f"{path}: "
    assert "\n" not in message and message.startswith(prefix), message
    assert re.search(cause, message[len(prefix) :]), message


def test_a_continuation_and_members_meeting_at_their_ends_are_no_overlap(tmp_path):
    path = tmp_path / "model.toml"
    path.write_text(with_member((0.6, 0.8), (1.2, 0.8)))  # the beam continued straight on
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read_model(path).system.mesh.point_ends) == 4


@pytest.mark.parametrize(
    "start, end, point",
    [((0.3, 0.0), (0.3, 1.2), "(0.3, 0.8)"), ((0.3, 0.8), (0.3, 1.2), "(0.3, 0.8)")],
    ids=["crossing", "ending on the span"],
)
def test_members_crossing_without_a_joint_are_warned_of_by_name_and_point(tmp_path, start, end, point):
    path = tmp_path / "model.toml"
    path.write_text(with_member(start, end))
    with pytest.warns(GeometryWarning) as caught:
        read_model(path)
    (warning,) = caught
    assert (
        str(warning.message) == f"{path}: members 'beam' and 'extra' cross at {point}, where they are not joined "
        "(a joint needs both to end there)"
    )


def test_a_frame_at_survey_coordinates_behaves_as_at_the_origin(tmp_path):
    """The joining tolerance follows the structure, not its coordinates' size (it used to merge the
    column's ends 5e6 m from the origin). Statics at 5e6 m are limited by the solver's working in
    absolute coordinates (round-off 1e-9 m): 1e-4 relative; the frequencies agree to 1e-8."""
    results = []
    for dx, dy in ((0.0, 0.0), (5e5, 5e6)):
        path = tmp_path / f"at_{dx:g}.toml"
        path.write_text(translated(dx, dy))
        system = read_model(path).system
        assert len(system.mesh.point_ends) == 3
        q = ancf.solve_static(system, load_steps=1).q
        tip = ancf.point_position(system, q, (0.6 + dx, 0.8 + dy)) - (0.6 + dx, 0.8 + dy)
        results.append((tip, ancf.linear_modes(system, 4).frequency))
    (tip0, f0), (tip, f) = results
    assert np.allclose(f, f0, rtol=1e-6, atol=0)
    assert np.allclose(tip, tip0, rtol=0, atol=1e-4 * np.abs(tip0).max())


@pytest.mark.parametrize(
    "name, text, cause",
    [
        ("nested", FILES["nested"], "nested too deeply"),
        ("name", FILES["name '.'"], "members[0].name: a name must be"),
        ("steps", edited(DYNAMIC, ("step = 0.001", "step = 1e-12")), "analysis.step: the step 1e-12 s gives"),
        ("elements", edited(L_FRAME, ("elements = 4", "elements = 1000000000000000000")), "members[0].elements"),
    ],
)
def test_through_the_cli_exit_2_and_one_line(tmp_path, name, text, cause):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    run = subprocess.run(
        [sys.executable, "-m", "ancf", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert f"{path}: " in run.stderr and cause in run.stderr, run.stderr
    assert not (tmp_path / "out").exists()


def test_a_clamped_support_where_two_members_meet_rigidly(tmp_path):
    """Found by the fuzz: a V clamped at its apex (a rigid joint at a clamped support). Both slopes
    at the apex keep their directions under the load on one arm; the other arm stays unloaded."""
    path = tmp_path / "model.toml"
    path.write_text(edited(L_FRAME, ("start = [0.0, 0.8]", "start = [0.0, 0.0]")))
    model = read_model(path)
    sol = ancf.solve_static(model.system, load_steps=2)
    for m in model.structure.members:
        nodes = ancf.member_nodes(model.system, sol.q, m.name)
        at_apex = nodes[0] if m.start == (0.0, 0.0) else nodes[-1]
        reference = np.subtract(m.end, m.start) / m.length
        assert abs(at_apex[2] * reference[1] - at_apex[3] * reference[0]) < 1e-12  # r' still along the member
    loaded = {
        m.name: np.abs(ancf.along_member(model.system, sol.q, m.name).moment).max() for m in model.structure.members
    }
    assert min(loaded.values()) < 1e-9 * max(loaded.values())
