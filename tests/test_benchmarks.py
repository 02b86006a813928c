"""The reference study's two problems (docs/theory.md) run to the end, and their joint strains.

Every case checks its own physics: its energy stays within the integrator's second-order error of
its start, member BC obeys Newton's second law with the joint's force on it, the joint's forces
balance, and the tip at the report instant is where the converged reference puts it, within an
error bound that depends on the mesh and the step."""

import functools

import numpy as np
import pytest

import ancf
from ancf.post import member_nodes
from ancf.studies.benchmarks import FOLDED, GRAVITY, STEPPED, folded_beam, stepped_beam

HEIGHTS = (0.004, 0.002, 0.001)
MESHES = (4, 8, 32)
METHODS = ("transformation", "constraint")
STEP = 0.01  # the study's step
TIP = {"stepped": (STEPPED["L1"] + STEPPED["L2"], 0.0), "folded": (FOLDED["L1"], -FOLDED["L2"])}  # C, undeformed
B = {"stepped": (STEPPED["L1"], 0.0), "folded": (FOLDED["L1"], 0.0)}
# Newton ends a solve with every node's force residual below its rtol = 1e-8 of the force scale (the
# weights and |M a|, of the order of the joint's force), or on its increment test (then the residual is
# about as small): a sum over up to 33 nodes (member BC of 32 elements) of such residuals stays below
# 33 rtol, 3.3e-7 of that force. Measured: 3.2e-9 and below.
FORCE_BALANCE = 1e-6


def structure(problem, method, par, elements):
    """par: H2 of the stepped beam; the folded beam is the study's -90 degree fold."""
    if problem == "stepped":
        return stepped_beam(method, par, elements)
    return folded_beam(method, elements)


def t_report(problem):
    return (STEPPED if problem == "stepped" else FOLDED)["t_report"]


@functools.cache
def stepped_run(method, H2, elements, integration="lobatto"):
    system = ancf.System(stepped_beam(method, H2, elements), integration)
    tr = ancf.solve_dynamic(system, STEPPED["t_end"], STEP)  # every step recorded (the same steps as without)
    i = tr.index(STEPPED["t_report"])
    left, right = ancf.joint_sides(system, tr.q[i], tr.a[i])
    assert (left.member, right.member) == ("AB", "BC")
    return tr, left, right


@functools.cache
def folded_run(method, elements, step, angle=-90.0):
    system = ancf.System(folded_beam(method, elements, angle))
    outputs = None if step == STEP else [FOLDED["t_report"], FOLDED["t_end"]]  # every step of the study's runs
    tr = ancf.solve_dynamic(system, FOLDED["t_end"], step, output_times=outputs)
    i = tr.index(FOLDED["t_report"])
    left, right = ancf.joint_sides(system, tr.q[i], tr.a[i])
    return tr, left, right


def tip_at_report(problem, method, par, elements, step):
    """The tip C at the report instant, and the state there."""
    system = ancf.System(structure(problem, method, par, elements))
    tr = ancf.solve_dynamic(system, t_report(problem), step, output_times=[t_report(problem)])
    assert tr.completed
    return ancf.point_position(system, tr.q[-1], TIP[problem]), system, tr.q[-1]


@functools.cache
def mesh_reference(problem, par):
    """The tip at the study's step on a mesh twice the finest case's (method C, 64 elements per member,
    as the study's mesh check), and the deformation there: how far the tip is from where the undeformed
    structure, turned about A with the chord AB, would put it."""
    tip, system, q = tip_at_report(problem, "constraint", par, 64, STEP)
    A, Bq = (ancf.point_position(system, q, xy) for xy in ((0.0, 0.0), B[problem]))
    u, u0 = Bq - A, np.array(B[problem])
    c, s = (u @ u0, u0[0] * u[1] - u0[1] * u[0]) / (np.linalg.norm(u) * np.linalg.norm(u0))
    rigid = A + np.array([[c, -s], [s, c]]) @ np.array(TIP[problem])
    return tip, float(np.linalg.norm(tip - rigid))


