"""Hinges (method "hinge": positions shared, slopes free) against hand statics and frame theory,
and mechanisms, which statics must refuse with a message that says so.

As in tests/test_bars.py, ancf's statics is compared with linear theory through the odd part of
the response, (x(P) - x(-P)) / 2, which is linear to a relative O(rotation^2): a few 1e-11 at the
rotations of a few 1e-6 of these loads.
"""

import numpy as np
import pytest
from linear_frames import Frame

import ancf
from ancf import ModelError
from ancf.analysis import DynamicAnalysis
from ancf.cli import main

E, RHO = 2.0e11, 7800.0
STEEL = ancf.Material(E, RHO)
TIGHT = ancf.Newton(rtol=1e-12, xtol=1e-14)  # converged to round-off, below the 1e-8 compared


def odd_part(solve, P):
    return (np.asarray(solve(P)) - np.asarray(solve(-P))) / 2


# The three-hinged portal frame: columns pinned at A = (0, 0) and E = (W, 0), rigid corners B and
# D, the beam in two members joined by a hinge at C, its middle. Statically determinate: the
# reactions and moments follow from equilibrium alone. Loads: H to the right at B, P down at C.
W, H_COL = 1.0, 0.6
B, C, D = (0.0, H_COL), (W / 2, H_COL), (W, H_COL)
H_LOAD, P_LOAD = 0.02, 0.04  # N: displacements about 1.5e-6 m, rotations about 3e-6


def three_hinged_statics(H, P):
    """Reactions (x, y) at A and E, by hand: moments about E of the whole frame, then about the
    hinge C of its left part (A, B, C), then the sums of forces."""
    V_A = P / 2 - H * H_COL / W
    H_A = W * V_A / (2 * H_COL)  # left part about C: -(W/2) V_A + H_COL H_A = 0 (the load at C has no arm)
    return np.array([H_A, V_A]), np.array([-H - H_A, P - V_A])


def column_moment(reaction, s):
    """M(s) = EI kappa of a column from its foot (up +y) under its foot's reaction alone: minus the
    moment about the section of the forces below it, -(0, -s) x R = -s R_x."""
    return -s * reaction[0]


def three_hinged(method, factor, n=4):
    s = ancf.Structure(joint_method=method)
    kw = dict(elements=n, width=0.01, height=0.02, E=E, density=RHO)
    s.add_member("left", (0, 0), B, **kw)
    s.add_member("beam_left", B, C, **kw)
    s.add_member("beam_right", C, D, **kw)
    s.add_member("right", (W, 0), D, **kw)
    s.add_joint(C, "hinge")
    s.add_support((0, 0), "pinned")
    s.add_support((W, 0), "pinned")
    s.add_point_load(B, (factor * H_LOAD, 0.0))
    s.add_point_load(C, (0.0, -factor * P_LOAD))
    return s


def three_hinged_response(method, factor, n=4):
    """Displacements of B, C, D; column axial forces from the force balance at the corners and
    from EA eps at mid-height; moments EI kappa at the columns' mid-heights and tops, at both
    beam ends at the hinge and at both corners' beam ends."""
    system = ancf.System(three_hinged(method, factor, n))
    sol = ancf.solve_static(system, load_steps=1, newton=TIGHT)
    q = sol.q
    u = [ancf.point_position(system, q, p) - p for p in (B, C, D)]
    sides = {(d.member, d.end): d for d in ancf.joint_sides(system, q)}
    mid = [ancf.member_values(system, q, m, [H_COL / 2]) for m in ("left", "right")]
    return dict(
        u=np.array(u),
        N_balance=np.array([sides["left", "end"].force_axial, sides["right", "end"].force_axial]),
        N_mid=np.array([v.axial_force[0] for v in mid]),
        M_mid=np.array([v.moment[0] for v in mid]),
        M_top=np.array([sides["left", "end"].moment, sides["right", "end"].moment]),
        M_corner_beam=np.array([sides["beam_left", "start"].moment, sides["beam_right", "end"].moment]),
        M_hinge=np.array([sides["beam_left", "end"].moment, sides["beam_right", "start"].moment]),
        methods={(k, d.method) for k, d in sides.items()},
    )


