"""Structures of cables in space: planar cases carried into space, and the objectivity of each joint method.

A rigid rotation of a free structure must leave no strain energy, no elastic force and no joint
strain. Method C (the slope_directions constraint kind) and method T at collinear joints keep that
to round-off; method T at a kink in space does not (A^i R g differs from R A^i g), and its error
is measured here against its small-angle value 2 EI phi^2 / l.
"""

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import ancf
from ancf.geometry import rotation_about
from ancf.studies.benchmarks import folded_beam, stepped_beam
from ancf.system import evaluate

STEEL = dict(width=0.01, height=0.01, E=2e11, density=7800.0)
EI = STEEL["E"] * STEEL["width"] * STEEL["height"] ** 3 / 12
AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1), "oblique": (1, -2, 0.5)}


def l_frame(method: str, elements: int = 4) -> ancf.Structure:
    """Two members of 1 m at a right angle in the x-y plane, free in space."""
    s = ancf.Structure(dimension=3, joint_method=method)
    s.add_member("a", (0, 0, 0), (1, 0, 0), elements=elements, **STEEL)
    s.add_member("b", (1, 0, 0), (1, 1, 0), elements=elements, **STEEL)
    return s


def t_frame(method: str, elements: int = 4) -> ancf.Structure:
    """Three members at one joint: two collinear along x, one along y."""
    s = ancf.Structure(dimension=3, joint_method=method)
    s.add_member("a", (0, 0, 0), (1, 0, 0), elements=elements, **STEEL)
    s.add_member("b", (1, 0, 0), (2, 0, 0), elements=elements, **STEEL)
    s.add_member("c", (1, 0, 0), (1, 1, 0), elements=elements, **STEEL)
    return s


def free_folded_beam(method: str) -> ancf.Structure:
    """The study's folded beam in space, without its support and gravity."""
    s = folded_beam(method, 4).in_space()
    s.supports.clear()
    s.gravity = (0.0, 0.0, 0.0)
    return s


def system_of(structure: ancf.Structure) -> ancf.System:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ancf.ObjectivityWarning)
        return ancf.System(structure)


def spurious(system: ancf.System, q: np.ndarray) -> tuple[float, float, float]:
    """Strain energy, largest elastic force and largest force-balance joint strain at q (no loads)."""
    U = system.energies(q, np.zeros(system.n))[1]
    R = np.zeros(system.N)
    evaluate(system.equations(), q, q, np.zeros(system.m), 1.0, 0.0, 0.0, 0.0, R, R[:0], False, False)
    joint_strain = max(abs(side.force_strain) for side in ancf.joint_sides(system, q))
    return U, float(np.abs(R[: system.n]).max()), joint_strain


@pytest.mark.filterwarnings("ignore::ancf.errors.ObjectivityWarning")  # the motion stays in the joint's plane
@pytest.mark.parametrize(
    "case", ["folded transformation", "folded constraint", "stepped transformation", "stepped constraint"]
)
def test_a_planar_case_in_any_plane_of_space_gives_the_planar_joint_strains(case):
    """The study's beams as 3D cables, in the x-y plane and in an oblique plane with gravity turned
    alike: the same motion and joint strains as the planar run, to round-off (Newton converged
    tightly: in another plane its iterates stop elsewhere within a looser tolerance)."""
    shape, method = case.split()
    planar = folded_beam(method, 4) if shape == "folded" else stepped_beam(method, 0.004, 4)
    R = rotation_about((1, 2, 3), 1.1)
    reference = ancf.System(planar)
    newton = ancf.Newton(rtol=1e-13, xtol=1e-14)
    trajectory = ancf.solve_dynamic(reference, 0.1, 0.01, newton=newton, output_times=[0.1])
    expected = [s.force_strain for s in ancf.joint_sides(reference, trajectory.q[-1], trajectory.a[-1], 0.1)]
    for turn in (None, R):
        system = ancf.System(planar.in_space(turn, None if turn is None else (0.3, -1.0, 2.0)))
        length_ratio = 1 if case == "stepped constraint" else 0  # method C's own coordinate at a collinear joint
        assert system.n == reference.n * 3 // 2 + length_ratio  # every node: 6 coordinates instead of 4
        moved = ancf.solve_dynamic(system, 0.1, 0.01, newton=newton, output_times=[0.1])
        got = [s.force_strain for s in ancf.joint_sides(system, moved.q[-1], moved.a[-1], 0.1)]
        # in the x-y plane the arithmetic is the planar one: 1e-10 relative. In another plane every
        # coordinate carries its own round-off, and a strain, a difference from 1 (|r'|^2 - 1), keeps
        # it as an absolute error of some 1e-16 per operation (the stepped beam's joint strains are
        # 4e-7: 1e-15 of them is 2.5e-9 relative), hence atol
        atol = 0.0 if turn is None else 1e-14
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=atol)
        np.testing.assert_allclose(moved.strain, trajectory.strain, rtol=1e-10, atol=atol)


