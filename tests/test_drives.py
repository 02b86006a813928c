"""Drives and loads that vary in time, against independent truth: the steady rotation of a beam
on a hub (closed form), the spin-up maneuver (a floating-frame modal model, tests/rotating_beam.py),
the balance of energy and work, and the linear growth of a resonance (modal prediction)."""

import numpy as np
import pytest
from rotating_beam import clamped_free_roots, floating_frame_tip_deflection, rotating_frequencies

import ancf
from ancf.errors import ModelError
from ancf.time_functions import TimeFunction

# the spin-up maneuver of Kane, Ryan & Banerjee (1987) and Simo & Vu-Quoc (1986)
L, RHO_A, EA, EI, T_S, OMEGA_S = 10.0, 1.2, 2.8e7, 1.4e4, 15.0, 4.0


def hub_beam(members=(("beam", 0.0, L, 8),)):
    """Members along x from a hub at the origin that turns by the spin-up angle (a clamped drive)."""
    height = np.sqrt(12 * EI / EA)  # a rectangle with these EA and EI
    E = 7e10
    area = EA / E
    section = dict(width=area / height, height=height, E=E, density=RHO_A / area)
    s = ancf.Structure()
    for name, start, end, elements in members:
        s.add_member(name, (start, 0), (end, 0), elements=elements, **section)
    s.add_drive((0, 0), "clamped", angle=TimeFunction.spin_up(OMEGA_S, T_S))
    return ancf.System(s)


def in_hub_frame(xy, t):
    """(axial, transverse) coordinates (..., 2) of positions (..., 2) in the frame turning with the hub."""
    theta = TimeFunction.spin_up(OMEGA_S, T_S)(t)[0]
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * xy[..., 0] + s * xy[..., 1], -s * xy[..., 0] + c * xy[..., 1]], axis=-1)


def test_steady_rotation_has_the_centrifugal_axial_force_and_stretch():
    system = hub_beam((("inner", 0.0, L / 2, 4), ("outer", L / 2, L, 4)))
    t = 20.0  # 5 s after the spin-up, its vibration damped out by rho_inf = 0.5
    run = ancf.solve_dynamic(system, t, 0.01, integrator=ancf.GeneralizedAlpha(rho_inf=0.5), output_times=[t])
    q, a = run.q[-1], run.a[-1]
    N = lambda x: RHO_A * OMEGA_S**2 * (L**2 - x**2) / 2  # noqa: E731
    u = lambda x: RHO_A * OMEGA_S**2 * (x * L**2 - x**3 / 3) / (2 * EA)  # noqa: E731
    for name, x0 in (("inner", 0.0), ("outer", L / 2)):
        s = ancf.sample_points(system, name)  # where the element's axial strain is right
        assert np.abs(ancf.member_values(system, q, name, s).axial_force - N(x0 + s)).max() < 0.01 * N(0)
        x = x0 + np.linspace(0, L / 2, 5)
        axial = in_hub_frame(ancf.member_nodes(system, q, name)[:, :2], t)[:, 0]
        assert np.abs(axial - x - u(x)).max() < 0.01 * u(L)
    # the force balance at the joint between the members and at the hub (the drive's reaction)
    for side in ancf.joint_sides(system, q, a, t):
        assert abs(side.force_axial - N(L / 2)) < 0.01 * N(0)
    theta = TimeFunction.spin_up(OMEGA_S, T_S)(t)[0]
    pull_on_the_beam = -run.lam[-1][:2]  # the reaction -C_q^T lam of the drive's x and y rows
    expected = -N(0) * np.array([np.cos(theta), np.sin(theta)])
    assert np.abs(pull_on_the_beam - expected).max() < 0.01 * N(0)


