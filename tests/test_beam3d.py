"""The fully parameterized beam in space (ancf.elements.beam3d) against independent truth.

The kernels against finite differences of their own energy; rigid motions; patch tests against
energies derived here for the element's interpolation (uniform stretch, shear, twist, constant
curvature in both planes); the mass matrix against rigid motions; cantilevers under a tip force
(through ancf.Structure) and a tip torque (assembled here: no moment load acts on gradient nodes
yet) against beam theory.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from element_kernels import energies, forces, mass_matrix, properties, scales, straight
from space_frame_theory import SpaceFrame

import ancf
from ancf.assembly import element_forces
from ancf.constraints.gradient_frames import GradientFrames
from ancf.elements.base import CHUNK
from ancf.elements.beam3d import BEAM3D, Integration, integration, strain_table
from ancf.geometry import rotation_about
from ancf.io import read_model
from ancf.model import Material, Member, Section
from ancf.studies.benchmarks import folded_beam, stepped_beam

t = BEAM3D
L = 0.3
RULES = t.integrations
ROTATIONS = [((0.3, -1.0, 2.0), 0.7), ((1.0, 0.0, 0.0), np.pi), ((0.0, 1.0, 1.0), np.pi), ((-2.0, 0.5, 0.1), 2.9)]


def deformed(seed, size=0.25):
    rng = np.random.default_rng(seed)
    return straight(t, L) + size * rng.standard_normal(t.coordinates) * scales(t, L)


def element(nodes) -> np.ndarray:
    """Element coordinates from two nodes' (r, r_x, r_y, r_z)."""
    return np.concatenate([np.concatenate(n) for n in nodes])


def turned(e, R, shift=None):
    """Coordinates of the element moved rigidly: every vector turned by R, positions shifted too."""
    v = e.reshape(8, 3) @ R.T
    v[[0, 4]] += 0.0 if shift is None else shift
    return v.ravel()


def strain_energy(e, lengths, rule="lobatto", **props):
    return energies(t, np.atleast_2d(e), lengths, rule, **props)[1]


# ---------------------------------------------------------------------------- the kernels


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("seed", range(3))
def test_force_is_the_gradient_of_the_energy_and_the_tangent_that_of_the_force(rule, seed):
    e = deformed(seed)
    f, k = forces(t, e, L, rule)
    f_fd, k_fd = np.empty_like(f), np.empty_like(k)
    for i in range(t.coordinates):
        h = 1e-6 * max(1.0, abs(e[i]))
        ep, em = e.copy(), e.copy()
        ep[i] += h
        em[i] -= h
        f_fd[i] = (strain_energy(ep, L, rule) - strain_energy(em, L, rule)) / (2 * h)
        k_fd[:, i] = (forces(t, ep, L, rule, with_tangent=False)[0] - forces(t, em, L, rule, with_tangent=False)[0]) / (
            2 * h
        )
    assert np.abs(f - f_fd).max() < 1e-8 * np.abs(f).max()
    assert np.abs(k - k_fd).max() < 1e-8 * np.abs(k).max()
    assert np.array_equal(k, k.T)


@pytest.mark.parametrize("rule", RULES)
def test_the_element_has_only_its_six_rigid_motions_as_zero_energy_modes(rule):
    _, k = forces(t, straight(t, L), L, rule)
    eigenvalues = np.linalg.eigvalsh(k)
    assert np.sum(np.abs(eigenvalues) < 1e-9 * eigenvalues.max()) == 6
    assert eigenvalues.min() > -1e-9 * eigenvalues.max()


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("axis,angle", ROTATIONS)
def test_a_rigid_motion_has_no_strain_energy_and_no_force(rule, axis, angle):
    R = rotation_about(axis, angle)
    e = turned(straight(t, L), R, np.array([3.1, -7.2, 0.4]))
    f, _ = forces(t, e, L, rule, with_tangent=False)
    f_unit, _ = forces(t, deformed(1, size=0.5), L, rule, with_tangent=False)
    assert np.abs(f).max() < 1e-11 * np.abs(f_unit).max()
    assert strain_energy(e, L, rule) < 1e-22 * strain_energy(deformed(1, size=0.5), L, rule)
    v = t.section_values(np.repeat(e[None], 5, axis=0), np.full(5, L), np.linspace(0, 1, 5))
    assert np.abs(v.strain).max() < 1e-14 and np.abs(v.curvature).max() < 1e-13


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("axis,angle", ROTATIONS)
def test_turning_a_deformed_element_keeps_its_energy_and_turns_its_force(rule, axis, angle):
    R = rotation_about(axis, angle)
    e = deformed(5)
    f, k = forces(t, e, L, rule)
    f_turned, k_turned = forces(t, turned(e, R, np.array([0.5, 2.0, -1.0])), L, rule)
    assert strain_energy(turned(e, R), L, rule) == pytest.approx(strain_energy(e, L, rule), rel=1e-13)
    assert np.abs(f_turned - turned(f, R)).max() < 1e-13 * np.abs(f).max()
    Q = np.kron(np.eye(8), R)
    assert np.abs(k_turned - Q @ k @ Q.T).max() < 1e-13 * np.abs(k).max()


# ---------------------------------------------------------------------------- patch tests

EXACT = {"EA": 2.0e4, "GA_y": 7.0e3, "GA_z": 6.0e3, "GJ": 1.5, "EI_y": 2.0, "EI": 3.0}  # element_kernels' PROPERTIES
assert all(properties(1)[k][0] == v for k, v in EXACT.items())


@pytest.mark.parametrize("rule", RULES)
def test_a_uniform_stretch_has_the_energy_of_its_axial_strain(rule):
    stretch = 1.07
    ex, ey, ez = np.eye(3)
    e = element([(np.zeros(3), stretch * ex, ey, ez), (stretch * L * ex, stretch * ex, ey, ez)])
    eps = 0.5 * (stretch**2 - 1.0)
    assert strain_energy(e, L, rule) == pytest.approx(0.5 * EXACT["EA"] * eps**2 * L, rel=1e-13)
    assert t.section_values(e[None], np.array([L]), np.array([0.37])).strain[0] == pytest.approx(eps, rel=1e-13)


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("plane", ["y", "z"])
def test_a_uniform_shear_has_the_energy_of_its_shear_strain(rule, plane):
    """The directors tilted by beta towards the axis, still unit and orthogonal: gamma = sin beta."""
    beta = 0.2
    ex, ey, ez = np.eye(3)
    c, s = math.cos(beta), math.sin(beta)
    d2, d3 = (c * ey + s * ex, ez) if plane == "y" else (ey, c * ez + s * ex)
    e = element([(np.zeros(3), ex, d2, d3), (L * ex, ex, d2, d3)])
    GA = EXACT["GA_y" if plane == "y" else "GA_z"]
    assert strain_energy(e, L, rule) == pytest.approx(0.5 * GA * s**2 * L, rel=1e-13)