@pytest.mark.parametrize("build", [l_frame, t_frame, free_folded_beam], ids=["L", "T", "folded"])
@pytest.mark.parametrize("axis", list(AXES))
def test_method_c_in_space_is_objective(build, axis):
    """Method C: a rigid rotation of 30 to 180 degrees about any axis leaves round-off only, and the
    joint's constraints hold."""
    system = system_of(build("constraint"))
    scale = EI / 0.25  # the bending energy of a unit rotation of an end element
    for degrees in (30, 90, 150, 180):
        q = ancf.rigid_rotation(system, rotation_about(AXES[axis], math.radians(degrees)))
        U, force, joint_strain = spurious(system, q)
        assert U < 1e-20 * scale and force < 1e-6 and joint_strain < 1e-14, (degrees, U, force, joint_strain)
        assert system.constraint_violation(q) < 1e-14


def test_method_t_in_space_is_objective_at_collinear_joints_and_about_the_joints_normal():
    """Method T's maps are the identity at collinear joints, and commute with rotations about the
    normal of a kinked joint's plane: no spurious strain in either case."""
    collinear = ancf.Structure(dimension=3, joint_method="transformation")
    collinear.add_member("a", (0, 0, 0), (1, 0, 0), elements=4, **STEEL)
    collinear.add_member("b", (1, 0, 0), (2, 0, 0), elements=4, **STEEL)
    collinear.add_member("c", (3, 0, 0), (2, 0, 0), elements=4, **STEEL)  # pointing back: A = -I
    cases = [(system_of(collinear), axis) for axis in AXES.values()]
    cases.append((system_of(l_frame("transformation")), AXES["z"]))
    for system, axis in cases:
        q = ancf.rigid_rotation(system, rotation_about(axis, math.radians(70)))
        U, force, joint_strain = spurious(system, q)
        assert U < 1e-20 and force < 1e-6 and joint_strain < 1e-14


@pytest.mark.parametrize("elements", [4, 8])
def test_method_t_at_a_kink_in_space_strains_under_rotation_as_predicted(elements):
    """The L turned by phi about x or y (out of its plane): member b's joint slope is A R g instead
    of R A g, off by phi, so its end element (length l) bends with 2 EI phi^2 / l for small phi,
    growing with the mesh; at 30 degrees the force-balance joint strain is of order 1e-2."""
    system = system_of(l_frame("transformation", elements))
    l_element = 1.0 / elements
    for axis in ("x", "y"):
        for degrees in (0.1, 1.0):
            phi = math.radians(degrees)
            U, _, _ = spurious(system, ancf.rigid_rotation(system, rotation_about(AXES[axis], phi)))
            assert U == pytest.approx(2 * EI * phi**2 / l_element, rel=2e-2 * degrees)
        U, _, joint_strain = spurious(system, ancf.rigid_rotation(system, rotation_about(AXES[axis], math.radians(30))))
        assert U > 1e3 and 1e-2 < joint_strain < 1e-1


def test_method_t_at_a_kink_in_space_warns():
    with pytest.warns(ancf.ObjectivityWarning, match=r"joint at \(1.0, 0.0, 0.0\).*not objective"):
        ancf.System(l_frame("transformation"))


def test_rigid_rotation_refuses_a_supported_structure():
    s = l_frame("constraint")
    s.add_support((0, 0, 0), "pinned")
    with pytest.raises(ValueError, match="supports hold"):
        ancf.rigid_rotation(ancf.System(s), rotation_about((1, 0, 0), 0.3))


def test_a_spinning_structure_moves_alike_in_every_orientation_with_method_c():
    """The L spinning at 0.5 rad/s about an oblique axis for a quarter turn, no loads, and the same L
    built turned by R spinning about R omega: one motion seen in two frames, so the same energies
    (to Newton's tolerance); the total energy within generalized-alpha's second-order error
    (Omega h)^2 T of its start; the joint's constraint held."""
    rate, h = 0.5, 0.01
    t_end = 0.25 * 2 * math.pi / rate
    omega = rate * np.array(AXES["oblique"]) / np.linalg.norm(AXES["oblique"])
    R = rotation_about((0.3, 1.0, -0.4), 2.0)
    planar = ancf.Structure(joint_method="constraint")
    planar.add_member("a", (0, 0), (1, 0), elements=4, **STEEL)
    planar.add_member("b", (1, 0), (1, 1), elements=4, **STEEL)
    newton = ancf.Newton(rtol=1e-12, xtol=1e-14)
    runs = []
    for turn in (np.eye(3), R):
        system = ancf.System(planar.in_space(turn))
        v = ancf.rigid_velocity(system, angular_velocity=turn @ omega)
        runs.append(
            ancf.solve_dynamic(system, t_end, h, newton=newton, initial=(system.q0, v), output_times=[0.0, t_end])
        )
    first, turned = runs
    T0 = first.kinetic[0]
    assert first.strain[-1] > 1e-8 * T0  # the centrifugal load bends the members
    np.testing.assert_allclose(turned.strain, first.strain, rtol=1e-7, atol=1e-20 * T0)  # (t = 0: round-off)
    np.testing.assert_allclose(turned.kinetic, first.kinetic, rtol=1e-12)
    assert np.abs(first.total_energy - first.total_energy[0]).max() < (rate * h) ** 2 * T0
    assert max(np.abs(first.constraint_residual).max(), np.abs(turned.constraint_residual).max()) < 1e-12


