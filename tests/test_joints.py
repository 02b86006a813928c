"""Joint layer: the constraint functions' derivatives, the coordinate map, and mixed joint methods."""

import numpy as np
import pytest
from frame_theory import displacement

import ancf
from ancf.quadrature import gauss, lobatto3
from ancf.system import constraint_rows

STEEL = dict(E=2.0e11, density=7800.0)


def three_way_joint(method):
    """Three members meeting at B at different angles (two constraints under method C)."""
    s = ancf.Structure(joint_method=method)
    s.add_member("AB", (0, 0), (0.9, 0), elements=3, width=0.03, height=0.008, **STEEL)
    s.add_member("BC", (0.9, 0), (0.9, 0.9), elements=3, width=0.03, height=0.002, **STEEL)
    s.add_member("BD", (1.5, -0.4), (0.9, 0), elements=2, width=0.03, height=0.004, **STEEL)
    s.add_support((0, 0), "pinned")
    return ancf.System(s)


def constraint_terms(system, x, scale):
    """The constraints' residual and matrix entries (CSR data of the system's pattern) at x = [q, lam]."""
    R, data = np.zeros(system.N), np.zeros(system.pattern.nnz)
    constraint_rows(system.equations(), x[: system.n], 0.0, x[system.n :], scale, R, data)
    return R, data


def nodes(system, q):
    """Coordinates (nodes, 4) of every mesh node of a structure of beams."""
    return np.stack([system.cmap.node_values(q, i) for i in range(system.mesh.n_nodes)])


def test_constraint_jacobian_and_hessian_are_the_derivatives():
    system = three_way_joint("constraint")
    assert system.m == 2
    rng = np.random.default_rng(0)
    x = np.concatenate([system.q0 + 0.05 * rng.standard_normal(system.n), rng.standard_normal(system.m)])
    scale = 3.7
    R, data = constraint_terms(system, x, scale)
    J = system.csr(data).toarray()
    J_fd = np.empty_like(J)
    h = 1e-7
    for i in range(system.N):
        e = np.zeros(system.N)
        e[i] = h
        J_fd[:, i] = (constraint_terms(system, x + e, scale)[0] - constraint_terms(system, x - e, scale)[0]) / (2 * h)
    assert np.abs(J - J_fd).max() < 1e-6 * np.abs(J).max()
    C = np.concatenate([kind.values(x[: system.n]) for kind in system.constraints])
    assert np.allclose(R[system.n :], scale * C, rtol=1e-12)


def test_constraints_hold_in_the_undeformed_state_and_under_rigid_rotation():
    system = three_way_joint("constraint")
    assert system.constraint_violation(system.q0) < 1e-15
    cmap = system.cmap
    # rotate every slope by the same angle: the relative angles, hence C, do not change
    c, s = np.cos(0.8), np.sin(0.8)
    q = system.q0.copy()
    for b in range(len(cmap.block_type)):
        if not cmap.block_type[b].is_position and np.all(cmap.dofs[b] >= 0) and np.allclose(cmap.T[b], np.eye(2)):
            r = cmap.values(system.q0, [b])[0]
            q[cmap.dofs[b]] = (c * r[0] - s * r[1], s * r[0] + c * r[1])
    assert np.count_nonzero(q != system.q0) > 20
    assert system.constraint_violation(q) < 1e-15


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_coordinate_map_reproduces_the_undeformed_mesh(method):
    system = three_way_joint(method)
    full = nodes(system, system.q0)
    assert np.allclose(full[:, :2], system.mesh.node_position, atol=1e-15)
    assert np.allclose(full[:, 2:], system.mesh.node_direction, atol=1e-15)
    # pinned A: its slope (2); 5 interior nodes and the free ends C, D (4 each); the joint B: its
    # position and one slope (method T) or one slope per member (method C)
    joint = 2 + (2 if method == "transformation" else 3 * 2)
    assert system.n == 2 + 4 * 5 + 4 * 2 + joint


def test_methods_mix_in_one_structure():
    """A column with a constraint joint at B and a transformation joint at C, against frame theory."""
    s = ancf.Structure(joint_method="transformation")
    kw = dict(width=0.01, height=0.02, **STEEL)
    s.add_member("AB", (0, 0), (0, 0.6), elements=3, **kw)
    s.add_member("BC", (0, 0.6), (0.5, 0.6), elements=3, **kw)
    s.add_member("CD", (0.5, 0.6), (0.5, 0.2), elements=3, **kw)
    s.add_joint((0, 0.6), "constraint")
    s.add_support((0, 0), "clamped")
    loads = [((0.5, 0.2), (2e-3, -3e-3))]
    s.add_point_load(*loads[0])
    system = ancf.System(s)
    assert [j.method for j in system.cmap.joints] == ["constraint", "transformation"]
    sol = ancf.solve_static(system, load_steps=1)
    u = ancf.point_position(system, sol.q, (0.5, 0.2)) - (0.5, 0.2)
    theory = [dict(start=m.start, end=m.end, EA=m.EA, EI=m.EI) for m in s.members]
    exact = np.array([displacement(theory, loads, (0.5, 0.2), d) for d in ((1, 0), (0, 1))])
    assert np.abs(u - exact).max() < 1e-4 * np.abs(exact).max()


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_gauss_rules_are_exact_to_their_degree(n):
    rule = gauss(n)
    for degree in range(rule.degree + 1):
        assert abs(rule.weights @ rule.points**degree - 1 / (degree + 1)) < 1e-14
    assert abs(rule.weights @ rule.points ** (rule.degree + 1) - 1 / (rule.degree + 2)) > 1e-6


def test_lobatto_rule_is_simpson():
    rule = lobatto3()
    assert np.array_equal(rule.points, [0.0, 0.5, 1.0])
    for degree in range(4):
        assert abs(rule.weights @ rule.points**degree - 1 / (degree + 1)) < 1e-15
    assert abs(rule.weights @ rule.points**4 - 1 / 5) > 1e-3
