"""Joint strains in statics against the exact answer: axial forces that follow from statics alone."""

import numpy as np
import pytest

import ancf

E, RHO = 6.895e9, 2766.0


def stepped_bar(method, H2, pull=50.0, elements=4):
    s = ancf.Structure(joint_method=method)
    s.add_member("AB", (0, 0), (0.9, 0), elements=elements, width=0.0325, height=0.008, E=E, density=RHO)
    s.add_member("BC", (0.9, 0), (1.8, 0), elements=elements, width=0.0325, height=H2, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.add_point_load((1.8, 0), (pull, 0.0))
    return s, {"AB": pull, "BC": pull}


def l_frame(method, H=0.04, P=0.025, elements=4):
    """Clamped column up to B, beam to the right; tip load (H, -P): beam in tension H, column in compression P.

    Small loads: the joint rotates by about 1e4 times the axial strain, and the axial forces
    follow from statics of the undeformed frame only while that rotation is small.
    """
    s = ancf.Structure(joint_method=method)
    s.add_member("column", (0, 0), (0, 0.8), elements=elements, width=0.02, height=0.02, E=E, density=RHO)
    s.add_member("beam", (0, 0.8), (0.6, 0.8), elements=elements, width=0.02, height=0.01, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.add_point_load((0.6, 0.8), (H, -P))
    return s, {"column": -P, "beam": H}


CASES = [("stepped", lambda m: stepped_bar(m, 0.002)), ("stepped", lambda m: stepped_bar(m, 0.001)), ("L", l_frame)]


def sides(build, method, integration="lobatto"):
    structure, axial = build(method)
    system = ancf.System(structure, integration)
    sol = ancf.solve_static(system, load_steps=1)
    exact = {m.name: axial[m.name] / m.EA for m in structure.members}
    return ancf.joint_sides(system, sol.q), exact


@pytest.mark.parametrize("name, build", CASES)
def test_constraint_method_gets_each_side_right(name, build):
    got, exact = sides(build, "constraint")
    assert len(got) == 2
    for side in got:
        assert abs(side.strain / exact[side.member] - 1) < 0.01, (side.member, side.strain, exact[side.member])
        assert abs(side.force_strain / exact[side.member] - 1) < 0.01
    a, b = got
    assert abs(exact[a.member] / exact[b.member]) != pytest.approx(1.0, abs=0.1)  # a real jump


@pytest.mark.parametrize("name, build", CASES)
def test_transformation_method_forces_equal_strains_but_force_balance_recovers_them(name, build):
    got, exact = sides(build, "transformation")
    a, b = got
    # the documented flaw: equal strains, to the round-off of (|r'|^2 - 1) / 2 after a rotation
    assert abs(a.strain - b.strain) <= 4 * np.finfo(float).eps
    for side in got:
        assert abs(side.force_strain / exact[side.member] - 1) < 0.01


@pytest.mark.parametrize("integration", ["lobatto", "gauss"])
def test_force_balance_is_exact_for_a_bar_in_tension(integration):
    got, exact = sides(lambda m: stepped_bar(m, 0.001, elements=2), "transformation", integration)
    for side in got:
        assert side.force_axial == pytest.approx(50.0, rel=1e-9)
        # f_j = Q_int + M a - Q_ext on the position rows: +N times the outward tangent
        assert np.allclose(side.force, (50.0, 0.0) if side.member == "AB" else (-50.0, 0.0), rtol=1e-9, atol=1e-9)