def twisted(n, rate, length=1.0):
    """Elements (n, 24) of a straight member along x whose unit directors turn about the axis at `rate`."""
    ex = np.eye(3)[0]
    nodes = []
    for i in range(n + 1):
        x, a = length * i / n, rate * length * i / n
        c, s = math.cos(a), math.sin(a)
        nodes.append((x * ex, ex, np.array([0.0, c, s]), np.array([0.0, -s, c])))
    return np.stack([element(nodes[i : i + 2]) for i in range(n)])


def twist_energy(n, rate, rule, length=1.0):
    """The element's energy of `twisted`, derived: over an element the directors turn by phi = rate
    length / n; interpolated linearly between unit nodal values d2 = ((1 - xi) + xi cos phi, xi sin
    phi) in the section's plane (and d3 alike) they give kappa_1 = sin(phi) / L_e, constant, no
    shear, gamma_yz = 0 and eps_yy = eps_zz = -xi (1 - xi)(1 - cos phi), integrated by the section rule."""
    Le, phi = length / n, rate * length / n
    rule_of_section = integration(rule).rule("section")
    moment4 = float(np.sum(rule_of_section.weights * (rule_of_section.points * (1 - rule_of_section.points)) ** 2))
    per_element = 0.5 * EXACT["GJ"] * math.sin(phi) ** 2 / Le + EXACT["EA"] * Le * (1 - math.cos(phi)) ** 2 * moment4
    return n * per_element


@pytest.mark.parametrize("rule", RULES)
def test_a_uniform_twist_has_the_derived_energy_and_converges_to_gj_twist_squared(rule):
    rate = 1.3  # rad per unit length over a member of length 1
    exact = 0.5 * EXACT["GJ"] * rate**2
    errors = []
    for n in (1, 2, 4, 8, 16):
        e = twisted(n, rate)
        U = strain_energy(e, np.full(n, 1.0 / n), rule)
        assert U == pytest.approx(twist_energy(n, rate, rule), rel=1e-12)
        errors.append(abs(U / exact - 1.0))
        curvature = t.section_values(e, np.full(n, 1.0 / n), np.full(n, 0.3)).curvature
        assert np.allclose(curvature[:, 0], math.sin(rate / n) * n, rtol=1e-12)
        assert np.abs(curvature[:, 1:]).max() < 1e-12
    assert all(b < a / 3 for a, b in zip(errors[1:], errors[2:]))  # second order in the element's twist angle


def arc(n, curvature, plane, length=1.0):
    """Elements (n, 24) of an arc of constant curvature in the x-y plane (bending about z) or the x-z
    plane (about y), the directors following the centre line's frame."""
    nodes = []
    for i in range(n + 1):
        s = length * i / n
        a = curvature * s
        r = np.array([math.sin(a), 1.0 - math.cos(a), 0.0]) / curvature
        tangent, normal = np.array([math.cos(a), math.sin(a), 0.0]), np.array([-math.sin(a), math.cos(a), 0.0])
        if plane == "y":  # bending about the section's y axis: the arc turns towards +z
            swap = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
            nodes.append((swap @ r, swap @ tangent, np.array([0.0, 1.0, 0.0]), swap @ normal))
        else:
            nodes.append((r, tangent, normal, np.array([0.0, 0.0, 1.0])))
    return np.stack([element(nodes[i : i + 2]) for i in range(n)])


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("plane", ["y", "z"])
def test_constant_curvature_has_the_bending_energy_in_each_plane_with_mesh_convergence(rule, plane):
    curvature = 2.0  # the member of length 1 turns by 2 rad
    EI = EXACT["EI_y" if plane == "y" else "EI"]
    exact = 0.5 * EI * curvature**2
    errors = []
    for n in (8, 16, 32, 64):
        e = arc(n, curvature, plane)
        errors.append(abs(strain_energy(e, np.full(n, 1.0 / n), rule) / exact - 1.0))
        kappa = t.section_values(e, np.full(n, 1.0 / n), np.full(n, 0.5)).curvature
        bending = kappa[:, 1] if plane == "y" else kappa[:, 2]
        phi = curvature / n  # at the middle kappa sin(phi) / phi = kappa (1 - phi^2 / 6 ...)
        assert np.allclose(np.abs(bending), curvature, rtol=phi**2 / 4)
        assert np.abs(kappa[:, 0]).max() < 1e-12 and np.abs(kappa[:, 2 if plane == "y" else 1]).max() < 1e-12
    assert errors[-1] < 2e-4
    assert all(b < a for a, b in zip(errors, errors[1:]))


# ---------------------------------------------------------------------------- mass


def test_the_mass_matrix_is_positive_and_moves_rigidly_with_the_sections_inertia():
    rho_A, rho_I, rho_I_y, w = 5.0, 0.02, 0.013, 1.7
    M = mass_matrix(t, L, rho_A, rho_I=rho_I, rho_I_y=rho_I_y)
    assert np.array_equal(M, M.T) and np.linalg.eigvalsh(M).min() > 0
    for direction in np.eye(3):
        v = element([(direction, np.zeros(3), np.zeros(3), np.zeros(3))] * 2)
        assert v @ M @ v == pytest.approx(rho_A * L, rel=1e-13)
    e = straight(t, L)

    def spin(omega):  # the rigid velocity omega x r of every position and omega x a of every gradient
        return np.concatenate([np.cross(omega, x) for x in e.reshape(8, 3)])

    # about the axis: only the directors move, T = rho (I_y + I_z) L w^2 / 2
    v = spin(np.array([w, 0.0, 0.0]))
    assert 0.5 * v @ M @ v == pytest.approx(0.5 * (rho_I + rho_I_y) * L * w**2, rel=1e-13)
    # about z through the end: the body's inertia about z, rho A L^3 / 3 + rho I_z L
    v = spin(np.array([0.0, 0.0, w]))
    assert 0.5 * v @ M @ v == pytest.approx(0.5 * (rho_A * L**3 / 3 + rho_I * L) * w**2, rel=1e-13)
    v = spin(np.array([0.0, w, 0.0]))
    assert 0.5 * v @ M @ v == pytest.approx(0.5 * (rho_A * L**3 / 3 + rho_I_y * L) * w**2, rel=1e-13)


# ---------------------------------------------------------------------------- cantilevers

STEEL = Material(2.0e11, 7800.0, 0.3)
STEEL_ED = dict(E=STEEL.E, density=STEEL.density)


def member_properties(section):
    m = Member("m", (0, 0, 0), (1, 0, 0), section, STEEL, 1, "frame")
    return {p: getattr(m, p) for p in t.properties}