def rolled_up(axis, elements: int = 16) -> tuple[ancf.System, np.ndarray]:
    """A clamped cantilever of 1 m along x under a tip moment 2 pi EI / L about `axis` (normal to it)."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    s = ancf.Structure(dimension=3)
    s.add_member("c", (0, 0, 0), (1, 0, 0), elements=elements, **STEEL)
    s.add_support((0, 0, 0), "clamped")
    s.add_moment((1, 0, 0), tuple(2 * math.pi * EI * a))
    system = ancf.System(s)
    return system, ancf.solve_static(system, load_steps=20).q


def test_a_tip_moment_rolls_a_cable_into_a_circle_in_the_plane_normal_to_it():
    """The moment 2 pi EI / L rolls the cantilever up into one circle (the tip back at the clamp),
    about z as in the planar run (the same curvature to round-off) and about an oblique axis
    (the circle in the plane normal to it, the same curvature)."""
    planar = ancf.Structure()
    planar.add_member("c", (0, 0), (1, 0), elements=16, **STEEL)
    planar.add_support((0, 0), "clamped")
    planar.add_moment((1, 0), 2 * math.pi * EI)
    planar_system = ancf.System(planar)
    q = ancf.solve_static(planar_system, load_steps=20).q
    s = np.linspace(0, 1, 17)
    expected = ancf.member_values(planar_system, q, "c", s).curvature
    for axis in ((0, 0, 1), (0, 1, 1)):
        system, q = rolled_up(axis)
        values = ancf.member_values(system, q, "c", s)
        np.testing.assert_allclose(np.linalg.norm(values.curvature, axis=-1), expected, rtol=1e-7)
        assert np.abs(values.position @ np.asarray(axis)).max() < 1e-9  # in the plane normal to the axis
    # the tip's gap from the clamp: the discretization error, falling with the fourth power of the element length
    gaps = [np.linalg.norm(ancf.point_position(*rolled_up((0, 1, 1), n), (1, 0, 0))) for n in (16, 32)]
    assert gaps[0] < 3e-4 and 12 < gaps[0] / gaps[1] < 20


def test_a_moment_in_space_acts_on_the_slope_through_m_cross_t():
    """The generalized force of a moment M on a slope r' is M x r' / |r'|^2 (its virtual work
    M . (t x delta t)), at a deformed state."""
    system, _ = rolled_up((0, 1, 1), elements=2)
    rng = np.random.default_rng(3)
    q = system.q0 + 0.1 * rng.normal(size=system.n)
    R = {}
    for factor in (0.0, 1.0):
        R[factor] = np.zeros(system.N)
        evaluate(
            system.equations(), q, q, np.zeros(system.m), 1.0, 0.0, factor, 0.0, R[factor], R[factor][:0], False, False
        )
    tip = system.mesh.find_nodes((1, 0, 0))[0]
    slope_block = system.cmap.orientation_block(tip)
    dofs = system.cmap.dofs[slope_block, :3]
    r = system.cmap.values(q, [slope_block])[0, :3]
    M = np.array(system.structure.moments[0].moment)
    Q = np.cross(M, r) / (r @ r)  # (the difference of two residuals: round-off of the elastic forces in it)
    np.testing.assert_allclose(R[0.0][dofs] - R[1.0][dofs], Q, rtol=0, atol=1e-12 * np.abs(Q).max())


def test_a_moment_along_a_cables_axis_is_told_to_do_no_work():
    s = ancf.Structure(dimension=3)
    s.add_member("c", (0, 0, 0), (1, 0, 0), elements=2, **STEEL)
    s.add_support((0, 0, 0), "clamped")
    s.add_moment((1, 0, 0), (3.0, 4.0, 0.0))
    with pytest.warns(UserWarning, match=r"part 3 N m along the member's axis does no work"):
        ancf.System(s)


def collinear(method: str) -> ancf.Structure:
    """Three members on one line meeting at two joints, free in space."""
    s = ancf.Structure(dimension=3, joint_method=method)
    s.add_member("a", (0, 0, 0), (1, 0, 0), elements=2, **STEEL)
    s.add_member("b", (1, 0, 0), (2, 0, 0), elements=2, **STEEL)
    s.add_member("c", (3, 0, 0), (2, 0, 0), elements=2, **STEEL)  # against the line's direction
    return s


def tripod_top(method: str) -> ancf.Structure:
    """Three members meeting at a point out of any common plane, free in space."""
    s = ancf.Structure(dimension=3, joint_method=method)
    for i, foot in enumerate([(1, 0, 0), (-0.5, 0.8, 0.1), (-0.3, -0.9, -0.2)]):
        s.add_member(f"leg{i}", foot, (0, 0, 1), elements=2, **STEEL)
    return s


@pytest.mark.parametrize(
    "build, rows", [(l_frame, 1), (t_frame, 3), (tripod_top, 3), (collinear, 6)], ids=["L", "T", "tripod", "collinear"]
)
def test_method_c_in_space_has_the_right_number_of_equations_of_full_rank_under_any_rotation(build, rows):
    """2n - 3 independent equations at a joint of n members not all on one line; on one line, three
    rows and one length ratio per further member (net 2 equations each): the constraint Jacobian
    keeps full row rank at the reference and after 20 random rigid rotations, with a condition
    number that does not grow."""
    system = system_of(build("constraint"))
    assert system.m == rows
    rng = np.random.default_rng(5)
    conditions = []
    for k in range(21):
        R = np.eye(3) if k == 0 else rotation_about(rng.normal(size=3), rng.uniform(0, math.pi))
        C = system.tangent_and_jacobian(ancf.rigid_rotation(system, R), np.zeros(system.m))[1].toarray()
        singular = np.linalg.svd(C, compute_uv=False)
        assert singular.min() > 1e-8 * singular.max()
        conditions.append(singular.max() / singular.min())
    assert max(conditions) < 1.01 * conditions[0]


def test_method_c_keeps_collinear_members_straight_and_free_to_stretch():
    """The collinear chain, turned rigidly: no strain; stretched member by member along its line
    (each slope its own length): the constraints still hold, so lengths are free at the joint."""
    system = system_of(collinear("constraint"))
    q = ancf.rigid_rotation(system, rotation_about((1, 1, 0), 2.0))
    U, force, joint_strain = spurious(system, q)
    assert U < 1e-20 and force < 1e-6 and joint_strain < 1e-14
    assert system.constraint_violation(q) < 1e-14


def test_rigid_velocity_says_why_method_t_cannot_spin_out_of_the_joints_plane():
    system = system_of(l_frame("transformation"))
    ancf.rigid_velocity(system, angular_velocity=(0, 0, 1.0))  # about the joint's normal: fine
    with pytest.raises(ValueError, match=r"joint at \(1, 0, 0\) cannot turn this way: method T"):
        ancf.rigid_velocity(system, angular_velocity=(1.0, 0, 0))


FEET = [(1.0, 0.0, 0.0), (-0.5, math.sqrt(3) / 2, 0.0), (-0.4, -0.9, 0.1)]
TOP = (0.1, 0.05, 1.5)


def tripod(kinds: tuple[str, ...]) -> ancf.Structure:
    """Three legs of the given kinds ("bar" or "beam") from pinned feet to a common top, rigid there (method C)."""
    s = ancf.Structure(dimension=3, joint_method="constraint")
    for i, (foot, kind) in enumerate(zip(FEET, kinds)):
        s.add_member(f"leg{i}", foot, TOP, elements=1 if kind == "bar" else 4, kind=kind, **STEEL)
        s.add_support(foot, "pinned")
    return s


def truss_displacement(structure: ancf.Structure, force) -> np.ndarray:
    """The top's displacement under a small force by linear truss theory: K = sum EA / L n n^T."""
    K = np.zeros((3, 3))
    for m in structure.members:
        n = (np.array(m.end) - np.array(m.start)) / m.length
        K += m.EA / m.length * np.outer(n, n)
    return np.linalg.solve(K, force)


