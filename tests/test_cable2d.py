"""The element against independent truth: finite differences, rigid motion, arc bending."""

import numpy as np
import pytest

from ancf.elements import cable2d
from ancf.joints import rotation

L, EA, EI = 0.3, 2.0e4, 3.0


def rules(name):
    ig = cable2d.integration(name)
    return ig.axial.points, ig.axial.weights, ig.bending.points, ig.bending.weights


def force(e, name, with_tangent=True, EA=EA, EI=EI):
    return cable2d.element_force(e, L, EA, EI, cable2d.integration(name), with_tangent)


def energy(e, name, EA=EA, EI=EI):
    return cable2d.element_energy(e, L, EA, EI, cable2d.integration(name))


def straight(L=L):
    return np.array([0.0, 0.0, 1.0, 0.0, L, 0.0, 1.0, 0.0])


def large_deformation(seed):
    """A random, large, but not degenerate deformation of the straight element."""
    rng = np.random.default_rng(seed)
    return straight() + 0.25 * rng.standard_normal(8) * np.array([L, L, 1, 1, L, L, 1, 1])


@pytest.mark.parametrize("name", cable2d.INTEGRATIONS)
@pytest.mark.parametrize("seed", range(5))
def test_tangent_is_the_derivative_of_the_force(name, seed):
    e = large_deformation(seed)
    f, k = force(e, name)
    k_fd = np.empty((8, 8))
    for i in range(8):
        h = 1e-6 * max(1.0, abs(e[i]))
        ep, em = e.copy(), e.copy()
        ep[i] += h
        em[i] -= h
        k_fd[:, i] = (force(ep, name, False)[0] - force(em, name, False)[0]) / (2 * h)
    assert np.abs(k - k_fd).max() < 1e-6 * np.abs(k).max()
    assert np.abs(k - k.T).max() < 1e-12 * np.abs(k).max()


@pytest.mark.parametrize("name", cable2d.INTEGRATIONS)
def test_a_batch_of_elements_gives_each_its_own_force_and_tangent(name):
    """elastic_forces on a full chunk of different elements (lengths, sections, deformations)
    equals the kernel run on each element alone."""
    rng = np.random.default_rng(3)
    nb = cable2d.CHUNK
    w, K = cable2d.batch_arrays()
    rows = w.reshape(cable2d.BATCH_ROWS, cable2d.CHUNK)
    lengths, EAs, EIs = rng.uniform(0.1, 2.0, nb), rng.uniform(1e3, 1e6, nb), rng.uniform(0.1, 10.0, nb)
    elements = np.stack(
        [large_deformation(100 + j) * np.array([s, s, 1, 1, s, s, 1, 1]) / L for j, s in enumerate(lengths)]
    )
    rows[cable2d.ROW_E : cable2d.ROW_E + 8] = elements.T
    rows[cable2d.ROW_L], rows[cable2d.ROW_EA], rows[cable2d.ROW_EI] = lengths, EAs, EIs
    cable2d.elastic_forces(nb, w, K, *rules(name), True)
    for j in (0, 1, 17, nb - 1):
        f, k = cable2d.element_force(elements[j], lengths[j], EAs[j], EIs[j], cable2d.integration(name))
        assert np.abs(rows[cable2d.ROW_F : cable2d.ROW_F + 8, j] - f).max() <= 1e-14 * np.abs(f).max()
        assert np.abs(K[:, j][cable2d.UPPER] - k).max() <= 1e-14 * np.abs(k).max()


def test_batched_inertia_and_kinetic_energy_match_the_mass_matrix():
    rng = np.random.default_rng(4)
    nb = 5
    w, _ = cable2d.batch_arrays()
    rows = w.reshape(cable2d.BATCH_ROWS, cable2d.CHUNK)
    lengths, rho_A = rng.uniform(0.1, 2.0, nb), rng.uniform(1.0, 10.0, nb)
    rates = rng.standard_normal((nb, 8))
    rows[cable2d.ROW_A : cable2d.ROW_A + 8, :nb] = rates.T
    rows[cable2d.ROW_L, :nb], rows[cable2d.ROW_RA, :nb] = lengths, rho_A
    rows[cable2d.ROW_F : cable2d.ROW_F + 8] = 0.0
    cable2d.inertia_forces(nb, w)
    kinetic, _ = cable2d.element_energies(nb, w, *rules("lobatto"))
    M = [cable2d.mass_matrix(lengths[j], rho_A[j]) for j in range(nb)]
    expected = np.stack([M[j] @ rates[j] for j in range(nb)])
    assert np.abs(rows[cable2d.ROW_F : cable2d.ROW_F + 8, :nb].T - expected).max() <= 1e-13 * np.abs(expected).max()
    assert kinetic == pytest.approx(sum(0.5 * rates[j] @ M[j] @ rates[j] for j in range(nb)), rel=1e-13)


