"""Starts other than rest: a rigid motion of the whole structure, and a start from a static
equilibrium. Checked against rigid-body kinematics (zero strain, exact translation, rotation at the
given rate, centripetal accelerations at t = 0) and equilibrium (a structure in equilibrium stays)."""

import numpy as np
import pytest

import ancf

E, RHO = 2.0e11, 7800.0


def free_l_frame(method: str) -> ancf.System:
    """An L of two very stiff members (100 times steel), no supports and no loads: it can only move
    rigidly, and deform by its centrifugal forces (BC bends AB by about 3e-7 m at 2 rad/s)."""
    s = ancf.Structure(joint_method=method)
    kw = dict(width=0.02, height=0.02, E=100 * E, density=RHO)
    s.add_member("AB", (0, 0), (1, 0), elements=4, **kw)
    s.add_member("BC", (1, 0), (1, 0.5), elements=4, **kw)
    return ancf.System(s)


def positions(system, q):
    return np.vstack([ancf.member_nodes(system, q, name)[..., :2] for name in ("AB", "BC")])


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_a_uniform_translation_stays_one_without_strain(method):
    system = free_l_frame(method)
    v = ancf.rigid_velocity(system, velocity=(3.0, -4.0))
    traj = ancf.solve_dynamic(system, 0.1, 1e-3, ancf.GeneralizedAlpha(rho_inf=1.0), initial=(system.q0, v))
    moved = positions(system, traj.q[-1]) - positions(system, system.q0)
    np.testing.assert_allclose(moved, np.tile([0.3, -0.4], (len(moved), 1)), rtol=0, atol=1e-12)
    # a = 0 up to Newton's tolerance on q (xtol (1 + size) = 2.5e-10 m) over beta h^2 = 2.5e-7 s^2
    assert np.abs(traj.a).max() < 1e-3 and np.abs(traj.strain).max() < 1e-15
    assert traj.kinetic[0] == pytest.approx(0.5 * 25.0 * RHO * 4e-4 * 1.5, rel=1e-12)  # m v^2 / 2


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_a_rigid_rotation_turns_at_its_rate(method):
    """Absolute coordinates have no rigid-body constraint: the undeformed L starts with zero
    acceleration, and the elastic forces of its centrifugal deformation bend the paths into circles."""
    system = free_l_frame(method)
    w, about = 2.0, np.array([0.5, 0.25])
    v = ancf.rigid_velocity(system, angular_velocity=w, about=about)
    t_end = np.pi / 4 / w  # an eighth of a turn
    traj = ancf.solve_dynamic(
        system, t_end, 2e-4, ancf.GeneralizedAlpha(rho_inf=1.0), output_times=[0.0, t_end], initial=(system.q0, v)
    )
    # a free body: its centre of mass (AB 1 m, BC 0.5 m of equal section) moves on a straight line
    # at the velocity the rotation about `about` gave it, and the body turns about it at w
    centre = (1.0 * np.array([0.5, 0.0]) + 0.5 * np.array([1.0, 0.25])) / 1.5
    drift = w * np.array([-(centre[1] - about[1]), centre[0] - about[0]])
    c, s = np.cos(w * t_end), np.sin(w * t_end)
    turned = (positions(system, system.q0) - centre) @ np.array([[c, s], [-s, c]]) + centre + drift * t_end
    np.testing.assert_allclose(positions(system, traj.q[-1]), turned, rtol=0, atol=1e-6)
    energy = traj.total_energy  # kept to the trapezoidal rule's error on a rotation, of order (w h)^2 = 1.6e-7
    assert abs(energy[-1] - energy[0]) < 1e-6 * energy[0]
    assert traj.constraint_residual.max() < 1e-10


def test_the_start_keeps_the_constraints_to_second_order():
    """From a moving start (q, v) with C_q v = 0, the accelerations a of the start make
    C(q + v t + a t^2 / 2) = O(t^3): the term -(C_q v)_q v is in them (it is not zero here)."""
    from ancf.solvers.modal import null_space_basis

    s = ancf.Structure(joint_method="constraint")
    kw = dict(width=0.02, height=0.02, E=2e7, density=RHO)
    s.add_member("AB", (0, 0), (1, 0), elements=2, **kw)
    s.add_member("BC", (1, 0), (1.4, 0.6), elements=2, **kw)
    s.add_member("BD", (1, 0), (1.3, -0.5), elements=2, **kw)
    system = ancf.System(s)
    rng = np.random.default_rng(7)
    C = system.tangent_and_jacobian(system.q0, np.zeros(system.m))[1]
    v = null_space_basis(C) @ rng.normal(size=system.n - system.m)  # stretching, turning slopes
    traj = ancf.solve_dynamic(system, 1e-3, 1e-3, output_times=[0.0], initial=(system.q0, v))
    a = traj.a[0]
    from ancf.initial import constraint_acceleration

    assert np.abs(constraint_acceleration(system, system.q0, v)).max() > 1e-2  # the term matters here

    def violation(t):
        return system.constraint_violation(system.q0 + v * t + 0.5 * a * t * t)

    ratio = violation(2e-3) / violation(1e-3)
    assert 7.0 < ratio < 9.0, ratio  # third order; without the term it would be 4