def cantilever(n, length, section, rule="lobatto", points=None, clamp="directions"):
    """Reference coordinates q0 (12 (n + 1)), the map P from free coordinates u (q = q0 + P u) and
    the assembler u -> (P^T f, P^T K P) of n elements along x clamped at x = 0: its position fixed
    and its gradients either fixed ("full") or kept in direction with free lengths ("directions",
    ancf's clamp: NodeType.clamp_map)."""
    props = {k: np.full(n, v) for k, v in member_properties(section).items()}
    p = t.parameters(np.full(n, length / n), props, rule)
    if points is not None:
        table = strain_table(Integration("custom", integration(rule).rules | points))
        p = p._replace(**dict(zip(("table_B", "table_power", "table_constant", "table_term", "table_weight"), table)))
    q0 = np.concatenate([np.concatenate([[length * i / n, 0, 0], np.eye(3).ravel()]) for i in range(n + 1)])
    lengths = t.node_type.clamp_map(np.eye(3).ravel()) if clamp == "directions" else np.zeros((9, 0))
    P = np.zeros((q0.size, lengths.shape[1] + 12 * n))
    P[3:12, : lengths.shape[1]] = lengths
    P[12:, lengths.shape[1] :] = np.eye(12 * n)

    def assemble(u):
        q = q0 + P @ u
        E = np.stack([q[12 * i : 12 * i + 24] for i in range(n)])
        F, packed = np.empty_like(E), np.empty((n, t.packed))
        element_forces(p, np.zeros(t.batch_rows * CHUNK), np.zeros((t.packed, CHUNK)), E, 0 * E, True, False, F, packed)
        f, K = np.zeros_like(q), np.zeros((q.size, q.size))
        for i in range(n):
            f[12 * i : 12 * i + 24] += F[i]
            K[12 * i : 12 * i + 24, 12 * i : 12 * i + 24] += t.unpack(packed[i])
        return P.T @ f, P.T @ K @ P

    return q0, P, assemble


def tip_deflection_linear(n, length, section, load, rule="lobatto", points=None):
    """The tip node's displacement (12) under `load` on its coordinates, linearized at the reference."""
    q0, P, assemble = cantilever(n, length, section, rule, points)
    _, K = assemble(np.zeros(P.shape[1]))
    return (P @ np.linalg.solve(K, P.T @ np.concatenate([np.zeros(q0.size - 12), load])))[-12:]


def square(slender, length=1.0):
    return Section.rectangle(length / slender, length / slender)


@pytest.mark.parametrize("slender", [10, 100, 1000])
@pytest.mark.parametrize("plane", ["y", "z"])
def test_a_cantilever_converges_at_second_order_without_shear_locking(slender, plane):
    """The default rule (shear, bending and the section's terms at the element's ends): a tip force's
    deflection exceeds Euler-Bernoulli's by 1/(12 n^2) for n elements, plus a shear part that does
    not grow with the slenderness L/h (no shear locking): the bending measure is the rotation rate
    of the section frame, (r0''.d2 - d2'.r0') / 2, half centre line and half directors, so the
    directors' shear costs GA and the converged member is a quarter of Timoshenko's P L / (k G A)
    softer than Euler-Bernoulli (measured). Sampled at Gauss points, the shear constraint stiffens
    one element to 3/4 of the deflection, converging under refinement."""
    section = square(slender)
    props = member_properties(section)
    EI = props["EI"] if plane == "y" else props["EI_y"]
    GA = props["GA_y"] if plane == "y" else props["GA_z"]
    P = 1e-3 * EI
    load = np.zeros(12)
    load[1 if plane == "y" else 2] = P
    theory = P / (3 * EI)
    component = 1 if plane == "y" else 2
    shear = 0.25 * P / GA / theory  # the converged shear part, measured
    for n in (1, 2, 4, 8):
        excess = tip_deflection_linear(n, 1.0, section, load)[component] / theory - 1.0
        assert excess == pytest.approx(1.0 / (12 * n * n) + shear, rel=0.05, abs=2e-3 / slender), (n, excess)
    ratios = [
        tip_deflection_linear(n, 1.0, section, load, points={"shear": integration("gauss").rule("shear")})[component]
        / theory
        for n in (1, 2, 4, 8, 16)
    ]
    assert ratios[0] == pytest.approx(0.75, abs=0.02)
    assert all(a < b for a, b in zip(ratios, ratios[1:])) and abs(ratios[-1] - 1.0 - shear) < 2e-3


@pytest.mark.parametrize("rule", RULES)
def test_a_tip_torque_twists_a_cantilever_by_tl_over_gj(rule):
    """The torque T about the axis as the virtual work T e_x . dphi with dphi = 1/2 sum_k a_k x da_k
    over the section frame: forces T/2 e_z on r_y and -T/2 e_y on r_z (linear), and in Newton
    iterations the fixed-axis torque's generalized force at the current frame."""
    section = Section.rectangle(0.02, 0.01)
    GJ = member_properties(section)["GJ"]
    length = 1.0
    for n in (1, 4):
        torque = 1e-4 * GJ / length
        load = np.zeros(12)
        load[8], load[10] = 0.5 * torque, -0.5 * torque  # r_y gets T/2 e_z, r_z gets -T/2 e_y
        u = tip_deflection_linear(n, length, section, load, rule)
        twist = u[8]  # r_y's z component: the angle, linearized
        assert twist == pytest.approx(torque * length / GJ, rel=1e-9)
        assert u[10] == pytest.approx(-twist, rel=1e-9)  # r_z turns alike
        assert np.abs(u[:6]).max() < 1e-9 * twist  # the axis does not move


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def solve_tip_moment(n, section, moment, rule="lobatto", steps=8, length=1.0, clamp="directions"):
    """Equilibrium q of the cantilever (n elements along x) under a tip moment of fixed axis, by
    Newton in NumPy with load steps. The moment acts on the tip's section frame through the virtual
    work M . dphi, dphi = 1/2 sum_k a_k x da_k (a_k = r_x, r_y, r_z): a force 1/2 M x a_k on each
    gradient, whose derivative 1/2 [M]_x moves to the left of Newton's equation."""
    q0, P, assemble = cantilever(n, length, section, rule, clamp=clamp)
    u = np.zeros(P.shape[1])
    for step in range(1, steps + 1):
        M = np.asarray(moment, dtype=float) * step / steps
        for _ in range(40):
            f, K = assemble(u)
            tip = (q0 + P @ u)[-9:].reshape(3, 3)  # the tip's gradients: the last 9 of q and of u
            load = np.zeros_like(f)
            load[-9:] = np.concatenate([0.5 * np.cross(M, a) for a in tip])
            K[-9:, -9:] -= np.kron(np.eye(3), 0.5 * skew(M))
            du = np.linalg.solve(K, load - f)
            u += du
            if np.abs(du).max() < 1e-12 * length:
                break
        else:
            raise AssertionError("Newton did not converge")
    return q0 + P @ u