@functools.cache
def converged_tip(problem, par):
    """The tip at the report instant converged in the step, as the study converges its references
    (paper2019.converge_reference): method C, Lobatto, the study's reference mesh (32 elements per
    member), the step halved from 0.01 s until two successive halvings move the tip by less than 1e-4
    of its displacement from the start (both well below the cases' tolerances)."""
    tips = [tip_at_report(problem, "constraint", par, 32, STEP)[0]]
    for k in range(1, 9):
        tips.append(tip_at_report(problem, "constraint", par, 32, STEP / 2**k)[0])
        moved = 1e-4 * np.linalg.norm(tips[-1] - TIP[problem])
        if k >= 2 and max(np.linalg.norm(tips[-1] - tips[-2]), np.linalg.norm(tips[-2] - tips[-3])) < moved:
            return tips[-1]
    raise AssertionError(f"the tip of {problem} {par} does not converge in the step: {tips}")


def rotation_rate(tr, until):
    """The fastest rotation of a cross-section up to `until`: max |r' x dr'/dt| / |r'|^2 over the nodes."""
    k = tr.t <= until * (1 + 1e-12)
    rate = 0.0
    for member in tr.system.structure.members:
        slope = member_nodes(tr.system, tr.q[k], member.name)[..., 2:]
        turn = member_nodes(tr.system, tr.v[k], member.name, rates=True)[..., 2:]
        cross = slope[..., 0] * turn[..., 1] - slope[..., 1] * turn[..., 0]
        rate = max(rate, float(np.max(np.abs(cross) / np.einsum("...i,...i", slope, slope))))
    return rate


def momentum_rate(system, a, name):
    """d/dt of a member's momentum: the integral of rhoA times the cubic Hermite acceleration field,
    l/2 (a0 + a1) + l^2/12 (a0' - a1') per element (exact)."""
    m = system.structure.member(name)
    nodes = member_nodes(system, a, name, rates=True)
    r, s, l = nodes[:, :2], nodes[:, 2:], m.length / m.elements
    return m.rho_A * (l / 2 * (r[:-1] + r[1:]).sum(0) + l * l / 12 * (s[:-1] - s[1:]).sum(0))


def check_physics(problem, par, elements, tr, left, right):
    """What every benchmark case asserts about its own run (tr: every step recorded)."""
    system, h, t_rep = tr.system, STEP, t_report(problem)
    assert tr.completed and np.all(np.isfinite(tr.q))
    # A is pinned: it stays at the origin
    assert np.all(np.array([ancf.point_position(system, q, (0.0, 0.0)) for q in tr.q]) == 0.0)
    # energy: generalized-alpha (rho_inf = 0.8) damps only what it does not resolve (its damping ratio
    # at omega h = 0.1 is 7e-7); T + U + V leaves its start by the scheme's second-order error, of
    # order (Omega h)^2 of the kinetic energy, Omega the fastest rotation of a cross-section in the run.
    # Measured: 0.05 to 0.34 of that bound; a quarter of it at h / 2.
    E = tr.total_energy - tr.total_energy[0]
    omega = rotation_rate(tr, tr.t[-1])
    assert np.abs(E).max() <= (omega * h) ** 2 * tr.kinetic.max(), (np.abs(E).max(), omega, tr.kinetic.max())
    # Newton's second law for member BC (its end C is free): the force the joint exerts on it is the
    # rate of its momentum less its weight
    i = tr.index(t_rep)
    bc = system.structure.member("BC")
    on_bc = momentum_rate(system, tr.a[i], "BC") - bc.rho_A * bc.length * np.array(GRAVITY)
    assert np.linalg.norm(np.array(right.force) - on_bc) <= FORCE_BALANCE * np.linalg.norm(on_bc)
    # the joint node's own balance: the two member ends' forces on it cancel
    assert np.linalg.norm(np.add(left.force, right.force)) <= FORCE_BALANCE * np.linalg.norm(left.force)
    # the tip at the report instant. The mesh: cubic elements, whose position error falls at least like
    # the square of the element length (measured: 3rd to 4th order), relative to the deformation they
    # represent (the tip's distance from the rigidly turned structure): tol = deformation / n^2, against
    # the tip at the same step on 64 elements (measured: at most 0.19 of tol). The step: a second-order
    # relative error of order (Omega h)^2 of the tip's displacement, Omega up to the report instant
    # (generalized-alpha's period error is 0.088 (omega h)^2), against the tip converged in the step
    # (measured: at most 0.17 of that part).
    tip = ancf.point_position(system, tr.q[i], TIP[problem])
    same_step, deformation = mesh_reference(problem, par)
    tol_mesh = deformation / elements**2
    assert np.linalg.norm(tip - same_step) <= tol_mesh, (tip, same_step, tol_mesh)
    converged = converged_tip(problem, par)
    tol_step = (rotation_rate(tr, t_rep) * h) ** 2 * np.linalg.norm(converged - TIP[problem])
    assert np.linalg.norm(tip - converged) <= tol_step + tol_mesh, (tip, converged, tol_step, tol_mesh)


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("elements", MESHES)
@pytest.mark.parametrize("H2", HEIGHTS)
def test_stepped_beam_runs_to_the_end(method, H2, elements):
    tr, left, right = stepped_run(method, H2, elements)
    assert tr.t[-1] == STEPPED["t_end"]
    assert tr.n_steps >= 250
    # the energy does not grow (rho_inf = 0.8 dissipates a little)
    assert tr.total_energy.max() <= 1e-6 * np.abs(tr.potential).max()
    check_physics("stepped", H2, elements, tr, left, right)
    # the axial force is continuous across B (collinear members): EA strain on both sides
    EA = {m.name: m.EA for m in tr.system.structure.members}
    n_left, n_right = left.force_strain * EA["AB"], right.force_strain * EA["BC"]
    assert abs(n_right - n_left) <= FORCE_BALANCE * abs(n_left)


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("elements", MESHES)
def test_folded_beam_runs_to_the_end(method, elements):
    tr, left, right = folded_run(method, elements, STEP)
    assert tr.t[-1] == FOLDED["t_end"]
    check_physics("folded", None, elements, tr, left, right)