def test_a_start_from_static_equilibrium_stays_there():
    s = ancf.Structure(joint_method="constraint")
    kw = dict(width=0.02, height=0.02, E=E, density=RHO)
    s.add_member("column", (0, 0), (0, 0.8), elements=4, **kw)
    s.add_member("beam", (0, 0.8), (0.6, 0.8), elements=4, **kw)
    s.add_support((0, 0), "clamped")
    s.set_gravity((0, -9.81))
    system = ancf.System(s)
    static = ancf.solve_static(system, load_steps=2)
    traj = ancf.solve_dynamic(system, 0.05, 1e-3, initial=(static.q, np.zeros(system.n)))
    assert np.abs(traj.q - static.q).max() < 1e-9 * np.abs(static.q - system.q0).max()
    # the start's accelerations are the static solve's residual (rtol 1e-8 of the load) over the masses
    assert np.abs(traj.a[0]).max() < 1e-4 * 9.81


def test_motions_the_supports_or_joints_forbid_are_refused():
    system = free_l_frame("constraint")
    s = ancf.Structure()
    s.add_member("beam", (0, 0), (1, 0), elements=2, width=0.02, height=0.02, E=E, density=RHO)
    s.add_support((0, 0), "pinned")
    pinned = ancf.System(s)
    with pytest.raises(ValueError, match=r"supports keep the structure from this rigid motion .* \(0, 0\)"):
        ancf.rigid_velocity(pinned, velocity=(1.0, 0.0))
    ancf.rigid_velocity(pinned, angular_velocity=1.0)  # about the pin: allowed
    bent = ancf.rigid_velocity(system, angular_velocity=1.0)
    ends = system.mesh.find_nodes((1.0, 0.0))  # one node per member end at the joint
    bent[system.cmap.dofs[system.cmap.orientation_block(ends[-1])][0]] += 0.1  # BC (along y) turns alone
    with pytest.raises(ValueError, match="violates the joints' constraints"):
        ancf.solve_dynamic(system, 0.01, 1e-3, initial=(system.q0, bent))


FREE_BEAM = """
[[materials]]
name = "steel"
E = 2.0e11
density = 7800.0

[[sections]]
name = "S"
width = 0.02
height = 0.02

[[members]]
name = "beam"
start = [0.0, 0.0]
end = [1.0, 0.0]
section = "S"
material = "steel"
elements = 4

[analysis]
type = "dynamic"
t_end = 0.1
step = 0.001
rho_inf = 1.0
output_times = [0.1]
velocity = [2.0, -1.0]
"""


def test_a_model_file_sets_the_beam_moving(tmp_path):
    from ancf.io import read_model

    path = tmp_path / "free.toml"
    path.write_text(FREE_BEAM)
    model = read_model(path)
    assert model.analysis.velocity == (2.0, -1.0) and model.analysis.settings()["velocity"] == [2.0, -1.0]
    results = model.solve()
    moved = results.members["beam"].position[-1] - results.reference_position("beam", results.members["beam"].s)
    np.testing.assert_allclose(moved, np.tile([0.2, -0.1], (len(moved), 1)), rtol=0, atol=1e-12)


def test_a_model_file_starts_from_the_static_equilibrium_and_refuses_a_motion_its_supports_forbid(tmp_path):
    from ancf.io import read_model

    clamped = FREE_BEAM.replace(
        "[analysis]",
        '[[supports]]\npoint = [0.0, 0.0]\nkind = "clamped"\n\n[loads]\ngravity = [0.0, -9.81]\n\n[analysis]',
    )
    path = tmp_path / "clamped.toml"
    path.write_text(clamped)
    with pytest.raises(
        ancf.ModelError, match=r"analysis\.velocity: the supports keep the structure from this rigid motion"
    ):
        read_model(path)
    path.write_text(clamped.replace("velocity = [2.0, -1.0]", 'start = "static"'))
    model = read_model(path)
    results = model.analysis.solve(model.system)
    static = ancf.solve_static(model.system)
    assert np.abs(results.q[-1] - static.q).max() < 1e-6 * np.abs(static.q - model.system.q0).max()