def tripod_error(kinds, load: float) -> float:
    """The top's displacement against linear truss theory under load times an oblique force, relative."""
    force = load * np.array([30.0, -20.0, -100.0])
    s = tripod(kinds)
    s.add_point_load(TOP, tuple(force))
    system = ancf.System(s)
    q = ancf.solve_static(system, newton=ancf.Newton(rtol=1e-12, xtol=1e-14)).q
    expected = truss_displacement(s, force)
    return np.abs(ancf.point_position(system, q, TOP) - np.array(TOP) - expected).max() / np.abs(expected).max()


def test_a_tripod_of_bars_in_space_moves_as_its_truss():
    """Three bars from pinned feet to a common top, under an oblique load: the top moves as linear
    truss theory says, but for the geometric nonlinearity, which falls in proportion to the load."""
    errors = [tripod_error(("bar",) * 3, load) for load in (1.0, 0.1)]
    assert errors[0] < 2e-5 and 9 < errors[0] / errors[1] < 11


def test_beams_and_a_bar_meet_at_a_rigid_top_in_space():
    """Two beams and a bar at one top (the beams joined rigidly by method C, the bar by its position):
    the truss's displacement, within the beams' bending at the rigid top and the nonlinearity."""
    assert tripod_error(("beam", "beam", "bar"), 1.0) < 3e-5