def odd_three_hinged(method, n=4):
    plus, minus = three_hinged_response(method, 1.0, n), three_hinged_response(method, -1.0, n)
    return {k: (plus[k] - minus[k]) / 2 for k in plus if k != "methods"}, plus["methods"]


def test_three_hinged_frame_statics_by_hand_and_by_the_stiffness_method_agree():
    """The hand statics and the independent stiffness method (tests/linear_frames.py) agree."""
    R_A, R_E = three_hinged_statics(H_LOAD, P_LOAD)
    theory = Frame.from_structure(three_hinged("constraint", 1.0)).solve()
    assert np.allclose(theory.reaction((0, 0)), R_A, rtol=1e-10, atol=0)
    assert np.allclose(theory.reaction((W, 0)), R_E, rtol=1e-10, atol=0)
    scale = abs(column_moment(R_E, H_COL))
    assert abs(theory.moment("left", H_COL) - column_moment(R_A, H_COL)) < 1e-10 * scale
    assert abs(theory.moment("beam_left", W / 2)) < 1e-10 * scale
    assert abs(column_moment(R_A, H_COL)) > 0.2 * scale  # both corners carry moment


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_three_hinged_frame_forces_are_those_of_statics(method):
    """Determinate: the section forces follow from equilibrium whatever the stiffness, so both
    rigid-joint methods must get them (method T too, whose stiffness at the corners is off, see
    test_bars). The cubic element holds the linear moment of each member exactly, so what is
    left is the O(rotation^2) of the odd part, 1e-11 here, and round-off: 1e-8 of the largest
    value. The axial forces of the columns are tiny (strain 2e-10 and 8e-10) against the round-off
    of a Green strain computed from coordinates of size 1, a few eps_mach: their tolerance adds
    10 EA eps_mach (9e-8 N, 3e-6 of the larger force; 1.6 EA eps_mach is seen)."""
    R_A, R_E = three_hinged_statics(H_LOAD, P_LOAD)
    odd, methods = odd_three_hinged(method)
    assert {m for _, m in methods} == {method, "hinge"}
    N = np.array([-R_A[1], -R_E[1]])  # the columns carry the vertical reactions
    EA = three_hinged(method, 1.0).members[0].EA
    for values in (odd["N_balance"], odd["N_mid"]):
        assert np.abs(values - N).max() < 1e-8 * np.abs(N).max() + 10 * EA * np.finfo(float).eps, (values, N)
    M_top = np.array([column_moment(R_A, H_COL), column_moment(R_E, H_COL)])
    scale = np.abs(M_top).max()
    assert np.abs(odd["M_top"] - M_top).max() < 1e-8 * scale, (odd["M_top"], M_top)
    assert np.abs(odd["M_mid"] - M_top / 2).max() < 1e-8 * scale, (odd["M_mid"], M_top / 2)
    # the rigid corners pass the moment on to the beam: at B the column runs into the corner and
    # the beam out of it, the same moment; at D both members run into the corner, and kappa,
    # measured along each member's own direction, changes sign with the direction
    assert np.abs(odd["M_corner_beam"] - M_top * [1, -1]).max() < 1e-8 * scale, (odd["M_corner_beam"], M_top)
    # the hinge carries none: EI kappa at the beam ends there is round-off, eps / h^2 ~ 1e-14 / m
    # times EI ~ 1.3e3 N m^2, against corner moments of 1e-2 N m
    assert np.abs(odd["M_hinge"]).max() < 1e-8 * scale, odd["M_hinge"]