def test_a_large_tip_torque_turns_the_section_as_derived_and_converges_to_tl_over_gj():
    """Geometrically nonlinear: a torque T of fixed axis along the straight axis, TL/GJ = 1 rad. The
    element's twist energy GJ sin^2(phi) / (2 L_e) (test_a_uniform_twist...) puts each of the n
    elements at sin(2 phi) = 2 T L_e / GJ: the tip turns by n asin(2 T L_e / GJ) / 2, which tends to
    TL/GJ as the mesh refines (n = 1 and 2 have no equilibrium: T > GJ / (2 L_e))."""
    section = Section.rectangle(0.02, 0.01)
    GJ = member_properties(section)["GJ"]
    errors = []
    for n in (4, 8, 16):
        q = solve_tip_moment(n, section, (GJ * 1.0, 0.0, 0.0))
        d2 = q[-6:-3]
        angle = math.atan2(d2[2], d2[1])
        assert angle == pytest.approx(n * math.asin(2.0 / n) / 2, rel=1e-4)
        errors.append(abs(angle - 1.0))
        assert np.abs(q[-12:-9] - (1.0, 0.0, 0.0)).max() < 1e-6  # the tip stays on the axis
    assert errors[-1] < 3e-3 and all(b < a / 3.5 for a, b in zip(errors, errors[1:]))


@pytest.mark.parametrize("plane", ["y", "z"])
def test_a_tip_moment_bends_a_cantilever_into_the_arc_of_curvature_m_over_ei(plane):
    """The relaxed bending patch: a tip moment about z (EI) or y (EI_y) bends the member into a
    circular arc of curvature M/EI turning by 2 rad; tip position and strain energy M^2 L / (2 EI)
    converge (measured: tip errors 9.6e-2, 2.0e-2, 4.9e-3, 1.4e-3 of L with 4 to 32 elements, the
    energy 17 %, 3.4 %, 0.9 %, 0.4 % high). The energy's convergence slows because this test's moment
    also acts on the tip's r_x, which the nodal shear (stiffness GA L_e / 2) ties to the directors:
    that shear energy grows as n (1.1e-4, 2.1e-4, 4.2e-4, 8.3e-4 of the total with 8 to 64 elements)."""
    section = Section.rectangle(0.02, 0.01)
    props = member_properties(section)
    EI = props["EI"] if plane == "z" else props["EI_y"]
    kappa = 2.0
    axis = np.eye(3)[2] if plane == "z" else -np.eye(3)[1]  # both turn the axis towards +y or +z
    side = 1 if plane == "z" else 2
    errors, energy_errors = [], []
    for n in (4, 8, 16, 32):
        q = solve_tip_moment(n, section, EI * kappa * axis)
        expected = np.zeros(3)
        expected[0], expected[side] = math.sin(kappa) / kappa, (1 - math.cos(kappa)) / kappa
        errors.append(np.abs(q[-12:-9] - expected).max())
        U = strain_energy(np.stack([q[12 * i : 12 * i + 24] for i in range(n)]), np.full(n, 1.0 / n), **props)
        energy_errors.append(abs(U / (0.5 * EI * kappa**2) - 1.0))
    assert errors[-1] < 2e-3 and energy_errors[-1] < 5e-3
    assert all(b < a / 3.5 for a, b in zip(errors[:3], errors[1:3]))  # second order to 16 elements,
    assert all(b < a / 2 for a, b in zip(errors[2:], errors[3:]))  # slower from 16 to 32 (measured)
    assert all(b < a / 2 for a, b in zip(energy_errors, energy_errors[1:]))


def test_a_tip_moment_of_2_pi_ei_over_l_rolls_the_cantilever_up_into_a_circle():
    """Ibrahimbegovic's roll-up (Comput. Methods Appl. Mech. Eng. 149, 1997): M = 2 pi EI / L closes
    one circle, the tip back at the clamp with its slope along +x. Measured: the tip 5.6e-2, 1.4e-2
    of L from the clamp with 16 and 32 elements, its slope turned 0.38 and 0.09 rad too far (the
    element's bending is a little soft where each element turns by 2 pi / n)."""
    section = Section.rectangle(0.02, 0.01)
    EI = member_properties(section)["EI"]
    gaps, overturn = [], []
    for n in (16, 32):
        q = solve_tip_moment(n, section, (0.0, 0.0, 2 * math.pi * EI), steps=40)
        gaps.append(np.linalg.norm(q[-12:-9]))
        overturn.append(abs(math.atan2(q[-8], q[-9])))
        assert abs(q[-10]) < 1e-9 and abs(q[-7]) < 1e-9  # in the x-y plane
    assert gaps[1] < gaps[0] / 3.5 and gaps[1] < 0.015
    assert overturn[1] < overturn[0] / 3.5 and overturn[1] < 0.1


# ---------------------------------------------------------------------------- through ancf.Structure


def frame_structure(elements, force, length=1.0, width=0.01, height=0.02):
    s = ancf.Structure(dimension=3)
    s.add_member(
        "m", (0, 0, 0), (length, 0, 0), elements=elements, width=width, height=height, kind="frame", **STEEL_ED
    )
    s.add_support((0, 0, 0), "clamped")
    s.add_point_load((length, 0, 0), force)
    return s


@pytest.mark.parametrize("plane", ["y", "z"])
def test_a_frame_member_in_a_structure_bends_as_its_element_converges_under_a_tip_force(plane):
    """ancf.Structure builds a member of kind 'frame' with the element; its clamp keeps each
    gradient's direction (lengths free). A small tip force in y (about z, EI) or z (about y, EI_y)."""
    width, height = 0.01, 0.02
    EI = 2e11 * (width * height**3 / 12 if plane == "y" else height * width**3 / 12)
    P = 1e-4 * EI
    force = (0.0, P, 0.0) if plane == "y" else (0.0, 0.0, P)
    for n, rule in ((1, "lobatto"), (4, "lobatto"), (2, "gauss"), (8, "gauss")):
        system = ancf.System(frame_structure(n, force), integration=rule)
        q = ancf.solve_static(system, newton=ancf.Newton(rtol=1e-12, xtol=1e-14)).q
        tip = ancf.point_position(system, q, (1.0, 0.0, 0.0))
        deflection = tip[1 if plane == "y" else 2]
        expected = P / (3 * EI)
        # lobatto: 1/(12 n^2) more than Euler-Bernoulli, and the shear part (below 1e-4 at L/h = 50);
        # gauss: the shear constraint at Gauss points stiffens it by about 1/(4 n^2)
        excess = 1.0 / (12 * n * n) if rule == "lobatto" else -1.0 / (4 * n * n)
        assert deflection / expected - 1.0 == pytest.approx(excess, abs=1e-4 if rule == "lobatto" else 2e-3)
        assert abs(tip[2 if plane == "y" else 1]) < 1e-9 * abs(deflection)


