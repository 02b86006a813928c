"""Structures and magnitudes that no solver can make sense of are refused before the first step,
each with one line naming the file, the key or the members, and the cause: a structure its
supports hold entirely, free motions (mechanisms) in statics, and magnitudes beyond any real
structure's (time functions, moments, initial speeds). In dynamics a free motion is told, not
refused: it may be meant."""

import json
from pathlib import Path

import pytest

from ancf.cli import main

HEAD = """[model]
name = "case"
[[materials]]
name = "steel"
E = 2.0e11
density = 7800.0
[[sections]]
name = "s"
width = 0.01
height = 0.01
"""
STATIC = '[analysis]\ntype = "static"\n'
DYNAMIC = '[analysis]\ntype = "dynamic"\nt_end = 0.02\nstep = 0.01\n'
GRAVITY = "[loads]\ngravity = [0.0, -9.81]\n"
EXAMPLES = Path(__file__).parent.parent / "examples"
SPIN_UP = (EXAMPLES / "spin_up.toml").read_text().replace("t_end = 20.0", "t_end = 0.02")


def member(name, a, b, kind="beam", n=2):
    return (
        f'[[members]]\nname = "{name}"\nkind = "{kind}"\nstart = [{a[0]}, {a[1]}]\nend = [{b[0]}, {b[1]}]\n'
        f'section = "s"\nmaterial = "steel"\nelements = {n}\n'
    )


def support(p, kind):
    return f'[[supports]]\npoint = [{p[0]}, {p[1]}]\nkind = "{kind}"\n'


def hinge(p):
    return f'[[joints]]\npoint = [{p[0]}, {p[1]}]\nmethod = "hinge"\n'


HELD_BAR = member("b", (0.0, 0.0), (1.0, 0.0), "bar", 1) + support((0.0, 0.0), "pinned") + support((1.0, 0.0), "pinned")
HINGE_CHAIN = (
    member("a", (0.0, 0.0), (1.0, 0.0)) + member("b", (1.0, 0.0), (2.0, 0.0)) + member("c", (2.0, 0.0), (3.0, 0.0))
    + hinge((1.0, 0.0)) + hinge((2.0, 0.0)) + support((0.0, 0.0), "clamped") + support((3.0, 0.0), "pinned") + GRAVITY
)  # fmt: skip
PORTAL = (
    member("l", (0.0, 0.0), (0.0, 1.0)) + member("t", (0.0, 1.0), (1.0, 1.0)) + member("r", (1.0, 1.0), (1.0, 0.0))
    + hinge((0.0, 1.0)) + hinge((1.0, 1.0)) + support((0.0, 0.0), "pinned") + support((1.0, 0.0), "pinned")
    + '[[loads.point]]\npoint = [0.0, 1.0]\nforce = [10.0, 0.0]\n'
)  # fmt: skip
COLLINEAR_BARS = (
    member("a", (0.0, 0.0), (1.0, 0.0), "bar", 1) + member("b", (1.0, 0.0), (2.0, 0.0), "bar", 1)
    + support((0.0, 0.0), "pinned") + support((2.0, 0.0), "pinned")
    + '[[loads.point]]\npoint = [1.0, 0.0]\nforce = [0.0, -10.0]\n'
)  # fmt: skip
T_AT_A_HINGE = (
    member("a", (0.0, 0.0), (1.0, 0.0)) + member("b", (1.0, 0.0), (2.0, 0.0)) + member("c", (1.0, 0.0), (1.0, 1.0))
    + hinge((1.0, 0.0)) + support((0.0, 0.0), "clamped") + support((2.0, 0.0), "clamped") + GRAVITY
)  # fmt: skip
CANTILEVER = member("a", (0.0, 0.0), (1.0, 0.0)) + support((0.0, 0.0), "clamped")
PENDULUM = member("a", (0.0, 0.0), (1.0, 0.0)) + support((0.0, 0.0), "pinned")