def test_the_modal_reference_has_the_known_frequencies():
    """The reference's own check: without rotation its frequencies are the Euler-Bernoulli ones
    (beta L)^2 sqrt(EI / rho A L^4); slowly spinning, in-plane bending stiffens by the Southwell
    coefficient less the centrifugal softening, omega^2 = omega_0^2 + (1.1933 - 1) Omega^2 at zero
    hub radius (Southwell's 1.1933 for a clamped-free beam)."""
    exact = clamped_free_roots(3) ** 2 * np.sqrt(EI / (RHO_A * L**4))
    assert np.abs(rotating_frequencies(L, RHO_A, EI, 0.0, modes=6)[:3] / exact - 1).max() < 1e-9
    Omega = 0.1
    chordwise = rotating_frequencies(L, RHO_A, EI, Omega, modes=6)[0]
    assert (chordwise**2 - exact[0] ** 2) / Omega**2 == pytest.approx(0.1933, abs=2e-4)


def test_spin_up_tip_deflection_matches_the_floating_frame_reference():
    system = hub_beam()
    times = np.linspace(0.0, 20.0, 201)
    run = ancf.solve_dynamic(system, 20.0, 0.01, integrator=ancf.GeneralizedAlpha(rho_inf=0.9), output_times=times)
    tip = np.array([ancf.member_nodes(system, q, "beam")[-1][:2] for q in run.q])
    w = in_hub_frame(tip, run.t)[:, 1]
    reference = floating_frame_tip_deflection(times, L, RHO_A, EI, T_S, OMEGA_S, modes=4)
    peak = np.abs(reference).max()
    assert 0.3 < peak < 0.5  # the beam lags the hub by a few percent of L during the spin-up, then recovers
    assert np.abs(w - reference).max() < 0.03 * peak
    assert np.abs(w[times > T_S]).max() < 0.05 * peak
    # the linear floating frame without the centrifugal stiffening diverges
    unstiffened = floating_frame_tip_deflection(times[times <= T_S], L, RHO_A, EI, T_S, OMEGA_S, stiffening=False)
    assert np.abs(unstiffened).max() > 50 * peak


def driven_frame_with_loads_that_vary():
    """An L-frame on a base that starts moving (x and slope angle), loaded by forces and a moment
    whose amplitudes are harmonic, a ramp, a table and a step."""
    F = TimeFunction
    s = ancf.Structure()
    section = dict(width=0.02, height=0.01, E=2e10, density=7800)
    s.add_member("post", (0, 0), (0, 1), elements=4, **section)
    s.add_member("arm", (0, 1), (0.8, 1), elements=4, **section)
    s.add_drive((0, 0), "clamped", x=F.spin_up(0.3, 0.5), angle=F.spin_up(2.0, 1.0))
    s.add_point_load((0.8, 1), (0, -20), amplitude=F.harmonic(3.0))
    s.add_moment((0, 1), 5.0, amplitude=F.ramp(0.2, 0.6))
    s.add_distributed_load("arm", (0, -10), amplitude=F.table([0, 0.5, 1.0], [0, 1, -1]))
    s.set_gravity((0, -9.81), amplitude=F.step(0.3))
    return ancf.System(s)


def test_energy_changes_by_the_work_of_the_loads_and_drives():
    system = driven_frame_with_loads_that_vary()
    drifts = []
    for h in (1e-3, 5e-4, 2.5e-4):
        run = ancf.solve_dynamic(
            system, 1.5, h, integrator=ancf.GeneralizedAlpha(rho_inf=1.0), output_times=np.linspace(0, 1.5, 31)
        )
        mechanical = run.kinetic + run.strain + run.potential
        scale = np.abs(mechanical - mechanical[0]).max()
        assert scale > 100.0 and np.abs(run.work).max() > 100.0  # the loads and drives do real work
        drifts.append(np.abs(run.total_energy - run.total_energy[0]).max() / scale)
    assert drifts[0] < 3e-3, drifts
    assert drifts[0] / drifts[1] > 3.0 and drifts[1] / drifts[2] > 3.0, drifts  # the integrator's h^2 error


