"""Generalized-alpha against independent truth: order, energy, constraints, a rigid pendulum."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ancf
from ancf.studies.benchmarks import stepped_beam


def soft_l_structure(method="constraint", E=2e7, section=0.02):
    """An L-shaped structure pinned at A, falling and swinging, with a constrained joint."""
    s = ancf.Structure(joint_method=method)
    kw = dict(width=section, height=section, E=E, density=1000.0)
    s.add_member("AB", (0, 0), (0.5, 0), elements=2, **kw)
    s.add_member("BC", (0.5, 0), (0.5, -0.4), elements=2, **kw)
    s.add_support((0, 0), "pinned")
    s.set_gravity((0, -9.81))
    return ancf.System(s)


@pytest.mark.parametrize("rho_inf", [0.6, 1.0])
def test_order_of_accuracy_is_two_for_positions(rho_inf):
    # so stiff that the elastic modes, unresolved by the larger steps, are barely excited:
    # the error is that of the smooth, constrained swing
    system = soft_l_structure(E=2e13, section=0.03)
    t_end = 0.3
    steps = [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4]
    q = []
    for h in steps:
        tr = ancf.solve_dynamic(system, t_end, h, ancf.GeneralizedAlpha(rho_inf), output_times=[t_end])
        assert tr.n_step_reductions == 0
        q.append(tr.q[-1])
    # differences of successive solutions shrink like h^p
    diffs = [np.abs(a - b).max() for a, b in zip(q, q[1:])]
    slope = np.polyfit(np.log(steps[:-1]), np.log(diffs), 1)[0]
    assert abs(slope - 2.0) < 0.15, (slope, diffs)
    assert ancf.GeneralizedAlpha.order == 2


def falling_stepped_beam(rho_inf, h, t_end, elements=8):
    system = ancf.System(stepped_beam("constraint", 0.004, elements))
    return ancf.solve_dynamic(system, t_end, h, ancf.GeneralizedAlpha(rho_inf))


def test_energy_is_conserved_without_numerical_damping():
    tr = falling_stepped_beam(1.0, 1e-3, 0.5)
    scale = np.abs(tr.potential).max()
    assert scale > 1.0  # it really falls: joules of potential energy turn into motion
    assert np.abs(tr.total_energy - tr.total_energy[0]).max() < 1e-4 * scale
    assert tr.n_step_reductions == 0


def test_energy_never_grows_with_numerical_damping():
    tr = falling_stepped_beam(0.8, 1e-2, 2.5)
    scale = np.abs(tr.potential).max()
    E = tr.total_energy
    assert tr.n_step_reductions == 0  # the energy safeguard of the step control did not intervene
    assert E.max() <= E[0] + 1e-9 * scale
    assert E[-1] < E[0] - 1e-6 * scale  # and some is dissipated (2e-5 of the scale here)


def test_constraint_residual_stays_below_the_newton_tolerance():
    newton = ancf.Newton(xtol=1e-11)
    system = ancf.System(stepped_beam("constraint", 0.002, 8))
    tr = ancf.solve_dynamic(system, 1.0, 1e-2, newton=newton)
    assert system.m == 1
    assert tr.constraint_residual.max() <= newton.xtol
    assert np.all(np.array(tr.steps.iterations) >= 1)


def test_reusing_the_factorization_near_convergence_changes_nothing_but_the_work():
    """Newton.reuse_below keeps the last factorization for an increment after a small one: the
    same solution to the Newton tolerance, with fewer factorizations than iterations."""
    system = ancf.System(stepped_beam("constraint", 0.004, 8))
    runs = [
        ancf.solve_dynamic(system, 1.0, 1e-2, newton=ancf.Newton(reuse_below=r), output_times=[1.0])
        for r in (0.0, 1e-6)
    ]
    fresh, reused = runs
    assert fresh.n_factorizations == fresh.n_iterations == fresh.n_iterations_all  # no halvings here
    assert reused.n_factorizations < 0.95 * sum(reused.steps.iterations)
    assert np.abs(reused.q[-1] - fresh.q[-1]).max() < 1e-9


def test_compiled_stretches_take_the_same_steps_as_the_python_loop():
    """Fixed steps run in compiled stretches between output instants; compiled=False sends every
    step through the Python loop: the same steps and states."""
    system = ancf.System(stepped_beam("constraint", 0.004, 6))
    outputs = [0.05, 0.3, 0.5]
    fast = ancf.solve_dynamic(system, 0.5, 1e-2, output_times=outputs)
    slow = ancf.solve_dynamic(system, 0.5, 1e-2, output_times=outputs, compiled=False)
    assert fast.n_steps == slow.n_steps == 50
    assert np.array_equal(fast.t, slow.t) and np.allclose(fast.t, outputs, rtol=0, atol=1e-15)
    assert np.array_equal(fast.steps.t, slow.steps.t) and np.allclose(fast.steps.h, slow.steps.h, rtol=1e-12)
    assert np.array_equal(fast.steps.iterations, slow.steps.iterations)
    assert np.array_equal(fast.q, slow.q) and np.array_equal(fast.lam, slow.lam)
    assert fast.n_iterations_all == slow.n_iterations_all


def test_a_step_that_fails_in_a_compiled_stretch_is_halved_as_in_the_python_loop():
    """H2 = 0.001 on 4 elements halves steps that would raise the energy: the compiled stretch
    hands its failed attempt to the Python loop, which halves it; the same run either way."""
    system = ancf.System(stepped_beam("transformation", 0.001, 4))
    fast = ancf.solve_dynamic(system, 2.5, 1e-2, output_times=[0.6, 2.5])
    slow = ancf.solve_dynamic(system, 2.5, 1e-2, output_times=[0.6, 2.5], compiled=False)
    assert fast.n_step_reductions > 0
    assert fast.reductions == slow.reductions
    assert np.array_equal(fast.steps.t, slow.steps.t) and np.array_equal(fast.q, slow.q)
    assert fast.n_iterations_all == slow.n_iterations_all > fast.n_iterations  # failed attempts, counted once


def test_output_instants_are_hit_exactly():
    system = soft_l_structure()
    tr = ancf.solve_dynamic(system, 0.1, 0.03, output_times=[0.01, 0.05, 0.1])
    assert np.array_equal(tr.t, [0.01, 0.05, 0.1])
    assert tr.index(0.05) == 1
    with pytest.raises(ValueError, match="output instants must lie in"):
        ancf.solve_dynamic(system, 0.1, 0.03, output_times=[0.2])


def test_consistent_initial_acceleration_is_free_fall_at_the_start():
    system = soft_l_structure()
    tr = ancf.solve_dynamic(system, 0.01, 0.01)
    first, last = system.structure.members[0].name, system.structure.members[-1].name
    a_first = ancf.member_nodes(system, tr.a[0], first, rates=True)
    a_last = ancf.member_nodes(system, tr.a[0], last, rates=True)
    # a structure pinned at one end and at rest starts with free fall at the far end: its
    # acceleration is about -g there at t = 0 and the pinned end does not move
    assert abs(a_last[-1, 1] + 9.81) < 1.0
    assert np.allclose(a_first[0, :2], 0.0)


def rigid_l_pendulum_tip(times, L1, L2):
    """Tip of a rigid L (arms L1 along +x, then L2 along -y, uniform line density), pinned at A."""
    # centre of mass and inertia about A per unit mass density (line density cancels)
    m1, m2 = L1, L2
    c = (m1 * np.array([L1 / 2, 0]) + m2 * np.array([L1, -L2 / 2])) / (m1 + m2)
    inertia = m1 * L1**2 / 3 + m2 * (L1**2 + L2**2 / 3)
    g = 9.81

    def rhs(t, y):
        phi, w = y
        cx = np.cos(phi) * c[0] - np.sin(phi) * c[1]
        return [w, -(m1 + m2) * g * cx / inertia]

    sol = solve_ivp(rhs, (0, times[-1]), [0.0, 0.0], t_eval=times, rtol=1e-12, atol=1e-12)
    tip0 = np.array([L1, -L2])
    return np.array(
        [[np.cos(p) * tip0[0] - np.sin(p) * tip0[1], np.sin(p) * tip0[0] + np.cos(p) * tip0[1]] for p in sol.y[0]]
    )


L1, L2 = 0.5, 0.3


def stiff_l_pendulum(method):
    """An L of arms L1 (along +x) and L2 (down), so stiff that it swings like a rigid body, pinned at A."""
    s = ancf.Structure(joint_method=method)
    kw = dict(width=0.03, height=0.03, E=2e13, density=7800.0)
    s.add_member("AB", (0, 0), (L1, 0), elements=2, **kw)
    s.add_member("BC", (L1, 0), (L1, -L2), elements=2, **kw)
    s.add_support((0, 0), "pinned")
    s.set_gravity((0, -9.81))
    return ancf.System(s)


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_very_stiff_l_structure_swings_like_a_rigid_pendulum(method):
    system = stiff_l_pendulum(method)
    times = np.array([0.2, 0.4, 0.6, 0.8, 1.0])
    tr = ancf.solve_dynamic(system, 1.0, 1e-3, ancf.GeneralizedAlpha(0.9), output_times=times)
    tips = np.array([ancf.member_nodes(system, q, "BC")[-1, :2] for q in tr.q])
    exact = rigid_l_pendulum_tip(times, L1, L2)
    assert np.abs(tips - exact).max() < 1e-3 * (L1 + L2)
    assert np.ptp(exact[:, 1]) > 0.2  # a large swing, not a small wiggle


def test_adaptive_steps_meet_the_tolerance_with_fewer_steps():
    system = stiff_l_pendulum("constraint")
    times = np.array([0.25, 0.5, 0.75, 1.0])
    exact = rigid_l_pendulum_tip(times, L1, L2)

    def tip_error(tr):
        tips = np.array([ancf.member_nodes(system, q, "BC")[-1, :2] for q in tr.q])
        return np.abs(tips - exact).max()

    errors, steps = [], []
    for tol in (1e-5, 1e-6):
        tr = ancf.solve_dynamic(system, 1.0, 1e-3, step_control=ancf.StepControl(tol), output_times=times)
        assert np.array_equal(tr.t, times)  # output instants hit exactly
        errors.append(tip_error(tr))
        steps.append(tr.n_steps)
    fixed = ancf.solve_dynamic(system, 1.0, 1e-3, output_times=times)
    assert errors[1] < errors[0]  # a tighter tolerance is more accurate
    assert errors[0] < 2e-3 * (L1 + L2)
    assert steps[0] < fixed.n_steps / 2  # and the loose one needs far fewer steps than h = 1e-3
    assert steps[0] < steps[1]


def test_a_failing_run_says_where_and_keeps_its_output():
    system = ancf.System(stepped_beam("constraint", 0.001, 4))
    newton = ancf.Newton(max_iterations=2)  # too few to converge a step of 0.01 s
    with pytest.raises(ancf.SolverError) as failure:
        ancf.solve_dynamic(system, 0.05, 0.01, newton=newton, max_step_halvings=1)
    message = str(failure.value)
    assert "dynamics: Newton failed at t = " in message
    assert "after 1 halvings: no convergence in 2 iterations" in message
    assert "largest at the" in message and ("member" in message or "joint" in message)
    partial = failure.value.trajectory
    assert not partial.completed and partial.message == message
    assert partial.t[0] == 0.0 and partial.q.shape == (len(partial.t), system.n)
    assert partial.n_step_reductions == 1


def test_the_statistics_of_a_run_say_why_its_steps_were_halved():
    """Results' statistics (summary.json, and ancf run's summary line) count each reason of the halvings."""
    from ancf.cli import _statistics
    from ancf.io.results import Results

    run = ancf.solve_dynamic(ancf.System(stepped_beam("transformation", 0.001, 4)), 2.5, 1e-2, output_times=[2.5])
    statistics = Results.from_trajectory(run).statistics
    parts = [part.split(" x ", 1) for part in statistics["step_reductions_why"].split("; ")]
    assert sum(int(count) for count, _ in parts) == run.n_step_reductions > 0
    assert {why for _, why in parts} == {why for _, _, why in run.reductions}
    line = _statistics(Results.from_trajectory(run))
    assert f"{run.n_step_reductions} step halvings ({statistics['step_reductions_why']})" in line