def test_the_drives_time_derivatives_in_space_match_finite_differences_along_a_motion():
    """C_q v + C_t and gamma of a drive in space (its point moving along x, y and z, its slope
    turning about an oblique axis) against central differences of C(q(t), t) along
    q(t) = q + v s + a s^2 / 2."""
    from ancf.initial import constraint_acceleration
    from ancf.time_functions import TimeFunction

    s = ancf.Structure(dimension=3)
    s.add_member("beam", (0, 0, 0), (1, 0, 0), elements=2, **STEEL)
    motion = dict(x=TimeFunction.harmonic(0.7, 0.2), y=TimeFunction.rate(0.3), z=TimeFunction.rate(-0.1))
    s.add_drive((0, 0, 0), **motion, angle=TimeFunction.spin_up(2, 3), axis=(0.2, 1.0, 0.7))
    system = ancf.System(s)
    assert system.m == 5  # x, y, z and two rows of the slope's direction
    rng = np.random.default_rng(5)
    q, v, a = (system.q0 + 0.1 * rng.standard_normal(system.n), *rng.standard_normal((2, system.n)))
    t, h = 1.1, 1e-4
    C = lambda d: system.drives.values(q + v * d + a * d * d / 2, t + d)  # noqa: E731
    rate, second = (C(h) - C(-h)) / (2 * h), (C(h) - 2 * C(0.0) + C(-h)) / h**2
    C_q = system.tangent_and_jacobian(q, np.zeros(system.m), t)[1].toarray()
    assert np.abs(C_q @ v + system.drives.time_rates(q, t) - rate).max() < 1e-6
    assert np.abs(C_q @ a - constraint_acceleration(system, q, v, t) - second).max() < 1e-5


def test_a_spin_up_in_any_plane_of_space_is_the_planar_one():
    """The example's beam spun up on its hub (a clamped drive turning its slope), built in space in
    the x-y plane and in an oblique plane (the drive's axis the plane's normal): the planar run's
    energies, hub moment and hub force, to round-off."""
    from ancf.io import read_model
    from ancf.io.results import drive_reactions

    planar = read_model(Path(__file__).resolve().parents[1] / "examples" / "spin_up.toml").structure
    newton, T = ancf.Newton(rtol=1e-12, xtol=1e-14), 2.0
    reference = ancf.System(planar)
    expected = ancf.solve_dynamic(reference, T, 0.01, ancf.GeneralizedAlpha(0.9), newton, output_times=[T])
    force, moment = drive_reactions(reference, expected.q, expected.lam, expected.t)
    assert expected.kinetic[-1] > 0.1 and abs(moment[-1, 0]) > 1.0  # it does spin up
    for turn in (np.eye(3), rotation_about((1, 2, 3), 1.1)):
        system = ancf.System(planar.in_space(turn))
        got = ancf.solve_dynamic(system, T, 0.01, ancf.GeneralizedAlpha(0.9), newton, output_times=[T])
        force3, moment3 = drive_reactions(system, got.q, got.lam, got.t)
        np.testing.assert_allclose(got.kinetic, expected.kinetic, rtol=1e-9)
        np.testing.assert_allclose(got.strain, expected.strain, rtol=1e-9)
        np.testing.assert_allclose(
            moment3[-1, 0], moment[-1, 0] * turn[:, 2], rtol=1e-9, atol=1e-9 * abs(moment[-1, 0])
        )
        np.testing.assert_allclose(
            force3[-1, 0], turn[:, :2] @ force[-1, 0], rtol=1e-9, atol=1e-9 * np.abs(force).max()
        )


def test_a_drive_in_space_refuses_an_angle_without_an_axis_or_about_the_members_own_axis():
    from ancf.time_functions import TimeFunction

    s = ancf.Structure(dimension=3)
    s.add_member("beam", (0, 0, 0), (1, 0, 0), elements=2, **STEEL)
    with pytest.raises(ancf.ModelError, match="give an axis"):
        s.add_drive((0, 0, 0), angle=TimeFunction.rate(1.0))
    s.add_drive((0, 0, 0), angle=TimeFunction.rate(1.0), axis=(2.0, 0.0, 0.0))
    with pytest.raises(ancf.ModelError, match="turning a cable about its own axis moves nothing"):
        ancf.System(s)


SPIN_UP_IN_SPACE = """
[model]
dimension = 3
[[materials]]
name = "m"
E = 7.0e10
density = 3000.0
[[sections]]
name = "s"
A = 4.0e-4
I = 2.0e-7
[[members]]
name = "beam"
start = [0.0, 0.0, 0.0]
end = [10.0, 0.0, 0.0]
section = "s"
material = "m"
elements = 4
[[drives]]
point = [0.0, 0.0, 0.0]
angle = { kind = "spin_up", omega = 4.0, duration = 15.0 }
axis = [0.0, 0.6, 0.8]
[analysis]
type = "dynamic"
t_end = 0.5
step = 0.01
output_times = [0.25, 0.5]
"""