def test_harmonic_load_at_the_first_frequency_grows_linearly():
    s = ancf.Structure()
    s.add_member("beam", (0, 0), (1, 0), elements=8, width=0.02, height=0.01, E=2e11, density=7800)
    s.add_support((0, 0), "clamped")
    modes = ancf.linear_modes(ancf.System(s), 1)
    omega = modes.omega[0]
    phi_tip = ancf.member_nodes(ancf.System(s), modes.shapes[:, 0], "beam", rates=True)[-1][1]  # M-orthonormal
    P = 0.01  # a tip deflection of 1e-3 of the height after ten periods: linear
    s.add_point_load((1, 0), (0, P), amplitude=TimeFunction.harmonic(omega / (2 * np.pi)))
    system = ancf.System(s)
    period = 2 * np.pi / omega
    run = ancf.solve_dynamic(system, 10 * period, period / 200, integrator=ancf.GeneralizedAlpha(rho_inf=1.0))
    t = run.t
    y = np.array([ancf.member_nodes(system, q, "beam")[-1][1] for q in run.q])
    # mode 1 at resonance: q1 = P phi / (2 omega^2) (sin omega t - omega t cos omega t), whose envelope grows
    # by P phi^2 / (2 omega) at the tip; fit the growing and the bounded parts
    basis = np.stack([t * np.cos(omega * t), t * np.sin(omega * t), np.cos(omega * t), np.sin(omega * t)], axis=1)
    c = np.linalg.lstsq(basis, y, rcond=None)[0]
    assert np.hypot(c[0], c[1]) == pytest.approx(P * phi_tip**2 / (2 * omega), rel=5e-3)


def test_drive_errors_name_the_problem():
    def structure():
        s = ancf.Structure()
        s.add_member("beam", (0, 0), (1, 0), elements=2, width=0.01, height=0.01, E=2e11, density=7800)
        return s

    s = structure()
    s.add_support((0, 0), "clamped")
    s.add_drive((0, 0), angle=TimeFunction.rate(1.0))
    with pytest.raises(ModelError, match=r"drive at \(0.0, 0.0\): the point is also a support"):
        ancf.System(s)
    with pytest.raises(ModelError, match="angle is a step, a jump that no support can follow"):
        structure().add_drive((0, 0), angle=TimeFunction.step(1.0))
    with pytest.raises(ModelError, match="a pinned drive leaves the slope free"):
        structure().add_drive((0, 0), "pinned", angle=TimeFunction.rate(1.0))
    s = structure()
    s.add_drive((0.3, 0), x=TimeFunction.rate(1.0))
    with pytest.raises(ModelError, match="no mesh node there"):
        ancf.System(s)
    # a drive that moves at t = 0 from a structure at rest: the start is told to move with it
    s = structure()
    s.add_drive((0, 0), angle=TimeFunction.rate(1.0))
    with pytest.raises(ValueError, match="violates the joints' and drives' constraints .* angular_velocity"):
        ancf.solve_dynamic(ancf.System(s), 0.1, 0.01)


def settled_beam(motion, load_amplitude=None):
    """A stocky clamped beam whose other end a drive moves up, keeping its slope (a settlement)."""
    s = ancf.Structure()
    s.add_member("beam", (0, 0), (1, 0), elements=8, width=0.01, height=0.1, E=2e11, density=7800)
    s.add_support((0, 0), "clamped")
    s.add_drive((1, 0), y=motion)
    if load_amplitude is not None:
        s.add_point_load((0.5, 0), (0, -1e-3), amplitude=load_amplitude)
    return s