def test_three_hinged_frame_method_c_displacements_match_frame_theory():
    """Method C is exact in the linear limit (each joint side keeps its own axial strain)."""
    theory = Frame.from_structure(three_hinged("constraint", 1.0)).solve()
    exact = np.array([theory.displacement(p) for p in (B, C, D)])
    odd, _ = odd_three_hinged("constraint")
    assert np.abs(odd["u"] - exact).max() < 1e-8 * np.abs(exact).max(), (odd["u"], exact)


def test_three_hinged_frame_method_t_displacements_converge_at_first_order():
    """Method T's corners force one axial strain on column and beam, whose axial forces differ:
    a displacement error of first order in the element size (fitted in test_bars), small here
    where bending dominates the displacements."""
    theory = Frame.from_structure(three_hinged("transformation", 1.0)).solve()
    exact = np.array([theory.displacement(p) for p in (B, C, D)])
    errors = [np.abs(odd_three_hinged("transformation", n)[0]["u"] - exact).max() / np.abs(exact).max() for n in (4, 8)]
    assert errors[0] < 1e-4 and 1.8 < errors[0] / errors[1] < 2.2, errors


def test_three_hinged_frame_method_c_on_a_coarse_mesh():
    """The same frame with 2 elements per member, where the banded solver is the cheaper one."""
    assert ancf.System(three_hinged("constraint", 1.0, n=2)).linear_solver().name == "banded"
    theory = Frame.from_structure(three_hinged("constraint", 1.0, n=2)).solve()
    exact = np.array([theory.displacement(p) for p in (B, C, D)])
    odd, _ = odd_three_hinged("constraint", n=2)
    assert np.abs(odd["u"] - exact).max() < 1e-8 * np.abs(exact).max()


# A beam clamped at both ends, of two members meeting at x = a, loaded there by P (down).
GERBER_A, GERBER_B = 0.4, 0.7


def two_member_beam(method, P, heights=(0.02, 0.015), n=3):
    s = ancf.Structure(joint_method=method)
    s.add_member("left", (0, 0), (GERBER_A, 0), elements=n, width=0.01, height=heights[0], E=E, density=RHO)
    s.add_member(
        "right", (GERBER_A, 0), (GERBER_A + GERBER_B, 0), elements=n, width=0.01, height=heights[1], E=E, density=RHO
    )
    s.add_support((0, 0), "clamped")
    s.add_support((GERBER_A + GERBER_B, 0), "clamped")
    s.add_point_load((GERBER_A, 0), (0.0, -P))
    system = ancf.System(s)
    sol = ancf.solve_static(system, load_steps=1, newton=TIGHT)
    sides = {(d.member, d.end): d for d in ancf.joint_sides(system, sol.q)}
    clamps = [
        ancf.member_values(system, sol.q, "left", [0.0]).moment[0],
        ancf.member_values(system, sol.q, "right", [GERBER_B]).moment[0],
    ]
    w = ancf.point_position(system, sol.q, (GERBER_A, 0))[1]
    return s, w, np.array([sides["left", "end"].moment, sides["right", "start"].moment]), np.array(clamps)


P_GERBER = 0.01  # N