@pytest.mark.slow
@pytest.mark.parametrize("H2", HEIGHTS)
def test_stepped_beam_kinematic_joint_strains(H2):
    expected = STEPPED["H1"] / H2
    _, left, right = stepped_run("constraint", H2, 32)
    assert abs(right.strain / left.strain / expected - 1) < 0.01
    _, left, right = stepped_run("transformation", H2, 32)
    assert abs(right.strain / left.strain - 1) < 1e-12  # method T's flaw: equal strains


@pytest.mark.slow
@pytest.mark.parametrize("H2", HEIGHTS)
def test_stepped_beam_force_balance_joint_strains(H2):
    expected = STEPPED["H1"] / H2
    for method in METHODS:
        for elements in MESHES:
            _, left, right = stepped_run(method, H2, elements)
            assert abs(right.force_strain / left.force_strain / expected - 1) < 1e-6, (method, elements)
    _, c_left, c_right = stepped_run("constraint", H2, 32)
    for method in METHODS:
        _, left, right = stepped_run(method, H2, 32)
        assert abs(left.force_strain / c_left.strain - 1) < 0.01
        assert abs(right.force_strain / c_right.strain - 1) < 0.01
    for elements, tolerance in ((8, 0.01), (4, 0.05)):
        _, left, right = stepped_run("transformation", H2, elements)
        assert abs(left.force_strain / c_left.strain - 1) < tolerance, (elements, left.force_strain, c_left.strain)
        assert abs(right.force_strain / c_right.strain - 1) < tolerance, (elements, right.force_strain, c_right.strain)


@pytest.mark.slow
def test_folded_beam_joint_strains():
    _, c_left, c_right = folded_run("constraint", 8, 0.001)
    _, t_left, t_right = folded_run("transformation", 8, 0.001)
    assert abs(c_right.strain / c_left.strain - 1) > 0.1  # method C: a jump across B
    assert abs(t_right.strain - t_left.strain) <= 4 * np.finfo(float).eps  # method T: equal
    assert abs(t_left.force_strain / c_left.force_strain - 1) < 0.01
    assert abs(t_right.force_strain / c_right.force_strain - 1) < 0.01