CASES = {
    "held bar, statics": (HELD_BAR + GRAVITY + STATIC, "the supports hold every node of the member 'b': nothing"),
    "held bar, dynamics": (HELD_BAR + GRAVITY + DYNAMIC, "the supports hold every node of the member 'b'"),
    "held bar, distributed load": (
        HELD_BAR + '[[loads.distributed]]\nmember = "b"\nforce_per_length = [0.0, -10.0]\n' + STATIC,
        "the supports hold every node of the member 'b'",
    ),
    "hinge chain": (HINGE_CHAIN + STATIC, "members 'b', 'c' move without deforming (a free motion: a mechanism)"),
    "all-hinge portal": (PORTAL + STATIC, "members 'l', 't', 'r' move without deforming (a free motion: a mechanism), "
                         "turning about the hinges at (0, 1), (1, 1): statics finds no equilibrium"),
    "collinear bars": (COLLINEAR_BARS + STATIC, "members 'a', 'b' move without deforming"),
    "T at one hinge": (T_AT_A_HINGE + STATIC, "member 'c' moves without deforming (a free motion: a mechanism), "
                       "turning about the hinge at (1, 0)"),
    "spin-up of 1e301 s": (SPIN_UP.replace("duration = 15.0", "duration = 1e301"),
                           "drives[0].angle: spin-up duration = 1e+301 is beyond 1e+09 in magnitude"),
    "spin-up at 1e300 rad/s": (SPIN_UP.replace("omega = 4.0", "omega = 1e300"),
                               "drives[0].angle: spin-up rate omega = 1e+300 is beyond 1e+15 in magnitude"),
    "drive ramp to 1e300 m": (
        CANTILEVER.replace("[[supports]]", "[[drives]]").replace('kind = "clamped"', 'kind = "clamped"\n'
        'y = { kind = "ramp", start = 0.0, end = 0.01, value = 1e300 }') + DYNAMIC,
        "drives[0].y: ramp value = 1e+300 is beyond 1e+15 in magnitude",
    ),
    "harmonic amplitude 1e300": (
        CANTILEVER + '[[loads.point]]\npoint = [1.0, 0.0]\nforce = [0.0, 1.0]\n'
        'amplitude = { kind = "harmonic", frequency = 1.0, amplitude = 1e300 }\n' + DYNAMIC,
        "loads.point[0].amplitude: harmonic amplitude = 1e+300 is beyond 1e+15 in magnitude",
    ),
    "moment of 1e300 N m": (
        CANTILEVER + '[[loads.moment]]\npoint = [1.0, 0.0]\nmoment = 1e300\n' + STATIC,
        "loads.moment[0].moment: |M| = 1e+300 N m is 9.55e+296 times the largest 2 pi EI / L",
    ),
    "angular velocity 1e6 rad/s": (PENDULUM + DYNAMIC + "angular_velocity = 1e6\n",
                                   "analysis.angular_velocity: the initial motion moves nodes at up to 1e+06 m/s, "
                                   "faster than the members' wave speed"),
    "velocity 1e300 m/s": (member("a", (0.0, 0.0), (1.0, 0.0)) + DYNAMIC + "velocity = [1e300, 0.0]\n",
                           "analysis.velocity: the initial motion moves nodes at up to 1e+300 m/s"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(CASES))
def test_refused_before_solving_with_one_line_naming_the_cause(case, tmp_path, capsys):
    text, fragment = CASES[case]
    path = tmp_path / "case.toml"
    path.write_text(text if text.startswith("#") else HEAD + text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"ancf: error: {path}: "), err
    assert fragment in err[0], err[0]
    assert not out.exists()


def test_a_mechanism_in_dynamics_is_told_and_runs(tmp_path, capsys):
    path = tmp_path / "portal.toml"
    path.write_text(HEAD + PORTAL + DYNAMIC)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    told = f"{path}: members 'l', 't', 'r' move without deforming (a free motion: a mechanism)"
    assert f"ancf: warning: {told}" in capsys.readouterr().err
    assert any(w.startswith(told) for w in json.loads((out / "summary.json").read_text())["warnings"])


def test_a_pendulum_in_dynamics_is_not_told_of_its_swing(tmp_path, capsys):
    """The rigid motion of a part that its supports leave free (here about one pin) is the usual
    pendulum: no warning."""
    path = tmp_path / "pendulum.toml"
    path.write_text(HEAD + PENDULUM + GRAVITY + DYNAMIC)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert "free motion" not in capsys.readouterr().err


def test_a_drive_whose_rate_jumps_at_the_start_is_told_as_the_cause_when_dynamics_fails(tmp_path, capsys):
    """A node inside a cantilever pulled across at 0.2 m/s from rest: the impulse fails the run (after
    the step halvings), and the message says why; the same ramp from 0.01 s runs."""
    drive = '[[drives]]\npoint = [0.5, 0.0]\ny = {{ kind = "ramp", start = {start}, end = 0.05, value = 0.01 }}\n'
    model = member("a", (0.0, 0.0), (1.0, 0.0), n=4) + support((0.0, 0.0), "clamped")
    run = '[analysis]\ntype = "dynamic"\nt_end = 0.05\nstep = 0.01\n'
    path = tmp_path / "pulled.toml"
    path.write_text(HEAD + model + drive.format(start=0.0) + run)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "The drives' rates jump as the run starts (C_q v + C_t = 0.2 just after t = 0" in err
    path.write_text(HEAD + model + drive.format(start=0.01) + run)
    assert main(["run", str(path), "--out", str(tmp_path / "smooth"), "--quiet"]) == 0