def test_gerber_beam_deflection_at_the_hinge():
    """The hinge passes shear only: two cantilevers side by side, each tip stiffness 3 EI / l^3,
    w = P / (3 EI_1 / a^3 + 3 EI_2 / b^3), shared as P_i = (3 EI_i / l_i^3) w; clamp moments
    -P_1 a and -P_2 b, and none at the hinge.

    The response is odd in P by symmetry (the odd part is the whole), and a beam between two
    clamps stiffens by membrane action by a relative O((w / r)^2), r = sqrt(I / A) the radius of
    gyration: (1.5e-7 / 4.3e-3)^2 = 1.2e-9 here (r of the thinner member)."""
    s, w, M_hinge, M_clamps = two_member_beam("hinge", P_GERBER)
    EI = [m.EI for m in s.members]
    k = np.array([3 * EI[0] / GERBER_A**3, 3 * EI[1] / GERBER_B**3])
    exact = -P_GERBER / k.sum()
    r = np.sqrt(s.members[1].section.I / s.members[1].section.A)
    assert (exact / r) ** 2 < 2e-9
    assert abs(w / exact - 1) < 1e-8, w / exact - 1
    shares = k / k.sum() * P_GERBER
    exact_clamps = -shares * [GERBER_A, GERBER_B]
    assert np.abs(M_clamps - exact_clamps).max() < 1e-8 * np.abs(exact_clamps).max(), (M_clamps, exact_clamps)
    # zero at the hinge: round-off, ~ EI eps / h^2 ~ 1e-11 N m against 4e-3 N m at the clamp
    assert np.abs(M_hinge).max() < 1e-8 * np.abs(exact_clamps).max(), M_hinge


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_a_rigid_joint_carries_the_moment_a_hinge_does_not(method):
    """The same beam, one section, joined rigidly: the clamped-clamped beam with a point load,
    w = P a^3 b^3 / (3 EI L^3) and M = 2 P a^2 b^2 / L^3 (sagging) under the load; with a hinge
    there, no moment and a larger deflection."""
    a, b = GERBER_A, GERBER_B
    L = a + b
    s, w, M_joint, _ = two_member_beam(method, P_GERBER, heights=(0.02, 0.02))
    EI = s.members[0].EI
    assert abs(w / (-P_GERBER * a**3 * b**3 / (3 * EI * L**3)) - 1) < 1e-8
    M = 2 * P_GERBER * a**2 * b**2 / L**3
    assert np.abs(M_joint / M - 1).max() < 1e-8, M_joint / M - 1
    _, w_hinge, M_hinge, _ = two_member_beam("hinge", P_GERBER, heights=(0.02, 0.02))
    assert np.abs(M_hinge).max() < 1e-8 * M
    assert abs(w_hinge) > 2 * abs(w)  # the hinge makes it softer (3.3 times)


# Mechanisms: statics must stop with a message that says what is wrong, not a traceback.
BAR = dict(section=ancf.Section(1e-4), material=STEEL, kind="bar")
BEAM = dict(width=0.01, height=0.02, E=E, density=RHO)
MECHANISM = r"without deforming \(a free motion: a mechanism\).*: statics finds no equilibrium for it"


def bar_square(pins):
    s = ancf.Structure()
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    for i in range(4):
        s.add_member(f"side{i}", corners[i], corners[(i + 1) % 4], elements=1, **BAR)
    for i in pins:
        s.add_support(corners[i], "pinned")
    s.add_point_load((1, 1), (1.0, 0.0))
    return s


def two_bar_truss(tie_elements):
    """A tie and a strut from a wall to a loaded point; the tie in several elements has inner
    nodes that nothing holds across it (a bar has no bending stiffness)."""
    s = ancf.Structure()
    s.add_member("tie", (0, 1), (1, 1), elements=tie_elements, **BAR)
    s.add_member("strut", (0, 0), (1, 1), elements=1, **BAR)
    s.add_support((0, 0), "pinned")
    s.add_support((0, 1), "pinned")
    s.add_point_load((1, 1), (0.0, -1.0))
    return s


def hinged_portal(n):
    """Pinned feet and hinged corners: the frame sways freely."""
    s = ancf.Structure(joint_method="hinge")
    s.add_member("left", (0, 0), (0, 1), elements=n, **BEAM)
    s.add_member("beam", (0, 1), (1, 1), elements=n, **BEAM)
    s.add_member("right", (1, 0), (1, 1), elements=n, **BEAM)
    s.add_support((0, 0), "pinned")
    s.add_support((1, 0), "pinned")
    s.add_point_load((0, 1), (0.1, 0.0))
    return s


def hinged_column(n):
    """A clamped column with a hinge at mid-height: the upper half falls over."""
    s = ancf.Structure()
    s.add_member("lower", (0, 0), (0, 0.5), elements=n, **BEAM)
    s.add_member("upper", (0, 0.5), (0, 1), elements=n, **BEAM)
    s.add_joint((0, 0.5), "hinge")
    s.add_support((0, 0), "clamped")
    s.add_point_load((0, 1), (0.1, 0.0))
    return s