def test_a_model_file_drives_a_slope_about_an_axis_in_space(tmp_path):
    """[[drives]] in space: `axis`, the hub's reaction force and moment vectors in results.h5 and
    summary.json; the moment about the axis is the hub torque, and no moment acts about the beam's
    own axis (a cable takes none)."""
    import json

    import h5py

    from ancf.cli import main

    path = tmp_path / "spin.toml"
    path.write_text(SPIN_UP_IN_SPACE)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        force, moment = f["drives/force"][:], f["drives/moment"][:]
        slope = f["members/beam/node_coordinates"][-1, 0, 3:6]  # the hub node's r
    assert force.shape == (2, 1, 3) and moment.shape == (2, 1, 3)
    assert abs(moment[-1, 0] @ np.array([0.0, 0.6, 0.8])) > 0.1
    assert abs(moment[-1, 0] @ slope) < 1e-9 * np.linalg.norm(moment[-1, 0]) * np.linalg.norm(slope)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert len(summary["outputs"][-1]["drives"][0]["moment"]) == 3


def residual(system: ancf.System, q: np.ndarray, lam: np.ndarray, t: float, load_factor: float) -> np.ndarray:
    """R = [F_int - load_factor F_ext + C_q^T lam, C] at q, lam and time t (unscaled)."""
    R = np.zeros(system.N)
    evaluate(system.equations(), q, q, lam, 1.0, 0.0, load_factor, t, R, R[:0], False, False)
    return R


@pytest.mark.parametrize("build", [l_frame, tripod_top, collinear], ids=["L", "tripod", "collinear"])
def test_newtons_matrix_in_space_is_the_derivative_of_the_residual(build):
    """K + lam C_qq and C_q (with every kind of the space: slope directions or parallel slopes with
    their length ratios, a drive turning a slope about an axis, the elements) against central
    differences of the residual at a deformed state with nonzero multipliers; and a moment's
    tangent, whose matrix is the symmetric part of its derivative."""
    from ancf.time_functions import TimeFunction

    s = build("constraint")
    first = s.members[0]
    s.add_drive(first.start, x=TimeFunction.rate(0.1), angle=TimeFunction.rate(0.4), axis=(0.3, 0.2, 1.0))
    s.add_moment(s.members[-1].end, (1.0, -2.0, 0.5))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the moment's part along the axis
        system = ancf.System(s)
    rng = np.random.default_rng(11)
    q = system.q0 + 0.02 * rng.standard_normal(system.n)
    lam = rng.standard_normal(system.m)
    t, h = 0.7, 1e-6
    for load_factor in (0.0, 1.0):
        K, C_q = (M.toarray() for M in system.tangent_and_jacobian(q, lam, t, load_factor))
        D = np.zeros((system.N, system.n))
        for i in range(system.n):
            e = np.zeros(system.n)
            e[i] = h
            D[:, i] = (residual(system, q + e, lam, t, load_factor) - residual(system, q - e, lam, t, load_factor)) / (
                2 * h
            )
        scale = np.abs(D).max()
        # the elements' and constraints' share is symmetric; the moment's (load_factor 1) is not,
        # and Newton's matrix holds its symmetric part
        assert np.abs(K - 0.5 * (D[: system.n] + D[: system.n].T)).max() < 1e-6 * scale
        if load_factor == 0.0:
            assert np.abs(D[: system.n] - D[: system.n].T).max() < 1e-6 * scale
        assert np.abs(C_q - D[system.n :]).max() < 1e-6 * scale


def test_a_cable_sags_under_its_weight_as_the_elastic_catenary():
    """A 2 mm steel cable of 10 m pinned at both ends (no slack) under its weight sags as the elastic
    catenary (Irvine, Cable Structures, 1981: extensible, no bending) says, to 5e-4: left out of
    that solution are the cable's bending stiffness (boundary layers of sqrt(EI / H) = 1.7 cm at
    the supports) and the difference of Green-Lagrange and engineering strain (the strain is 8e-5)."""
    from scipy.optimize import brentq

    L, g = 10.0, 9.81
    s = ancf.Structure(dimension=3)
    s.add_member("cable", (0, 0, 0), (L, 0, 0), elements=32, section=ancf.Section.circle(0.002),
                 material=ancf.Material(2e11, 7800.0))  # fmt: skip
    s.add_support((0, 0, 0), "pinned")
    s.add_support((L, 0, 0), "pinned")
    s.set_gravity((0, 0, -g))
    system = ancf.System(s)
    sag = -ancf.point_position(system, ancf.solve_static(system, load_steps=20).q, (L / 2, 0, 0))[2]
    w, EA = s.members[0].rho_A * g, s.members[0].EA
    V = w * L / 2  # each support's vertical reaction; the unstretched length is the span

    def x(H, p):  # where the point at unstretched arc length p lies, for the horizontal force H
        return H * p / EA + H / w * (math.asinh((w * p - V) / H) + math.asinh(V / H))

    H = brentq(lambda H: x(H, L) - L, 1e-6, 1e6)
    p = L / 2
    exact = -(w * p * p / (2 * EA) - V * p / EA) - H / w * (
        math.sqrt(1 + (V / H) ** 2) - math.sqrt(1 + ((V - w * p) / H) ** 2)
    )
    assert sag == pytest.approx(abs(exact), rel=5e-4)