def elastica_tip(load, length=1.0, steps=4000):
    """Tip (x, y) of the inextensible Euler-Bernoulli cantilever along x under a tip force in y of
    load = P L^2 / EI: x' = cos t, y' = sin t, t' = m, m' = -load cos t (m the moment over EI, s in
    units of L), t(0) = 0 and m(1) = 0 by shooting on m(0) (RK4, secant)."""

    def shoot(m0):
        z, h = np.array([0.0, 0.0, 0.0, m0]), 1.0 / steps

        def rate(z):
            return np.array([math.cos(z[2]), math.sin(z[2]), z[3], -load * math.cos(z[2])])

        for _ in range(steps):
            k1 = rate(z)
            k2 = rate(z + h / 2 * k1)
            k3 = rate(z + h / 2 * k2)
            k4 = rate(z + h * k3)
            z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return z

    a, b = load, 0.5 * load
    for _ in range(50):
        fa, fb = shoot(a)[3], shoot(b)[3]
        if abs(fb) < 1e-13:
            break
        a, b = b, b - fb * (b - a) / (fb - fa)
    return length * shoot(b)[:2]


def test_a_frame_member_bends_into_the_elastica_under_a_large_tip_force():
    """Large deflection in the x-y plane through ancf.Structure, tip force 3 EI / L^2: the tip
    converges to the elastica's (solved here), at second order until the member's own shear part
    (L/h = 50) shows: the element is softer than the cable at a coarse mesh (measured: 8 elements
    2.8e-3 of L off, the cable 4e-5)."""
    width, height = 0.01, 0.02
    EI = 2e11 * width * height**3 / 12
    expected = elastica_tip(3.0)
    errors = []
    for n in (4, 8, 16, 32):
        s = ancf.Structure(dimension=3)
        s.add_member("m", (0, 0, 0), (1, 0, 0), elements=n, width=width, height=height, kind="frame", **STEEL_ED)
        s.add_support((0, 0, 0), "clamped")
        s.add_point_load((1, 0, 0), (0.0, 3.0 * EI, 0.0))
        system = ancf.System(s)
        tip = ancf.point_position(system, ancf.solve_static(system, load_steps=10).q, (1.0, 0.0, 0.0))
        assert abs(tip[2]) < 1e-12
        errors.append(np.abs(tip[:2] - expected).max())
    assert errors[-1] < 5e-4 and errors[1] < errors[0] / 3.5 and all(b < a / 2 for a, b in zip(errors, errors[1:]))


def test_a_frame_cantilevers_frequencies_are_those_of_bending_both_ways_torsion_and_stretch():
    """Through ancf.Structure and linear_modes: a clamped member of 32 elements, section 20 x 10 mm.
    Bending about z (EI) and y (EI_y) at the Euler-Bernoulli frequencies (beta L = 1.8751, 4.6941;
    rotary inertia and the element's shear part make them a little lower: the second mode about y,
    L/h = 100, by 1.4e-3), the first torsion mode at sqrt(GJ / (rho I_p)) / (4 L),
    which reads the mass of the directors (rho I_z for r_y, rho I_y for r_z), the first axial one
    at sqrt(E / rho) / (4 L)."""
    section, length = Section.rectangle(0.02, 0.01), 1.0
    s = ancf.Structure(dimension=3)
    m = s.add_member("m", (0, 0, 0), (length, 0, 0), section, STEEL, elements=32, kind="frame")
    s.add_support((0, 0, 0), "clamped")
    frequency = ancf.linear_modes(ancf.System(s), 14).frequency
    bending = np.array([1.875104069, 4.694091133]) ** 2 / (2 * math.pi * length**2)
    expected = np.concatenate([bending * math.sqrt(m.EI / m.rho_A), bending * math.sqrt(m.EI_y / m.rho_A)])
    torsion = math.sqrt(m.GJ / (m.rho_I + m.rho_I_y)) / (4 * length)
    axial = math.sqrt(STEEL.E / STEEL.density) / (4 * length)
    for f, tolerance in [(f, 2e-3) for f in expected] + [(torsion, 1e-3), (axial, 1e-5)]:
        assert np.abs(frequency / f - 1.0).min() < tolerance, f


@pytest.mark.filterwarnings("ignore::ancf.errors.ObjectivityWarning")
def test_a_corner_of_frame_members_joined_by_method_t_turns_rigidly_without_strain():
    """Three frame members at a corner, joined by method T (the joint's gradient matrix J, member i's
    J Q^i): a rigid rotation J -> R J carries every member's gradients along, so no strain energy
    arises for any axis and angle (round-off against the energy of a unit bending rotation)."""
    kw = dict(width=0.02, height=0.01, elements=4, kind="frame", **STEEL_ED)
    s = ancf.Structure(dimension=3, joint_method="transformation")
    s.add_member("a", (0, 0, 0), (1, 0, 0), **kw)
    s.add_member("b", (1, 0, 0), (1, 1, 0), **kw)
    s.add_member("c", (1, 0, 0), (1, 0, 1), **kw)
    system = ancf.System(s)
    scale = s.members[0].EI / 0.25
    for axis in ((1, 0, 0), (0, 1, 0), (0, 0, 1), (1, -2, 0.5)):
        for degrees in (30, 90, 180):
            q = ancf.rigid_rotation(system, rotation_about(axis, math.radians(degrees)))
            assert system.energies(q, np.zeros(system.n))[1] < 1e-20 * scale