def single_bar(kind):
    s = ancf.Structure()
    s.add_member("bar", (0, 0), (1, 0), elements=1, **BAR)
    s.add_support((0, 0), kind)
    s.add_point_load((1, 0), (1.0, 0.0))
    return s


def test_the_two_bar_truss_of_one_element_per_bar_is_no_mechanism():
    """Statics of the loaded point: tension 1 N in the tie, -sqrt(2) N in the strut; one solve is
    O(strain) = 7e-8 off linear statics."""
    system = ancf.System(two_bar_truss(1))
    sol = ancf.solve_static(system, load_steps=1, newton=TIGHT)
    sides = {(d.member, d.end): d.force_axial for d in ancf.joint_sides(system, sol.q)}
    assert sides["tie", "end"] == pytest.approx(1.0, rel=1e-6)
    assert sides["strut", "end"] == pytest.approx(-np.sqrt(2), rel=1e-6)


@pytest.mark.parametrize(
    "build, moving",
    [
        (lambda: bar_square([0, 1]), "members 'side1', 'side2', 'side3' move"),  # it shears into a rhombus
        (lambda: two_bar_truss(2), "member 'tie' moves"),  # nothing holds its inner node across it
        (lambda: hinged_portal(16), "members 'left', 'beam', 'right' move"),
        (lambda: hinged_portal(2), "members 'left', 'beam', 'right' move"),
        (lambda: hinged_column(16), "member 'upper' moves"),
    ],
    ids=["bar square", "bar of two elements", "hinged portal", "hinged portal coarse",
         "hinged column"],
)  # fmt: skip
def test_a_mechanism_is_refused_before_solving_naming_what_moves(build, moving):
    system = ancf.System(build())
    with pytest.raises(ModelError, match=MECHANISM) as err:
        ancf.solve_static(system, load_steps=1)
    assert str(err.value).startswith(moving), str(err.value)


def test_a_mechanism_names_the_hinges_it_turns_about():
    with pytest.raises(ModelError, match=r"turning about the hinges at \(0, 1\), \(1, 1\)"):
        ancf.solve_static(ancf.System(hinged_portal(4)), load_steps=1)
    with pytest.raises(ModelError, match=r"turning about the hinge at \(0, 0.5\):"):
        ancf.solve_static(ancf.System(hinged_column(4)), load_steps=1)


def test_a_free_motion_is_warned_of_in_dynamics_and_the_motion_is_free():
    """Dynamics runs a mechanism (it may be meant) and warns; the free motion found is one that the
    tangent at the reference does not resist and the supports allow."""
    system = ancf.System(hinged_portal(4))
    motion = ancf.free_motion(system)
    K, _ = system.tangent_and_jacobian(system.q0, np.zeros(system.m))
    K_diagonal = np.abs(K.diagonal()).max()
    assert np.abs(K @ motion.shape).max() < 1e-9 * K_diagonal * np.abs(motion.shape).max()
    analysis = DynamicAnalysis(0.01, 0.005, ancf.GeneralizedAlpha(0.9), ancf.Newton(), None)
    with pytest.warns(ancf.MechanismWarning, match="members 'left', 'beam', 'right' move"):
        analysis.solve(system)