def test_a_kinked_pendulum_in_space_keeps_its_energy_and_its_joint():
    """Two cables joined rigidly at a kink out of any coordinate plane (method C), pinned at one end,
    falling under gravity: with rho_inf = 1 (no numerical dissipation) the energy error of
    generalized-alpha falls four times with half the step (second order), below 1e-4 of the
    kinetic energy at h = 1 ms, and the joint's constraints hold to round-off."""
    s = ancf.Structure(dimension=3, joint_method="constraint")
    s.add_member("a", (0, 0, 0), (0.5, 0, 0), elements=4, width=0.01, height=0.01, E=2e9, density=7800.0)
    s.add_member("b", (0.5, 0, 0), (0.5, 0.3, 0.2), elements=4, width=0.01, height=0.01, E=2e9, density=7800.0)
    s.add_support((0, 0, 0), "pinned")
    s.set_gravity((0, 0, -9.81))
    system = ancf.System(s)
    errors = []
    for h in (1e-3, 5e-4):
        tr = ancf.solve_dynamic(system, 0.5, h, ancf.GeneralizedAlpha(1.0), ancf.Newton(rtol=1e-10, xtol=1e-12),
                                output_times=np.linspace(0, 0.5, 11))  # fmt: skip
        errors.append(np.abs(tr.total_energy - tr.total_energy[0]).max())
        assert np.abs(tr.constraint_residual).max() < 1e-12
    assert errors[0] < 1e-4 * tr.kinetic.max()
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_modes_in_space_contain_the_planar_ones_and_a_cantilevers_bend_both_ways_alike():
    """The example portal frame turned into an oblique plane: every planar natural frequency is one
    of its modes in space (to 1e-10), beside its out-of-plane ones. A cantilever of cables in space,
    its own reference: each Euler-Bernoulli bending frequency (beta L = 1.8751, 4.6941, 7.8548, ...)
    twice, once per bending plane, to 1e-4 on 16 elements."""
    from ancf.io import read_model

    planar = read_model(Path(__file__).resolve().parents[1] / "examples" / "portal_modes.toml").structure
    in_plane = ancf.linear_modes(ancf.System(planar), 8).frequency
    in_space = ancf.linear_modes(ancf.System(planar.in_space(rotation_about((1, 2, 3), 1.1))), 16).frequency
    assert max(np.abs(in_space - f).min() / f for f in in_plane) < 1e-10
    assert in_space[0] < 0.9 * in_plane[0]  # the portal sways out of its plane first

    s = ancf.Structure(dimension=3)
    s.add_member("c", (0, 0, 0), (0.0, 0.6, 0.8), elements=16, **STEEL)  # 1 m, along an oblique axis
    s.add_support((0, 0, 0), "clamped")
    frequency = ancf.linear_modes(ancf.System(s), 6).frequency
    m = s.members[0]
    exact = np.array([1.875104069, 4.694091133, 7.854757438]) ** 2 / (2 * math.pi) * math.sqrt(m.EI / m.rho_A)
    np.testing.assert_allclose(frequency, np.repeat(exact, 2), rtol=1e-4)


def test_plots_and_animations_of_a_structure_in_space(tmp_path):
    """`ancf plot` draws a structure in space in three orthographic views and a perspective one,
    `ancf animate` in perspective, every output instant a frame; a sweep collects its points' x, y, z."""
    from PIL import Image

    from ancf.cli import main
    from ancf.sweep.collect import Collect, collected_values

    example = Path(__file__).resolve().parents[1] / "examples" / "pendulum_3d.toml"
    out = tmp_path / "out"
    assert main(["run", str(example), "--out", str(out), "--quiet"]) == 0
    assert main(["plot", str(out / "results.h5"), "--out", str(tmp_path / "fig")]) == 0
    assert main(["animate", str(out / "results.h5"), "--out", str(tmp_path / "a.gif")]) == 0
    with Image.open(tmp_path / "a.gif") as gif:
        assert gif.n_frames == 5
    import matplotlib.image

    assert matplotlib.image.imread(tmp_path / "fig" / "shape.png").shape[1] > 1000  # the four views
    from ancf.io import read_model

    model = read_model(example)
    results = model.solve()
    values = collected_values(results, Collect(points=((1.0, 0.0, 0.0),)))
    tip = ancf.point_position(model.system, results.q[-1], (1.0, 0.0, 0.0))
    assert [values[f"{axis}[1,0,0]@end"] for axis in "xyz"] == pytest.approx(tip.tolist(), abs=0)