@pytest.mark.filterwarnings("ignore::ancf.errors.ObjectivityWarning")
@pytest.mark.parametrize("segments", [16, 32])
def test_the_45_degree_bend_reaches_the_published_tip_displacement(segments):
    """Bathe & Bolourchi's 45 degree bend (Int. J. Numer. Meth. Eng. 14, 1979; also Simo & Vu-Quoc
    1986): an arc of radius 100 in the x-y plane, clamped at the origin, unit square section,
    E = 1e7, nu = 0, J = 1/6, shear factor 5/6, a tip force of 600 in +z. Here the arc is a chain of
    straight frame members of one element each joined by method T. Published tip displacements
    differ by about 1 % between authors; a converged finite element reference is about
    (-23.65, -13.72, 53.58) (the project's physics brief for 3D): within 0.5 % of its length here."""
    R = 100.0
    section = Section(1.0, 1 / 12, 1 / 12, 1 / 6, 5 / 6, 5 / 6)
    material = Material(1e7, 1.0, 0.0)
    s = ancf.Structure(dimension=3, joint_method="transformation")
    points = [(R * math.sin(a), R - R * math.cos(a), 0.0) for a in np.linspace(0, math.pi / 4, segments + 1)]
    for i in range(segments):
        s.add_member(f"m{i}", points[i], points[i + 1], section, material, elements=1, kind="frame")
    s.add_support(points[0], "clamped")
    s.add_point_load(points[-1], (0, 0, 600.0))
    system = ancf.System(s)
    q = ancf.solve_static(system, load_steps=20).q
    displacement = ancf.point_position(system, q, points[-1]) - np.array(points[-1])
    reference = np.array([-23.65, -13.72, 53.58])
    assert np.linalg.norm(displacement - reference) < 5e-3 * np.linalg.norm(reference)


# ------------------------------------------------------------- rigid joints between frame members


def l_of_frames(method, elements, load=1.0, a=1.0, b=0.8, h=0.02):
    """Member 'a' along x, clamped at the origin, and 'b' along y from its end, rigidly joined; a
    force out of their plane at b's tip: b bends, and its root moment twists a (torsion, GJ)."""
    s = ancf.Structure(dimension=3, joint_method=method)
    for name, start, end in (("a", (0, 0, 0), (a, 0, 0)), ("b", (a, 0, 0), (a, b, 0))):
        s.add_member(name, start, end, width=h, height=h, elements=elements, kind="frame", **STEEL_ED)
    s.add_support((0, 0, 0), "clamped")
    s.add_point_load((a, b, 0), (0, 0, load))
    return s


def linear_tip(structure, point):
    """The displacement of `point` by the linearized equations at the reference: [K C^T; C 0]."""
    system = ancf.System(structure)
    K, C = system.tangent_and_jacobian(system.q0, np.zeros(system.m))
    A = np.block([[K.toarray(), C.toarray().T], [C.toarray(), np.zeros((system.m, system.m))]])
    u = np.linalg.solve(A, np.concatenate([system.loads.forces.forces[0], np.zeros(system.m)]))[: system.n]
    return ancf.point_position(system, system.q0 + u, point) - ancf.point_position(system, system.q0, point)


def test_an_l_of_frame_members_loaded_out_of_its_plane_meets_linear_frame_theory_by_both_methods():
    """Tip deflection P a^3/(3 EI_a) + P b^3/(3 EI_b) + P b^2 a/(GJ_a) (the corner turns b with a's
    twist), approached at second order by method T (the joint's gradient matrix shared through
    constant rotations) and by method C (three rotation rows): measured 7.1e-3, 4.7e-4 and 5.9e-5
    of it with 2, 8 and 32 elements per member."""
    s = l_of_frames("transformation", 1)
    a, b = s.members
    theory = 1.0 / (3 * a.EI_y) + 0.8**3 / (3 * b.EI_y) + 0.8**2 / a.GJ
    errors = {}
    for method in ("transformation", "constraint"):
        errors[method] = [linear_tip(l_of_frames(method, n), (1.0, 0.8, 0.0))[2] / theory - 1 for n in (2, 8, 32)]
    # the methods differ by the section's stretch at the joint (shared by T, free by C): 5e-6 of it
    np.testing.assert_allclose(errors["constraint"], errors["transformation"], atol=1e-5)
    e = errors["transformation"]
    assert e[0] > e[1] * 12 and e[1] > e[2] * 6 and 0 < e[2] < 1e-4, e  # then the members' shear part shows


def corner_of_frames(method):
    s = ancf.Structure(dimension=3, joint_method=method)
    kw = dict(width=0.02, height=0.01, elements=3, kind="frame", **STEEL_ED)
    s.add_member("a", (0, 0, 0), (1, 0, 0), **kw)
    s.add_member("b", (1, 0, 0), (1, 1, 0), **kw)
    s.add_member("c", (1, 0, 0), (1, 0, 1), **kw)
    return s


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, -2, 0.5)])
def test_method_c_between_frame_members_is_objective_and_regular_under_rotation(axis):
    """Three frame members at a corner, method C: two blocks of three rows; any rigid rotation
    leaves no strain energy, holds the rows, and keeps the Jacobian's full rank."""
    system = ancf.System(corner_of_frames("constraint"))
    assert system.m == 6
    scale = system.structure.members[0].EI / (1 / 3)
    for degrees in (0, 30, 90, 180):
        q = ancf.rigid_rotation(system, rotation_about(axis, math.radians(degrees)))
        assert system.energies(q, np.zeros(system.n))[1] < 1e-20 * scale
        assert system.constraint_violation(q) < 1e-14
        _, C = system.tangent_and_jacobian(q, np.zeros(system.m))
        assert np.linalg.matrix_rank(C.toarray(), tol=1e-9) == 6


def test_method_c_rows_between_frames_have_their_exact_jacobian_and_hessian():
    """At a deformed state: C_q against central differences of C, and lam C_qq (the tangent with
    multipliers less the one without) against differences of C_q^T lam."""
    system = ancf.System(corner_of_frames("constraint"))
    rng = np.random.default_rng(3)
    q = system.q0 + 0.05 * rng.standard_normal(system.n)
    lam = rng.standard_normal(system.m)
    K0, C = system.tangent_and_jacobian(q, np.zeros(system.m))
    K1, _ = system.tangent_and_jacobian(q, lam)
    h = 1e-6
    columns = rng.choice(system.n, 12, replace=False)
    for j in columns:
        dq = np.zeros(system.n)
        dq[j] = h
        Cp, Cm = (system.constraint_kind(GradientFrames).values(q + s * dq) for s in (1, -1))
        np.testing.assert_allclose((Cp - Cm) / (2 * h), C.toarray()[:, j], rtol=1e-7, atol=1e-9)
        _, Jp = system.tangent_and_jacobian(q + dq, np.zeros(system.m))
        _, Jm = system.tangent_and_jacobian(q - dq, np.zeros(system.m))
        np.testing.assert_allclose((Jp - Jm).T @ lam / (2 * h), (K1 - K0).toarray()[:, j], rtol=1e-6, atol=1e-8)


# ------------------------------------------------------------- the reference study with frames


def study_joint_strains(build, method, kind, t):
    """(kinematic, force-balance) strains of both joint sides at t, 8 elements per member."""
    planar = build(method, 8)
    structure = planar.in_space()
    if kind == "frame":
        structure.members = [replace(m, kind="frame") for m in structure.members]
    system = ancf.System(structure)
    tr = ancf.solve_dynamic(system, t, 0.01, newton=ancf.Newton(rtol=1e-10, xtol=1e-12), output_times=[t])
    return np.array([(d.strain, d.force_strain) for d in ancf.joint_sides(system, tr.q[-1], tr.a[-1], t)])