@pytest.mark.parametrize("name", cable2d.INTEGRATIONS)
def test_force_is_the_derivative_of_the_energy(name):
    e = large_deformation(7)
    f, _ = force(e, name)
    f_fd = np.empty(8)
    for i in range(8):
        h = 1e-6
        ep, em = e.copy(), e.copy()
        ep[i] += h
        em[i] -= h
        f_fd[i] = (energy(ep, name) - energy(em, name)) / (2 * h)
    assert np.abs(f - f_fd).max() < 1e-7 * np.abs(f).max()


@pytest.mark.parametrize("name", cable2d.INTEGRATIONS)
@pytest.mark.parametrize("angle", [0.3, 1.7, -2.9, np.pi])
def test_rigid_motion_gives_no_strain_and_no_force(name, angle):
    A = rotation(angle)
    shift = np.array([3.1, -7.2])
    e0 = straight().reshape(4, 2)
    e = np.concatenate([A @ e0[0] + shift, A @ e0[1], A @ e0[2] + shift, A @ e0[3]])
    f, _ = force(e, name)
    # relative to the force of a unit deformation: every coordinate moved by one unit of its own scale
    f_unit, _ = force(straight() + np.array([0, 0, 0.5, 0.5, 0.2, 0.1, -0.5, 0.5]), name)
    assert np.abs(f).max() < 1e-10 * np.abs(f_unit).max()
    out = np.empty(3)
    for xi in np.linspace(0, 1, 7):
        cable2d.strain_curvature(e, L, xi, out)
        assert abs(out[0]) < 1e-14 and abs(out[1]) < 1e-12 and abs(out[2] - 1) < 1e-14


def circular_arc(radius, angle):
    """Element coordinates of a circular arc of the given radius and opening angle, slopes of unit length."""
    return np.array(
        [
            0.0,
            0.0,
            1.0,
            0.0,
            radius * np.sin(angle),
            radius * (1 - np.cos(angle)),
            np.cos(angle),
            np.sin(angle),
        ]
    )


@pytest.mark.parametrize("name", cable2d.INTEGRATIONS)
@pytest.mark.parametrize("stretch", [0.5, 0.9, 1.1, 2.0])
def test_bending_energy_does_not_depend_on_stretch(name, stretch):
    e = circular_arc(radius=L / 0.4, angle=0.4)
    U = energy(e, name, EA=0.0)
    U_stretched = energy(stretch * e, name, EA=0.0)  # r' and r'' scale alike: same rotation rate
    assert U > 0
    assert abs(U_stretched - U) < 1e-12 * U


def test_bending_of_an_arc_is_its_curvature_squared():
    radius, angle = 2.0, 0.15
    e = circular_arc(radius, angle)
    arc_length = radius * angle  # the element's undeformed length is the arc length
    U = cable2d.element_energy(e, arc_length, 0.0, EI, cable2d.integration("gauss"))
    exact = 0.5 * EI * arc_length / radius**2
    assert abs(U - exact) < 1e-4 * exact  # the cubic only approximates the arc


def test_mass_matrix_moves_total_mass_rigidly():
    rho_A = 5.0
    M = cable2d.mass_matrix(L, rho_A)
    translation = straight() * 0 + np.array([1, 0, 0, 0, 1, 0, 0, 0])
    assert abs(translation @ M @ translation - rho_A * L) < 1e-13
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_load_vector_sums_to_total_force():
    w = np.array([0.0, -9.81])
    f = cable2d.load_vector(L, w)
    assert np.allclose(f[[0, 1]] + f[[4, 5]], w * L, rtol=1e-14)
    assert np.allclose(f[[2, 3]], -f[[6, 7]], rtol=1e-14)  # moment of a uniform load: w L^2 / 12


def test_unknown_integration_is_refused():
    with pytest.raises(ValueError, match="unknown integration"):
        cable2d.integration("simpson")
