"""Statics against closed-form and independent solutions."""

from pathlib import Path

import numpy as np
import pytest
from frame_theory import displacement

import ancf

EXAMPLES_DIR = Path(__file__).resolve().parents[1] / "examples"

E, RHO = 2.0e11, 7800.0


def cantilever(n_elements, length=1.0, height=0.01, width=0.01, integration="lobatto"):
    s = ancf.Structure()
    s.add_member("beam", (0, 0), (length, 0), elements=n_elements, width=width, height=height, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    return s


def tip(solution):
    system = solution.system
    return ancf.member_nodes(system, solution.q, system.structure.members[-1].name)[-1]


@pytest.mark.parametrize("integration", ["lobatto", "gauss"])
def test_linear_cantilever_tip_deflection(integration):
    s = cantilever(4)
    EI = s.members[0].EI
    P = 1e-5 * 3 * EI  # tip deflection 1e-5 L: linear to about 1e-10
    s.add_point_load((1.0, 0.0), (0.0, -P))
    sol = ancf.solve_static(ancf.System(s, integration), load_steps=1)
    exact = -P / (3 * EI)
    assert abs(tip(sol)[1] - exact) < 1e-6 * abs(exact)


def elastica_tip(n_elements, load_steps=10):
    s = cantilever(n_elements, height=0.005)  # L/h = 200
    EI = s.members[0].EI
    s.add_point_load((1.0, 0.0), (0.0, -3.0 * EI))  # alpha = P L^2 / EI = 3
    sol = ancf.solve_static(ancf.System(s), load_steps=load_steps)
    r = tip(sol)[:2]
    return np.array([1.0 - r[0], r[1]]), sol


def test_large_deflection_cantilever_matches_the_elastica():
    exact = np.array([0.254420, -0.603253])  # inextensible elastica, alpha = 3
    tips = [elastica_tip(n)[0] for n in (4, 8, 16, 32)]
    assert np.abs(tips[-1] - exact).max() < 1e-4
    # converges: each halving of the element size shrinks the change by more than 4x
    changes = [np.abs(b - a).max() for a, b in zip(tips, tips[1:])]
    assert all(b < a / 4 for a, b in zip(changes, changes[1:])), changes


def test_newton_converges_quadratically():
    _, sol = elastica_tip(8, load_steps=3)
    pairs = []
    for step in sol.steps:
        r = step.residuals
        assert r[-1] < 1e-8  # converged to near round-off (about 1e-9 here)
        # once close, each residual is below a constant times the square of the one before; with
        # linear convergence (an inexact tangent) b / a^2 would grow like 1 / a, past 1e3 here.
        # The last evaluation, after Newton stopped on its error estimate, is at round-off: left out
        pairs += [(a, b) for a, b in zip(r[:-1], r[1:-1]) if b < a < 1e-2]
    assert len(pairs) >= 2 and all(b < 100 * a**2 for a, b in pairs), pairs


def frame_member(name, start, end, n=4, height=0.02):
    return dict(name=name, start=start, end=end, n=n, height=height)


def solve_frame(members, loads, root, method="transformation", integration="lobatto"):
    """ancf's solution of a clamped tree frame; members given inboard to outboard."""
    s = ancf.Structure(joint_method=method)
    theory = []
    for m in members:
        start, end = m.get("model_start", m["start"]), m.get("model_end", m["end"])
        member = s.add_member(m["name"], start, end, elements=m["n"], width=0.01, height=m["height"], E=E, density=RHO)
        theory.append(dict(start=m["start"], end=m["end"], EA=member.EA, EI=member.EI))
    s.add_support(root, "clamped")
    for x, f in loads:
        s.add_point_load(x, f)
    sol = ancf.solve_static(ancf.System(s, integration), load_steps=1)
    return sol, theory


def node_displacement(sol, xy):
    return ancf.point_position(sol.system, sol.q, xy) - np.asarray(xy)


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_l_frame_matches_linear_frame_theory(method):
    members = [frame_member("column", (0, 0), (0, 0.8)), frame_member("beam", (0, 0.8), (0.6, 0.8), height=0.015)]
    P, H = 2e-4, 3e-3  # small: displacements about 1e-6 of the size
    loads = [((0.6, 0.8), (H, -P))]
    sol, theory = solve_frame(members, loads, (0, 0), method)
    u = node_displacement(sol, (0.6, 0.8))
    exact = [displacement(theory, loads, (0.6, 0.8), d) for d in ((1, 0), (0, 1))]
    assert np.abs(u - exact).max() < 1e-4 * np.abs(exact).max()
    assert np.abs(exact).min() > 0.05 * np.abs(exact).max()  # both components matter


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_t_joint_with_three_members_matches_linear_frame_theory(method):
    members = [
        frame_member("column", (0, -1.0), (0, 0)),
        # the left arm is described from its tip to the joint: its slope points into the joint
        dict(frame_member("left", (0, 0), (-0.6, 0), height=0.012), model_start=(-0.6, 0), model_end=(0, 0)),
        frame_member("right", (0, 0), (0.8, 0.3), height=0.016),
    ]
    loads = [((-0.6, 0), (0.0, -1.5e-4)), ((0.8, 0.3), (2e-3, -2.5e-4))]
    sol, theory = solve_frame(members, loads, (0, -1.0), method)
    for point in ((-0.6, 0), (0.8, 0.3), (0, 0)):
        u = node_displacement(sol, point)
        exact = np.array([displacement(theory, loads, point, d) for d in ((1, 0), (0, 1))])
        assert np.abs(u - exact).max() < 1e-4 * np.abs(exact).max(), (point, u, exact)


def portal(method, elements=32, lateral=1000.0, vertical=-2000.0, gravity=(0.0, 0.0)):
    """A steel portal frame, 1 m x 1 m, both feet clamped, rigid corners, lateral and vertical load
    at the top-left corner."""
    s = ancf.Structure(joint_method=method)
    kw = dict(width=0.05, height=0.05, E=2e11, density=7800.0, elements=elements)
    s.add_member("left", (0, 0), (0, 1), **kw)
    s.add_member("beam", (0, 1), (1, 1), **kw)
    s.add_member("right", (1, 0), (1, 1), **kw)
    s.add_support((0, 0), "clamped")
    s.add_support((1, 0), "clamped")
    s.add_point_load((0, 1), (lateral, vertical))
    s.set_gravity(gravity)
    return s


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_portal_frame_of_32_elements_per_member_converges_with_the_defaults(method):
    """Fine meshes put the residual's round-off floor above a fixed tolerance: the default test
    (Newton's error estimate, or a small increment at the floor) must still converge in every step,
    quadratically, without bisections."""
    sol = ancf.solve_static(ancf.System(portal(method, gravity=(0.0, -9.81))))
    assert sol.bisections == 0 and len(sol.steps) == 10
    assert max(step.iterations for step in sol.steps) <= 4
    assert all(step.residuals[-1] < 1e-6 for step in sol.steps)


@pytest.mark.parametrize(("method", "tol"), [("constraint", 1e-6), ("transformation", 2e-4)])
def test_portal_frame_sway_matches_linear_frame_theory(method, tol):
    """The odd part of the response to a lateral +-P (the quadratic, geometrically nonlinear part
    cancels; no vertical load, whose P-delta effect would not) against the stiffness method. Method
    C is exact for point loads at member ends to O(rotation^2), 3e-7 here; method T forces one axial
    strain at each corner, an error of first order in the element size (tests/test_bars.py fits
    it), 1e-4 at 32 elements per member here."""
    from linear_frames import Frame

    corner = (0.0, 1.0)
    plus = ancf.solve_static(ancf.System(portal(method, lateral=1000.0, vertical=0.0)))
    minus = ancf.solve_static(ancf.System(portal(method, lateral=-1000.0, vertical=0.0)))
    odd = 0.5 * (ancf.point_position(plus.system, plus.q, corner) - ancf.point_position(minus.system, minus.q, corner))
    exact = Frame.from_structure(portal(method, vertical=0.0)).solve().displacement(corner)
    assert np.abs(odd - exact).max() < tol * np.abs(exact).max(), (odd, exact)


# ---------------------------------------------------------------- roller supports


def simply_supported(n, normal=(0, 1), q=-100.0):
    s = ancf.Structure()
    s.add_member("b", (0, 0), (1, 0), width=0.01, height=0.02, E=2e11, density=7800, elements=n)
    s.add_support((0, 0), "pinned")
    s.add_support((1, 0), "roller", normal=normal)
    s.add_distributed_load("b", (0, q))
    return s


@pytest.mark.parametrize("n", [4, 8])
def test_a_beam_on_a_pin_and_a_roller_deflects_as_the_simply_supported_beam(n):
    """Midspan deflection 5 q L^4 / (384 EI) (Hermite cubics are exact at the nodes; the rest, 4.8e-6,
    is the geometric nonlinearity of the sag), the roller end sliding in by the sag's shortening
    (about 2.4e-6 m) and staying on its line."""
    s = simply_supported(n)
    system = ancf.System(s)
    q = ancf.solve_static(system, load_steps=1, newton=ancf.Newton(rtol=1e-12, xtol=1e-14)).q
    EI = s.members[0].EI
    assert ancf.point_position(system, q, (0.5, 0))[1] == pytest.approx(5 * -100.0 / (384 * EI), rel=1e-5)
    end = ancf.point_position(system, q, (1, 0))
    assert end[1] == 0.0 and -3e-6 < end[0] - 1.0 < -2e-6


def test_an_inclined_roller_holds_its_normal_only_and_two_rollers_alone_slide():
    s = ancf.Structure()
    s.add_member("b", (0, 0), (1, 0), width=0.01, height=0.02, E=2e11, density=7800, elements=4)
    s.add_support((0, 0), "clamped")
    s.add_support((1, 0), "roller", normal=(1, 1))
    s.add_point_load((1, 0), (0, -1000.0))
    system = ancf.System(s)
    moved = ancf.point_position(system, ancf.solve_static(system, load_steps=1).q, (1, 0)) - np.array([1.0, 0.0])
    assert abs(moved @ np.array([1.0, 1.0])) < 1e-15 and np.linalg.norm(moved) > 1e-5
    sliding = ancf.Structure()
    sliding.add_member("b", (0, 0), (1, 0), width=0.01, height=0.02, E=2e11, density=7800, elements=4)
    for x in (0, 1):
        sliding.add_support((x, 0), "roller", normal=(0, 1))
    with pytest.raises(ancf.ModelError, match="member 'b' moves without deforming"):
        ancf.solve_static(ancf.System(sliding))
    with pytest.raises(ancf.ModelError, match="a roller needs its normal, and only a roller has one"):
        sliding.add_support((0.5, 0), "roller")
    with pytest.raises(ancf.ModelError, match="has no direction"):
        sliding.add_support((0.5, 0), "roller", normal=(0, 0))


def test_a_model_file_gives_a_roller_its_normal(tmp_path):
    from ancf.io import read_model

    text = (EXAMPLES_DIR / "l_frame.toml").read_text()
    clamp = '[[supports]]\npoint = [0.0, 0.0]\nkind = "clamped"\n'
    text = text.replace(clamp, clamp + '[[supports]]\npoint = [0.6, 0.8]\nkind = "roller"\nnormal = [0.0, 2.0]\n')
    path = tmp_path / "roller.toml"
    path.write_text(text)
    assert read_model(path).structure.supports[1].normal == (0.0, 1.0)
    path.write_text(text.replace("normal = [0.0, 2.0]\n", ""))
    with pytest.raises(ancf.ModelError, match=r"supports\[1\]: support at \(0.6, 0.8\): a roller needs its normal"):
        read_model(path)