@pytest.mark.filterwarnings("ignore::ancf.errors.ObjectivityWarning")
def test_the_study_with_frames_method_t_forces_the_stepped_beams_strains_equal_and_misreads_the_folded_ones():
    """The study's open question for fully parameterized elements (benchmarks/study_frames.py has the
    table). Method T shares the joint's gradient matrix: at the stepped beam's collinear joint both
    members' r_x is one vector, so their kinematic axial strains are forced equal, as with cables;
    at the folded beam's right angle one member's r_x is the other's director, so each member's
    kinematic strain is the other's section stretch, far from its axial strain. The force-balance
    strains are right with either method and either element (the stepped beam's second member
    carries twice the first's strain, the area ratio); method C's kinematic ones are near them."""
    stepped = study_joint_strains(lambda m, n: stepped_beam(m, 0.004, n), "transformation", "frame", 0.6)
    assert stepped[0, 0] == pytest.approx(stepped[1, 0], rel=1e-12)
    assert stepped[1, 1] / stepped[0, 1] == pytest.approx(2.0, rel=1e-3)
    cable = study_joint_strains(lambda m, n: stepped_beam(m, 0.004, n), "constraint", "cable", 0.6)
    np.testing.assert_allclose(stepped[:, 1], cable[:, 1], rtol=1e-3)
    folded_t = study_joint_strains(folded_beam, "transformation", "frame", 0.1)
    folded_c = study_joint_strains(folded_beam, "constraint", "frame", 0.1)
    cable = study_joint_strains(folded_beam, "constraint", "cable", 0.1)
    assert abs(folded_t[0, 0]) < 0.2 * folded_t[0, 1] and abs(folded_t[1, 0]) < 0.05 * folded_t[1, 1]
    np.testing.assert_allclose(folded_c[:, 0], folded_c[:, 1], rtol=0.06)  # measured 1.6 and 4.7 %
    np.testing.assert_allclose(folded_t[:, 1], cable[:, 1], rtol=0.01)
    np.testing.assert_allclose(folded_c[:, 1], cable[:, 1], rtol=0.01)


# ---------------------------------------------------------------- moments on frame nodes


def cantilever_under_a_moment(elements, moment, width=0.02, height=0.01):
    s = ancf.Structure(dimension=3)
    s.add_member("a", (0, 0, 0), (1, 0, 0), width=width, height=height, elements=elements, kind="frame", **STEEL_ED)
    s.add_support((0, 0, 0), "clamped")
    s.add_moment((1, 0, 0), moment)
    return s


@pytest.mark.parametrize("elements", [4, 16])
def test_a_tip_moment_through_the_api_twists_and_bends_a_frame_cantilever_as_beam_theory(elements):
    """A moment on the tip node's section frame (loads/gradient_moments.py): 1 N m about the axis
    twists the tip by L/GJ, about z and y turns its axis by L/EI_z and L/EI_y (a uniform moment:
    exact for the element but for the geometric nonlinearity of these small turns, 1e-6)."""
    for moment, stiffness, turn in (
        ((1.0, 0.0, 0.0), "GJ", lambda g: g[8]),  # r_y's z component: the twist
        ((0.0, 0.0, 1.0), "EI", lambda g: g[4]),  # r_x's y component
        ((0.0, 1.0, 0.0), "EI_y", lambda g: -g[5]),  # r_x's z component, negative about +y
    ):
        s = cantilever_under_a_moment(elements, moment)
        system = ancf.System(s)
        q = ancf.solve_static(system, load_steps=1, newton=ancf.Newton(rtol=1e-12, xtol=1e-14)).q
        tip = ancf.member_nodes(system, q, "a")[-1]
        assert turn(tip) * getattr(s.members[0], stiffness) == pytest.approx(1.0, abs=5e-6)


def test_a_tip_moment_of_2_pi_ei_over_l_rolls_a_frame_cantilever_into_a_circle_through_the_api():
    """The roll-up: the tip comes back to the clamp as the mesh is refined, at second order
    (measured 2.8e-2 of L with 16 elements, 7.8e-3 with 32)."""
    gaps = []
    for elements in (16, 32):
        s = cantilever_under_a_moment(elements, (0.0, 0.0, 1.0))
        s.moments[0] = replace(s.moments[0], moment=(0.0, 0.0, 2 * math.pi * s.members[0].EI))
        system = ancf.System(s)
        q = ancf.solve_static(system, load_steps=20).q
        gaps.append(np.linalg.norm(ancf.point_position(system, q, (1.0, 0.0, 0.0))))
    assert gaps[0] < 0.03 and gaps[1] < 0.01 and gaps[0] > 3 * gaps[1], gaps


def test_a_frames_section_moments_are_the_torque_and_both_bending_moments_in_its_axes():
    """Under a tip moment (uniform along the member), post.member_values and the joint sides give the
    torque and both bending moments (GJ, EI_y, EI_z times the section's rotation rates) in the
    section's axes: the applied moment's components, all along the member."""
    for moment in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
        system = ancf.System(cantilever_under_a_moment(8, moment))
        q = ancf.solve_static(system, load_steps=1, newton=ancf.Newton(rtol=1e-12, xtol=1e-14)).q
        values = ancf.member_values(system, q, "a", np.linspace(0.05, 0.95, 7))
        np.testing.assert_allclose(values.moment, np.broadcast_to(moment, values.moment.shape), atol=1e-6)  # 6e-8


def test_section_y_turns_a_frames_section_so_its_stiff_and_weak_axes_swap():
    """A section 20 mm wide and 10 mm high along x: by default its y axis (along the height) is
    global y, so a tip force in y bends it about z with EI = w h^3 / 12, the weak way; with
    section_y along z the same bending needs a force in z."""

    def tip(force, section_y=None):
        s = ancf.Structure(dimension=3)
        kw = dict(width=0.02, height=0.01, elements=4, kind="frame", section_y=section_y, **STEEL_ED)
        s.add_member("a", (0, 0, 0), (1, 0, 0), **kw)
        s.add_support((0, 0, 0), "clamped")
        s.add_point_load((1, 0, 0), force)
        system = ancf.System(s)
        q = ancf.solve_static(system, load_steps=1, newton=ancf.Newton(rtol=1e-12, xtol=1e-14)).q
        return ancf.point_position(system, q, (1, 0, 0)) - np.array([1.0, 0, 0])

    by_default, turned = tip((0, 1.0, 0)), tip((0, 0, 1.0), section_y=(0.7, 0, 2.0))  # its x part is dropped
    assert turned[2] == pytest.approx(by_default[1], rel=1e-9)
    assert tip((0, 0, 1.0))[2] == pytest.approx(by_default[1] / 4, rel=1e-3)  # the stiff way: h^3 -> h w^2, 4 x
    with pytest.raises(ancf.ModelError, match=r"member 'a': .*lies along the member"):
        ancf.Structure(dimension=3).add_member("a", (0, 0, 0), (1, 0, 0), width=0.02, height=0.01,
                                              kind="frame", section_y=(2, 0, 0), **STEEL_ED)  # fmt: skip
    with pytest.raises(ancf.ModelError, match=r"section_y orients a frame's section; a beam has no section"):
        ancf.Structure(dimension=3).add_member("a", (0, 0, 0), (1, 0, 0), width=0.02, height=0.01,
                                              section_y=(0, 0, 1), **STEEL_ED)  # fmt: skip


