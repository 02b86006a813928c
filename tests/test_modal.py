"""Linear modes against independent truth: Euler-Bernoulli beams and beam-columns, the bound that method T's
frequencies put on method C's, the constraints, mass orthonormality, and the dense against the sparse solver."""

import dataclasses

import numpy as np
import pytest
from scipy.optimize import brentq

import ancf
from ancf import constraints
from ancf.linearization import tangent_and_constraints
from ancf.solvers.modal import null_space_basis
from ancf.studies.benchmarks import grid_frame

LENGTH, WIDTH, HEIGHT, E, RHO = 1.0, 0.01, 0.01, 2.0e11, 7800.0
FRAME = dict(width=0.02, height=0.02, E=2.0e11, density=7800.0)


def euler_bernoulli_beta_L(count):
    """Roots of cos(x) cosh(x) = -1, the clamped-free beam's frequency equation."""
    f = lambda x: np.cos(x) * np.cosh(x) + 1.0  # noqa: E731
    return np.array(
        [brentq(f, (n - 0.5) * np.pi - 0.5, (n - 0.5) * np.pi + 0.5, xtol=1e-15) for n in range(1, count + 1)]
    )


def cantilever(elements, tip_load=(0.0, 0.0)):
    """A steel beam along x, clamped at x = 0, with a load at its tip: the system and the member."""
    s = ancf.Structure()
    member = s.add_member("beam", (0, 0), (LENGTH, 0), elements=elements, width=WIDTH, height=HEIGHT, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.add_point_load((LENGTH, 0), tip_load)
    return ancf.System(s), member


def bending_frequencies(n_elements, count=4):
    system, member = cantilever(n_elements)
    modes = ancf.linear_modes(system, count + 4)
    full = np.array([ancf.member_nodes(system, phi, "beam", rates=True) for phi in modes.shapes.T])  # (modes, nodes, 4)
    transverse = np.abs(full[:, :, 1]).max(axis=1) > np.abs(full[:, :, 0]).max(axis=1)
    omega = modes.omega[transverse][:count]
    scale = np.sqrt(member.EI / (member.rho_A * LENGTH**4))
    return omega, scale


def test_reference_roots():
    assert np.allclose(euler_bernoulli_beta_L(4), [1.875104, 4.694091, 7.854757, 10.995541], atol=1e-6)


def test_bending_frequencies_converge_to_euler_bernoulli():
    exact_beta = euler_bernoulli_beta_L(4)
    errors = []
    for n in (4, 8, 16, 32):
        omega, scale = bending_frequencies(n)
        errors.append(np.abs(omega / (exact_beta**2 * scale) - 1.0))
    errors = np.array(errors)
    assert errors[-1].max() < 1e-4, errors[-1]
    # fitted rate per mode on 8, 16, 32 elements: Hermite cubics give h^4 (mode 1 is at the
    # round-off floor of about 1e-7 there, and 4 elements are pre-asymptotic for mode 4)
    h = 1.0 / np.array([8, 16, 32])
    for mode in range(1, 4):
        rate = np.polyfit(np.log(h), np.log(errors[1:, mode]), 1)[0]
        assert 3.7 < rate < 4.3, (mode, rate)


def l_frame(method, elements, tip_load=None):
    """A steel L: a column of 0.8 m clamped at its base, a beam of 0.6 m at its top, a rigid corner."""
    s = ancf.Structure(joint_method=method)
    s.add_member("column", (0, 0), (0, 0.8), elements=elements, **FRAME)
    s.add_member("beam", (0, 0.8), (0.6, 0.8), elements=elements, **FRAME)
    s.add_support((0, 0), "clamped")
    if tip_load is not None:
        s.add_point_load((0.6, 0.8), tip_load)
    return ancf.System(s)


MESHES = (2, 4, 8, 16)


@pytest.fixture(scope="module")
def l_frame_omega():
    """The four lowest omega of the L-frame by each method on every mesh: {method: (meshes, 4)}."""
    return {
        method: np.array([ancf.linear_modes(l_frame(method, n), 4).omega for n in MESHES])
        for method in ("constraint", "transformation")
    }


def test_method_t_bounds_method_c_from_above_by_a_gap_of_first_order(l_frame_omega):
    # Method T's motions are method C's with equal slope lengths at the joint (same elements, same
    # energies), so by the min-max principle every omega_T >= omega_C. The gap is the axial strain that
    # T forces to be equal at the joint node, an O(h) part of the axial energy: it halves with the mesh.
    gap = l_frame_omega["transformation"] / l_frame_omega["constraint"] - 1.0
    # round-off: dense and sparse omega differ by up to 4e-8 (mode 1) at 16 elements, 16 times more
    # per halving of h (the spread of K's eigenvalues); the smallest gap there is 1.4e-7
    assert np.all(gap > 0.0), gap
    assert gap[-1].max() < 2e-5, gap[-1]  # measured 2.4e-7, 1.4e-7, 4.9e-6, 9.8e-6 at 16 elements
    h = 1.0 / np.array(MESHES[:3])  # the rate where round-off is negligible
    for mode in range(4):
        rate = np.polyfit(np.log(h), np.log(gap[:3, mode]), 1)[0]
        assert 0.9 < rate < 1.1, (mode, rate)


def test_each_method_converges_with_the_mesh(l_frame_omega):
    for method, omega in l_frame_omega.items():
        change = np.abs(np.diff(omega, axis=0)) / omega[1:]  # from each mesh to the next
        assert change[-1].max() < 1e-4, (method, change)
        # method C converges at h^4, a factor 16 per halving (measured 9.5 to 28 on these meshes);
        # method T adds the gap of the test above, first order, so that its factor tends to 2 (measured
        # 2.3 to 15)
        factor = 8.0 if method == "constraint" else 2.0
        assert np.all(change[1:] < change[:-1] / factor), (method, change)


def constraint_jacobian_product(system, q, phi):
    """C_q phi by a central difference of C, which is exact here: the slope-angle constraint is
    bilinear in the slopes, so C(q + e phi) - C(q - e phi) = 2 e C_q phi."""
    e = 1e-3 / np.abs(phi).max()
    c = system.constraints
    return (constraints.values(c, q + e * phi) - constraints.values(c, q - e * phi)) / (2.0 * e)


@pytest.mark.parametrize("bays, dense", [(2, True), (3, False)], ids=["dense", "sparse"])
def test_method_c_modes_satisfy_the_constraints_and_are_mass_orthonormal(bays, dense):
    system = ancf.System(grid_frame(bays, "constraint", 4))
    modes = ancf.linear_modes(system, 10, dense=dense)
    phi = modes.shapes
    assert phi.shape == (system.n, 10)
    for k in range(10):
        assert np.abs(constraint_jacobian_product(system, system.q0, phi[:, k])).max() < 1e-12 * np.abs(phi[:, k]).max()
    M = system.csr(system.mass_data)[: system.n, : system.n]
    assert np.abs(phi.T @ (M @ phi) - np.eye(10)).max() < 1e-10
    assert np.all(np.diff(modes.omega) > 0.0)


def test_null_space_basis_of_joints_of_four_members():
    # grid_frame(2)'s middle joint joins four members: three constraints share the first member's slope
    system = ancf.System(grid_frame(2, "constraint", 4))
    _, C = tangent_and_constraints(system, system.q0, np.zeros(system.m))
    Z = null_space_basis(C)
    assert Z.shape == (system.n, system.n - system.m)
    assert abs(C @ Z).max() < 1e-14
    assert np.linalg.matrix_rank(Z.toarray()) == system.n - system.m
    assert Z.nnz <= system.n + 8 * system.m  # local: each eliminated coordinate from its joint's slopes


@pytest.mark.parametrize("method", ["constraint", "transformation"])
def test_sparse_and_dense_give_the_same_frequencies(method):
    system = ancf.System(grid_frame(3, method, 4))
    dense = ancf.linear_modes(system, 10, dense=True)
    sparse = ancf.linear_modes(system, 10, dense=False)
    assert np.allclose(sparse.omega, dense.omega, rtol=1e-8, atol=0.0), sparse.omega / dense.omega - 1.0


def beam_column_omega_1(p):
    """Lowest Omega = omega L^2 sqrt(rho A / EI) of the clamped-free Euler-Bernoulli column under a
    dead axial compression p = P L^2 / EI: EI w'''' + P w'' + rho A w.. = 0, w = w' = 0 at the clamp,
    w'' = 0 and w''' + p w' = 0 (no transverse force) at the free end. With s^4 + p s^2 = Omega^2,
    w = C1 cosh(b x) + C2 sinh(b x) + C3 cos(a x) + C4 sin(a x); the clamp gives C3 = -C1, C4 = -b C2 / a,
    and the free end's two conditions a zero determinant."""

    def determinant(omega):
        root = np.sqrt(p * p + 4.0 * omega * omega)
        a, b = np.sqrt((root + p) / 2.0), np.sqrt((root - p) / 2.0)
        ch, sh, c, s = np.cosh(b), np.sinh(b), np.cos(a), np.sin(a)
        return (b * b * ch + a * a * c) * (a * a * ch + b * b * c) - (b * b * sh + a * b * s) * (a * a * sh - a * b * s)

    return brentq(determinant, 1e-9, 3.6, xtol=1e-14)


def test_beam_column_reference():
    assert np.isclose(beam_column_omega_1(0.0), euler_bernoulli_beta_L(1)[0] ** 2, rtol=1e-12)
    assert beam_column_omega_1(np.pi**2 / 4.0 * (1.0 - 1e-6)) < 1e-2  # the Euler load: omega -> 0


def compressed_column_omega_squared(elements, P):
    """omega^2 of the lowest mode of a clamped-free column (along x) about its equilibrium under the
    tip load -P (compression), and the member."""
    system, member = cantilever(elements, (-P, 0.0))
    modes = ancf.linear_modes(system, 1, about=ancf.solve_static(system, load_steps=1))
    return modes.omega_squared[0], member


def test_compression_lowers_the_bending_frequency_as_beam_column_theory_says():
    omega2_0, member = compressed_column_omega_squared(16, 0.0)
    P_cr = np.pi**2 * member.EI / (4.0 * LENGTH**2)
    fractions = np.array([0.05, 0.25, 0.5, 0.75, 0.95])
    ratio = np.array([compressed_column_omega_squared(16, f * P_cr)[0] for f in fractions]) / omega2_0
    exact = np.array([beam_column_omega_1(f * np.pi**2 / 4.0) for f in fractions]) ** 2 / beam_column_omega_1(0.0) ** 2
    # the inextensible theory lacks the column's axial shortening, an O(P/EA) effect: measured
    # |ratio - exact| <= 1.1 P_cr/EA (2.2e-5) here, 10 times less with 10 times the area and the same I
    assert np.abs(ratio - exact).max() < 2.0 * P_cr / member.EA, ratio - exact
    assert np.all(np.diff(ratio) < 0.0) and 0.0 < ratio[-1] < 0.06
    # the approximate law omega^2(P) = omega^2(0) (1 - P/P_cr): exact within 0.0197 of it for the
    # clamped-free column (the frequency equation's largest deviation, near P = P_cr / 2)
    assert np.abs(ratio - (1.0 - fractions)).max() < 0.02
    # its slope at P = 0 is -0.928, not -1: a finite difference of ancf against one of the theory
    dp = 1e-3
    slope = (compressed_column_omega_squared(16, dp * P_cr)[0] / omega2_0 - 1.0) / dp
    slope_exact = (beam_column_omega_1(dp * np.pi**2 / 4.0) ** 2 / beam_column_omega_1(0.0) ** 2 - 1.0) / dp
    assert abs(slope - slope_exact) < 1e-3, (slope, slope_exact)


def test_the_multipliers_hessian_term_makes_method_c_agree_with_method_t_about_an_equilibrium():
    # A 10 kN horizontal tip load bends the L: the corner carries a moment, lam != 0. Methods C and T
    # discretize the same rigid corner; about their equilibria they should agree as closely as unloaded
    # (a gap of first order in h). With K(q) alone, without lam C_qq, the corner's moment couples its
    # rotation with the jump of the slope lengths there, which the end elements resist with an axial
    # stiffness of order EA h: method C is off by far more, and by twice as much on every finer mesh.
    with_term, without_term = [], []
    for n in (4, 8, 16):
        system_c, system_t = (l_frame(method, n, (1e4, 0.0)) for method in ("constraint", "transformation"))
        equilibrium_c = ancf.solve_static(system_c)
        assert np.abs(equilibrium_c.lam).min() > 1e3  # N m: about the corner's moment
        omega_t = ancf.linear_modes(system_t, 4, about=ancf.solve_static(system_t)).omega
        omega_c = ancf.linear_modes(system_c, 4, about=equilibrium_c).omega
        no_hessian = dataclasses.replace(equilibrium_c, lam=np.zeros_like(equilibrium_c.lam))
        omega_c_without = ancf.linear_modes(system_c, 4, about=no_hessian).omega
        with_term.append(np.abs(omega_c / omega_t - 1.0))
        without_term.append(np.abs(omega_c_without / omega_t - 1.0))
    with_term, without_term = np.array(with_term), np.array(without_term)
    # measured with the term: 1.6e-7 .. 2.8e-5 on 4 elements, halving per refinement; without: mode 1
    # off by 1.3e-4, 2.5e-4, 4.8e-4
    assert np.all(with_term[1:] < 0.6 * with_term[:-1]), with_term
    assert with_term[-1].max() < 1e-5, with_term
    assert np.all(without_term[:, 0] > 1e-4) and np.all(np.diff(without_term[:, 0]) > 0.0), without_term
    assert np.all(without_term[:, 0] > 100.0 * with_term[:, 0])