def slender_cantilever():
    """Meshed finely and slender (2048 elements, L/h = 1e4): soft, but no mechanism."""
    s = ancf.Structure()
    s.add_member("a", (0, 0), (10, 0), elements=2048, width=1e-3, height=1e-3, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    return s


@pytest.mark.parametrize("build", [lambda: two_bar_truss(1), slender_cantilever], ids=["truss", "slender"])
def test_a_stiff_structure_has_no_free_motion(build):
    assert ancf.free_motion(ancf.System(build())) is None


def test_a_hinge_between_slender_finely_meshed_members_is_found():
    """The softest motion of a fine mesh (2048 elements per member, L/h = 1e4) is told apart from a
    free one by the element strains it causes, not by the matrix alone."""
    s = ancf.Structure()
    for name, x in (("a", 0.0), ("b", 10.0)):
        s.add_member(name, (x, 0), (x + 10, 0), elements=2048, width=1e-3, height=1e-3, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.add_joint((10, 0), "hinge")
    motion = ancf.free_motion(ancf.System(s))
    assert motion is not None and motion.members == ("b",) and motion.hinges == ((10.0, 0.0),)


def test_a_structure_that_its_supports_hold_entirely_is_refused_in_every_analysis():
    s = ancf.Structure(gravity=(0.0, -9.81))
    s.add_member("bar", (0, 0), (1, 0), elements=1, **BAR)
    s.add_support((0, 0), "pinned")
    s.add_support((1, 0), "pinned")
    system = ancf.System(s)
    held = r"the supports hold every node of the member 'bar': nothing can move or deform"
    with pytest.raises(ModelError, match=held):
        ancf.solve_static(system)
    with pytest.raises(ModelError, match=held):
        ancf.solve_dynamic(system, 0.01, 0.005)


def test_a_single_bar_clamped_at_one_end_is_refused_before_solving():
    """A bar has no slope, so its clamp is a pin and it swings about it: not supported."""
    with pytest.raises(ModelError, match=r"not supported against rigid motion \(members 'bar'\)"):
        ancf.solve_static(ancf.System(single_bar("clamped")), load_steps=1)


def test_a_structure_pinned_at_one_point_is_refused_before_solving():
    with pytest.raises(ModelError, match=r"not supported against rigid motion \(members 'side0', 'side1'"):
        ancf.solve_static(ancf.System(bar_square([0])), load_steps=1)


MECHANISM_FILE = """
[model]
name = "a square of bars pinned at two corners"
[[materials]]
name = "steel"
E = 2.0e11
density = 7800.0
[[sections]]
name = "rod"
A = 1.0e-4
{members}
[[supports]]
point = [0.0, 0.0]
kind = "pinned"
[[supports]]
point = [1.0, 0.0]
kind = "pinned"
[[loads.point]]
point = [1.0, 1.0]
force = [1.0, 0.0]
[analysis]
type = "static"
"""


def test_the_command_line_reports_a_mechanism_without_a_traceback(tmp_path, capsys):
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    members = "".join(
        f'[[members]]\nname = "side{i}"\nkind = "bar"\nstart = [{corners[i][0]}.0, {corners[i][1]}.0]\n'
        f'end = [{corners[(i + 1) % 4][0]}.0, {corners[(i + 1) % 4][1]}.0]\nsection = "rod"\nmaterial = "steel"\n'
        "elements = 1\n"
        for i in range(4)
    )
    path = tmp_path / "square.toml"
    path.write_text(MECHANISM_FILE.format(members=members))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ancf: error: {path}: members 'side1', 'side2', 'side3' move without deforming")
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


def test_dynamics_is_told_of_a_mechanism_inside_a_part_that_also_swings_freely():
    """A square of bars on one pin, and a double pendulum: each swings about its pin and has a
    mechanism inside, so the free motion found mixes both and is not rigid: warned of. A pendulum
    of one stiff piece swings rigidly: not warned of."""
    from ancf.mechanisms import mechanism

    double = ancf.Structure()
    double.add_member("upper", (0, 0), (1, 0), elements=4, **BEAM)
    double.add_member("lower", (1, 0), (2, 0), elements=4, **BEAM)
    double.add_support((0, 0), "pinned")
    double.add_joint((1, 0), "hinge")
    square = mechanism(ancf.System(bar_square([0])))
    assert square is not None and square.members == ("side0", "side1", "side2", "side3")
    assert mechanism(ancf.System(double)).hinges == ((1.0, 0.0),)
    double.joints.clear()  # rigid at (1, 0): one stiff pendulum
    assert mechanism(ancf.System(double)) is None