FRAME_FILE = """
[model]
name = "a frame member with its section turned"
dimension = 3
[[materials]]
name = "steel"
E = 2.0e11
density = 7800.0
[[sections]]
name = "flat"
width = 0.02
height = 0.01
[[members]]
name = "a"
kind = "{kind}"
start = [0.0, 0.0, 0.0]
end = [1.0, 0.0, 0.0]
section = "flat"
material = "steel"
elements = 2
section_y = [0.0, 0.0, 1.0]
[[supports]]
point = [0.0, 0.0, 0.0]
kind = "clamped"
"""


def test_a_model_file_turns_a_frames_section_by_section_y_and_refuses_it_for_a_cable(tmp_path):
    path = tmp_path / "frame.toml"
    path.write_text(FRAME_FILE.format(kind="frame"))
    frame = read_model(path).system.mesh.member_frame[0]
    np.testing.assert_allclose(frame, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)  # y = z, z = x cross y
    path.write_text(FRAME_FILE.format(kind="beam"))
    with pytest.raises(ancf.ModelError, match=r"members\[0\]: .*section_y orients a frame's section"):
        read_model(path)


def test_a_clamped_drive_of_a_frame_node_is_refused_rather_than_leaving_its_twist_free():
    s = l_of_frames("constraint", 2)
    s.supports.clear()
    s.add_drive((0, 0, 0), "clamped", angle=ancf.TimeFunction.spin_up(1.0, 1.0), axis=(0, 0, 1))
    with pytest.raises(ancf.ModelError, match=r"a clamped drive of a frame's node is not offered yet"):
        ancf.System(s)


SPACE_FRAME = [("left", (0, 0, 0), (0, 0, 1)), ("right", (1.2, 0, 0), (1.2, 0, 1)),
               ("beam", (0, 0, 1), (1.2, 0, 1)), ("arm", (1.2, 0, 1), (1.2, 0.8, 1))]  # fmt: skip
ARM_TIP, SPACE_LOAD = (1.2, 0.8, 1.0), (0.3, -0.5, -1.0)


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_a_space_frame_meets_linear_space_frame_theory(method):
    """A portal clamped at both feet with an arm off one corner, out of the portal's plane, flat
    20 x 10 mm sections (two bending stiffnesses, the section's orientation mattering), a load with
    all three components at the arm's tip: the displacements of the tip and of both corners against
    the 12-dof Euler-Bernoulli frame elements of linear theory (tests/space_frame_theory.py, with the
    members' section axes from the mesh), at second order in the elements (measured 1.06e-3 of the
    tip's displacement with 8 elements per member, 8.8e-5 with 32)."""
    errors = []
    for n in (8, 32):
        s = ancf.Structure(dimension=3, joint_method=method)
        for name, a, b in SPACE_FRAME:
            s.add_member(name, a, b, width=0.02, height=0.01, elements=n, kind="frame", **STEEL_ED)
        theory = SpaceFrame()
        system = ancf.System(s)  # for the members' section axes only
        for i, m in enumerate(s.members):
            theory.add_member(m.start, m.end, system.mesh.member_frame[i].T, m.EA, m.GJ, m.EI_y, m.EI)
        for foot in ((0, 0, 0), (1.2, 0, 0)):
            s.add_support(foot, "clamped")
            theory.support(foot, "clamped")
        s.add_point_load(ARM_TIP, SPACE_LOAD)
        theory.load(ARM_TIP, SPACE_LOAD)
        expected = theory.displacements()
        points = (ARM_TIP, (0.0, 0.0, 1.0), (1.2, 0.0, 1.0))
        got = [linear_tip(s, p) for p in points]
        scale = np.linalg.norm(expected[theory.point(ARM_TIP)])
        errors.append(max(np.linalg.norm(g - expected[theory.point(p)]) for g, p in zip(got, points)) / scale)
    assert errors[1] < 1.5e-4 and errors[0] > 8 * errors[1], errors


def test_a_frame_meets_a_bar_rigidly_or_a_cable_by_a_hinge_and_a_rigid_joint_of_the_two_is_refused():
    """Frames share positions with bars (a bar has no orientation) and with cables at a hinge, where
    the cable then swings freely (found as a free motion); a rigid joint between a frame's gradients
    and a cable's slope is not offered and says so."""

    def l_shape(method, other):
        s = ancf.Structure(dimension=3, joint_method=method)
        s.add_member("f", (0, 0, 0), (1, 0, 0), width=0.02, height=0.02, elements=2, kind="frame", **STEEL_ED)
        s.add_member("c", (1, 0, 0), (1, 1, 0), width=0.02, height=0.02, elements=1, kind=other, **STEEL_ED)
        s.add_support((0, 0, 0), "clamped")
        return s

    truss = l_shape("constraint", "bar")
    truss.add_support((1, 1, 0), "pinned")
    truss.add_point_load((1, 0, 0), (0, 0, -1.0))
    system = ancf.System(truss)
    q = ancf.solve_static(system, newton=ancf.Newton(rtol=1e-12, xtol=1e-14)).q
    # the bar along y holds nothing in z: the frame's tip deflects as a cantilever's, P L^3 / (3 EI_y),
    # by 1/(12 n^2) more with n = 2 elements (the element's convergence)
    deflection = ancf.point_position(system, q, (1, 0, 0))[2]
    assert -deflection * 3 * truss.members[0].EI_y == pytest.approx(1.0 + 1.0 / 48, rel=1e-3)
    swing = ancf.free_motion(ancf.System(l_shape("hinge", "beam")))
    assert swing is not None and swing.members == ("c",) and swing.hinges == ((1.0, 0.0, 0.0),)
    with pytest.raises(ancf.ModelError, match=r"a rigid joint between them is not offered yet: join them by a hinge"):
        ancf.System(l_shape("constraint", "beam"))
