"""Warnings for results that may not mean what they seem: large strains, joint strains whose two
recoveries disagree, energy not conserved. Each check warns where it should and stays silent on
sound results."""

from dataclasses import replace

import numpy as np
import pytest

import ancf
from ancf.io.results import Results
from ancf.plausibility import (
    ENERGY_DRIFT,
    SMALL_STRAIN,
    disagreeing_joint_strains,
    energy_drift,
    large_strains,
    plausibility_warnings,
)

E, RHO = 2.0e11, 7800.0


def pulled_bar(strain: float):
    """A clamped beam pulled along its axis so that its axial strain is about `strain`."""
    s = ancf.Structure()
    s.add_member("rod", (0, 0), (1, 0), elements=2, width=0.01, height=0.01, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.add_point_load((1, 0), (strain * E * 1e-4, 0.0))
    return Results.from_static(ancf.solve_static(ancf.System(s), load_steps=4))


def l_frame(method: str):
    s = ancf.Structure(joint_method=method)
    s.add_member("column", (0, 0), (0, 0.8), elements=4, width=0.02, height=0.02, E=E, density=RHO)
    s.add_member("beam", (0, 0.8), (0.6, 0.8), elements=4, width=0.02, height=0.01, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.add_point_load((0.6, 0.8), (0.3, -1.0))
    return Results.from_static(ancf.solve_static(ancf.System(s), load_steps=2))


def test_a_strain_beyond_the_small_strain_range_is_named():
    assert large_strains(pulled_bar(0.5 * SMALL_STRAIN)) == []
    (warning,) = large_strains(pulled_bar(2 * SMALL_STRAIN))
    # Green-Lagrange: P / EA = eps * stretch = eps * sqrt(1 + 2 eps) = 0.02 gives eps = 0.0196
    assert warning.startswith("member rod: axial strain 0.0196 at s = ") and "beyond 1%" in warning


@pytest.mark.parametrize("method", ["constraint", "transformation"])
def test_sound_joint_strains_raise_no_warning(method):
    assert plausibility_warnings(l_frame(method)) == []


def test_method_c_joint_strains_that_disagree_are_named_and_method_t_is_not_checked():
    results = l_frame("constraint")
    sides = results.sides
    j = sides.member.index("beam")
    off = sides.strain.copy()
    off[:, j] = 1.2 * sides.force_strain[:, j] + 0.1 * np.abs(sides.force_strain).max()
    results.sides = replace(sides, strain=off)
    (warning,) = disagreeing_joint_strains(results)
    assert "member beam start" in warning and "use the force-balance strain" in warning
    results.sides = replace(sides, strain=off, method=["transformation"] * len(sides.method))
    assert disagreeing_joint_strains(results) == []


def test_energy_drift_is_told_for_conservative_runs_and_growth_for_dissipative_ones():
    s = ancf.Structure()
    s.add_member("beam", (0, 0), (1, 0), elements=4, width=0.02, height=0.02, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.set_gravity((0, -9.81))
    system = ancf.System(s)
    traj = ancf.solve_dynamic(system, 0.02, 1e-3, ancf.GeneralizedAlpha(rho_inf=1.0))
    results = Results.from_trajectory(traj)
    assert energy_drift(results, 1.0) == []  # generalized-alpha with rho_inf = 1 conserves it here
    scale = np.max(np.abs(results.kinetic) + np.abs(results.strain) + np.abs(results.potential))
    results.kinetic = results.kinetic + np.linspace(0.0, 3 * ENERGY_DRIFT * scale, len(results.t))
    (warning,) = energy_drift(results, 1.0)
    assert "+0.30% of its scale by t = 0.02 s in a conservative integration" in warning
    assert len(energy_drift(results, 0.8)) == 1  # growth: wrong for a dissipative one too
    results.kinetic = results.kinetic - 2 * np.linspace(0.0, 3 * ENERGY_DRIFT * scale, len(results.t))
    assert energy_drift(results, 0.8) == [] and len(energy_drift(results, 1.0)) == 1  # loss: dissipation


def test_round_off_strains_of_a_structure_at_rest_are_not_compared():
    results = l_frame("constraint")
    sides = results.sides
    results.sides = replace(sides, strain=0 * sides.strain, force_strain=1e-16 * np.ones_like(sides.force_strain))
    assert disagreeing_joint_strains(results) == []