def test_a_settlement_by_a_drive_alone_has_the_reactions_of_beam_theory():
    """Clamped at both ends, one end moved by d across the beam: the force 12 EI d / L^3 and the
    moment 6 EI d / L^2 at the moved end (linear theory; the stretch is 1e-5 of it here). Nothing
    but the drive loads the beam, in statics and from rest in dynamics."""
    from ancf.io.results import Results

    d = 1e-4
    s = settled_beam(TimeFunction.ramp(0.0, 1.0, d), load_amplitude=TimeFunction.ramp(0.0, 1.0))
    EI = s.members[0].EI
    solution = ancf.solve_static(ancf.System(s), load_steps=1, time=0.5)
    results = Results.from_static(solution)
    assert results.drive_force[0, 0, 1] == pytest.approx(12 * EI * (d / 2), rel=1e-4)
    assert abs(results.drive_moment[0, 0]) == pytest.approx(6 * EI * (d / 2), rel=1e-4)
    assert results.constraint_residual[0] < 1e-12  # at the solution's time, not at t = 0
    assert results.amplitudes["loads.point[0]"][0] == pytest.approx(0.5)
    # in dynamics, from rest, the drive's ramp alone: no halvings, and the energy less the work stays
    # within the integrator's error of its start (measured 1.2e-5 of the work)
    run = ancf.solve_dynamic(ancf.System(settled_beam(TimeFunction.ramp(0.0, 0.5, d))), 1.0, 0.01)
    assert run.n_step_reductions == 0 and run.work[-1] > 0
    assert np.abs(run.total_energy - run.total_energy[0]).max() < 1e-4 * run.work[-1]


@pytest.mark.parametrize("hinge_x", [0.0, 1.0])
def test_a_clamped_drive_at_a_hinge_turns_every_beam_there(hinge_x):
    s = ancf.Structure()
    section = dict(width=0.01, height=0.01, E=2e11, density=7800)
    s.add_member("a", (hinge_x - 1, 0), (hinge_x, 0), elements=2, **section)
    s.add_member("b", (hinge_x, 0), (hinge_x, 1), elements=2, **section)
    s.add_joint((hinge_x, 0), "hinge")
    if hinge_x:
        s.add_support((0, 0), "pinned")
    s.add_drive((hinge_x, 0), angle=TimeFunction.rate(1.0))
    system = ancf.System(s)
    solution = ancf.solve_static(system, time=0.3)
    a_end, b_start = ancf.member_nodes(system, solution.q, "a")[-1], ancf.member_nodes(system, solution.q, "b")[0]
    assert np.arctan2(a_end[3], a_end[2]) == pytest.approx(0.3, abs=1e-9)
    assert np.arctan2(b_start[3], b_start[2]) == pytest.approx(np.pi / 2 + 0.3, abs=1e-9)


def test_the_drives_time_derivatives_match_finite_differences_along_a_motion():
    """C_q v + C_t and gamma (C_q a = gamma keeps the rows) against central differences of C(q(t), t)
    along q(t) = q + v s + a s^2 / 2, for position and angle rows moving in time."""
    from ancf import constraints as cons
    from ancf.initial import constraint_acceleration, constraint_velocity
    from ancf.linearization import tangent_and_constraints

    s = ancf.Structure()
    s.add_member("beam", (0, 0), (1, 0), elements=2, width=0.01, height=0.01, E=2e11, density=7800)
    s.add_drive((0, 0), x=TimeFunction.harmonic(0.7, 0.2), y=TimeFunction.rate(0.3), angle=TimeFunction.spin_up(2, 3))
    system = ancf.System(s)
    rng = np.random.default_rng(5)
    q, v, a = (
        system.q0 + 0.1 * rng.standard_normal(system.n),
        rng.standard_normal(system.n),
        rng.standard_normal(system.n),
    )
    t, h = 1.1, 1e-4
    C = lambda d: cons.drive_values(system.drives, q + v * d + a * d * d / 2, t + d)  # noqa: E731
    rate, second = (C(h) - C(-h)) / (2 * h), (C(h) - 2 * C(0.0) + C(-h)) / h**2
    C_q = tangent_and_constraints(system, q, np.zeros(system.m), t)[1].toarray()
    assert np.abs(C_q @ v + cons.drive_time_rates(system.drives, q, t) - rate).max() < 1e-6
    assert constraint_velocity(system, q, v, t) == pytest.approx(np.abs(rate).max(), rel=1e-6)
    assert np.abs(C_q @ a - constraint_acceleration(system, q, v, t) - second).max() < 1e-5
