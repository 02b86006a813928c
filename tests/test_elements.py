"""The element interface: every element type's kernels against independent truth.

Finite-difference tangents and forces, rigid motion, batches against single elements, the inertia
kernel against the mass matrix, loads that sum to the total force.
"""

import numpy as np
import pytest
from element_kernels import energies, forces, mass_matrix, properties, scales, straight

from ancf.elements import ELEMENT_TYPES
from ancf.geometry import rotation, rotation_about

L = 0.3
TYPES = {t.name: t for t in ELEMENT_TYPES.values()}
CASES = [(kind, integration) for kind, t in TYPES.items() for integration in (t.integrations or ("",))]


def deformed(t, seed, size=0.25):
    """A random, large, but not degenerate deformation of the straight element."""
    rng = np.random.default_rng(seed)
    return straight(t, L) + size * rng.standard_normal(t.coordinates) * scales(t, L)


@pytest.mark.parametrize("kind", TYPES)
def test_declaration_is_consistent(kind):
    t = TYPES[kind]
    assert t.coordinates == t.nodes * sum(b.size for b in t.blocks) == len(t.slot_block_start())
    assert t.packed == len(t.upper_pairs()) == t.coordinates * (t.coordinates + 1) // 2
    assert t.block_slice(t.nodes - 1, t.blocks[-1]).stop == t.coordinates
    assert t.batch_rows >= 3 * t.coordinates


@pytest.mark.parametrize("kind,integration", CASES)
@pytest.mark.parametrize("seed", range(4))
def test_tangent_is_the_derivative_of_the_force(kind, integration, seed):
    t = TYPES[kind]
    e = deformed(t, seed)
    f, k = forces(t, e, L, integration)
    k_fd = np.empty_like(k)
    for i in range(t.coordinates):
        h = 1e-6 * max(1.0, abs(e[i]))
        ep, em = e.copy(), e.copy()
        ep[i] += h
        em[i] -= h
        k_fd[:, i] = (
            forces(t, ep, L, integration, with_tangent=False)[0] - forces(t, em, L, integration, with_tangent=False)[0]
        ) / (2 * h)
    assert np.abs(k - k_fd).max() < 1e-6 * np.abs(k).max()
    assert np.abs(k - k.T).max() < 1e-12 * np.abs(k).max()


@pytest.mark.parametrize("kind,integration", CASES)
def test_force_is_the_derivative_of_the_energy(kind, integration):
    t = TYPES[kind]
    e = deformed(t, 7)
    f, _ = forces(t, e, L, integration, with_tangent=False)
    f_fd = np.empty(t.coordinates)
    for i in range(t.coordinates):
        h = 1e-6
        ep, em = e.copy(), e.copy()
        ep[i] += h
        em[i] -= h
        f_fd[i] = (energies(t, ep, L, integration)[1] - energies(t, em, L, integration)[1]) / (2 * h)
    assert np.abs(f - f_fd).max() < 1e-7 * np.abs(f).max()


@pytest.mark.parametrize("kind,integration", CASES)
def test_a_batch_of_elements_gives_each_its_own_force_and_tangent(kind, integration):
    """More than one chunk of different elements (lengths, sections, deformations) at once equals
    each element alone: the kernels read every element's own column and parameters."""
    t = TYPES[kind]
    rng = np.random.default_rng(3)
    count = 64 + 7
    lengths, EA, EI = rng.uniform(0.1, 2.0, count), rng.uniform(1e3, 1e6, count), rng.uniform(0.1, 10.0, count)
    e = np.stack([deformed(t, 100 + j) * scales(t, s) / scales(t, L) for j, s in enumerate(lengths)])
    F, K = forces(t, e, lengths, integration, EA=EA, EI=EI)
    for j in (0, 1, 17, 63, 64, count - 1):
        f, k = forces(t, e[j], lengths[j], integration, EA=EA[j], EI=EI[j])
        assert np.abs(F[j] - f).max() <= 1e-14 * np.abs(f).max()
        assert np.abs(K[j] - k).max() <= 1e-14 * np.abs(k).max()


@pytest.mark.parametrize("kind,integration", CASES)
@pytest.mark.parametrize("angle", [0.3, 1.7, -2.9, np.pi])
def test_rigid_motion_gives_no_strain_and_no_force(kind, integration, angle):
    t = TYPES[kind]
    turn = rotation(angle) if t.dimension == 2 else rotation_about((0.3, -1.0, 2.0), angle)
    direction = turn @ np.eye(t.dimension)[0]
    start = np.array([3.1, -7.2, 0.4][: t.dimension])
    e = straight(t, L, direction, start=start)
    f, _ = forces(t, e, L, integration, with_tangent=False)
    f_unit, _ = forces(t, deformed(t, 1, size=0.5), L, integration, with_tangent=False)  # a unit deformation
    assert np.abs(f).max() < 1e-10 * np.abs(f_unit).max()
    xi = np.linspace(0, 1, 7)
    v = t.section_values(np.repeat(e[None], 7, axis=0), np.full(7, L), xi)
    assert np.abs(v.strain).max() < 1e-14 and np.abs(v.curvature).max() < 1e-12
    assert np.allclose(v.tangent, direction, atol=1e-14)
    assert np.allclose(v.position, start + np.outer(xi * L, direction), atol=1e-14)


@pytest.mark.parametrize("kind,integration", CASES)
@pytest.mark.parametrize("lumped", [False, True])
def test_inertia_and_kinetic_energy_match_the_mass_matrix(kind, integration, lumped):
    t = TYPES[kind]
    if lumped and "lumped_mass" not in t.properties:
        pytest.skip("consistent mass only")
    rng = np.random.default_rng(4)
    rates = rng.standard_normal((5, t.coordinates))
    e = np.stack([straight(t, L)] * 5)
    M = mass_matrix(t, L, 5.0, integration, lumped_mass=float(lumped))
    F, _ = forces(
        t, e, L, integration, rates=rates, with_tangent=False, EA=0.0, EI=0.0, rho_A=5.0, lumped_mass=float(lumped)
    )
    assert np.abs(F - rates @ M).max() <= 1e-13 * np.abs(rates @ M).max()
    kinetic, _ = energies(t, e, L, integration, rates=rates, rho_A=5.0, lumped_mass=float(lumped))
    assert kinetic == pytest.approx(sum(0.5 * v @ M @ v for v in rates), rel=1e-13)
    assert np.all(np.linalg.eigvalsh(M) > 0) or lumped  # the lumped mass of a beam would not be
    translation = np.concatenate(
        [np.eye(b.size)[0] if b.is_position else np.zeros(b.size) for _ in range(t.nodes) for b in t.blocks]
    )
    assert translation @ M @ translation == pytest.approx(5.0 * L, rel=1e-13)


@pytest.mark.parametrize("kind", TYPES)
def test_load_vector_sums_to_the_total_force(kind):
    t = TYPES[kind]
    w = np.array([0.7, -9.81, 2.3][: t.dimension])
    f = t.load_vectors(t.parameters(np.array([L]), properties(1), (t.integrations or ("",))[0]), w[None])[0]
    positions = sum(f[t.block_slice(node, t.node_type.position)] for node in range(t.nodes))
    assert np.allclose(positions, w * L, rtol=1e-14)