def test_vtk_files_of_a_structure_in_space_read_back_with_vtk(tmp_path):
    """shape.pvd of the tripod read by VTK's own XML reader (what ParaView uses): the points are the
    deformed positions in space, the tangent unit vectors along the legs, the curvature and moment
    vectors of three components, as results.h5 has them."""
    import h5py
    from test_cli import read_vtp

    from ancf.cli import main

    out = tmp_path / "out"
    assert (
        main(
            ["run", str(Path(__file__).resolve().parents[1] / "examples" / "tripod.toml"), "--out", str(out), "--quiet"]
        )
        == 0
    )
    _, points, point_data = read_vtp(out / "vtk" / "shape_0000.vtp")
    with h5py.File(out / "results.h5") as f:
        names = sorted(f["members"], key=lambda name: f["members"][name].attrs["index"])
        position = np.vstack([f[f"members/{m}/position"][0] for m in names])
        curvature = np.vstack([f[f"members/{m}/curvature"][0] for m in names])
    np.testing.assert_allclose(points, position, rtol=0, atol=1e-15)
    np.testing.assert_allclose(point_data["curvature"], curvature, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(point_data["tangent"], axis=1), 1.0, atol=1e-12)
    assert point_data["moment"].shape == (len(points), 3)
    leg = np.array([0.0, 0.0, 1.5]) - np.array([1.0, 0.0, 0.0])
    assert point_data["tangent"][0] @ leg / np.linalg.norm(leg) > 0.999  # the first leg's foot, along the leg


@pytest.mark.parametrize(
    "edit, where, cause",
    [
        (('start = [0.0, 0.0, 0.0]', 'start = [0.0, 0.0]'), "members[0].start", r"three numbers \[x, y, z\]"),
        (('end = [10.0, 0.0, 0.0]', 'length = 10.0\nangle = 0.0'), "members[0]", r"give end = \[x, y, z\]"),
        (("axis = [0.0, 0.6, 0.8]\n", ""), "drives[0]", "give an axis"),
        (('axis = [0.0, 0.6, 0.8]', 'axis = [0.0, 0.0, 0.0]'), "drives[0]", "axis must not be zero"),
        (('axis = [0.0, 0.6, 0.8]', 'axis = [1.0, 0.0, 0.0]'), "", "turning a cable about its own axis"),
        (('dimension = 3', 'dimension = 4'), "model.dimension", "must be one of 2, 3"),
        (('end = [10.0, 0.0, 0.0]', 'end = [10.0, 0.0, 0.0]\nlength = 5.0'), "members[0]", "length and angle"),
        (('[[drives]]', '[loads]\ngravity = [0.0, -9.81]\n[[drives]]'), "loads.gravity", r"three numbers"),
    ],
    ids=["point of two numbers", "length and angle", "no axis", "zero axis", "axis along the member", "dimension 4",
         "end and length", "planar gravity"],
)  # fmt: skip
def test_a_model_file_in_space_gets_one_clear_error_with_key_and_cause(tmp_path, edit, where, cause):
    """Hostile edits of a model file in space: one ModelError naming the file, the key path and the cause."""
    from ancf.io import read_model

    path = tmp_path / "model.toml"
    assert edit[0] in SPIN_UP_IN_SPACE
    path.write_text(SPIN_UP_IN_SPACE.replace(edit[0], edit[1]))
    with pytest.raises(ancf.ModelError) as info:
        read_model(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: {where}"), message
    assert re.search(cause, message), message


def test_a_cable_in_space_pulled_along_its_axis_stretches_uniformly():
    """The patch test: a clamped cable along an oblique axis under an axial tip force stretches with
    one strain in every element and at every sample point (to round-off), the planar cable's."""
    axis = np.array([1.0, -2.0, 2.0]) / 3.0
    s = ancf.Structure(dimension=3)
    s.add_member("c", (0, 0, 0), tuple(axis), elements=5, **STEEL)
    s.add_support((0, 0, 0), "clamped")
    s.add_point_load(tuple(axis), tuple(2e4 * axis))
    system = ancf.System(s)
    q = ancf.solve_static(system, newton=ancf.Newton(rtol=1e-13, xtol=1e-15)).q
    strain = ancf.member_values(system, q, "c", ancf.post.sample_points(system, "c")).strain
    planar = ancf.Structure()
    planar.add_member("c", (0, 0), (1, 0), elements=5, **STEEL)
    planar.add_support((0, 0), "clamped")
    planar.add_point_load((1, 0), (2e4, 0))
    planar_system = ancf.System(planar)
    expected = ancf.member_values(planar_system, ancf.solve_static(planar_system).q, "c", [0.5]).strain[0]
    assert expected > 1e-4
    np.testing.assert_allclose(strain, expected, rtol=1e-9)


def test_a_nearly_straight_joint_in_space_is_told_and_a_point_of_the_wrong_dimension_refused():
    s = ancf.Structure(dimension=3, joint_method="constraint")
    s.add_member("a", (0, 0, 0), (1, 0, 0), elements=2, **STEEL)
    s.add_member("b", (1, 0, 0), (2, 1e-5, 0), elements=2, **STEEL)
    with pytest.warns(UserWarning, match=r"angle of 1e-05 rad, nearly straight"):
        system = ancf.System(s)
    with pytest.raises(ValueError, match=r"has 2 coordinates; the structure has dimension 3"):
        ancf.point_position(system, system.q0, (1.0, 0.0))
