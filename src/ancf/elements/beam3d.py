"""Fully parameterized ANCF beam in space, with torsion and two bending stiffnesses: its declaration
and pure compiled kernels.

Coordinates of one element, in this order: ``e = [r_A, r_xA, r_yA, r_zA, r_B, r_xB, r_yB, r_zB]``,
each a 3-vector: a node's position ``r``, the axial gradient ``r_x`` (the slope of the centre
line) and the section's directors ``r_y``, ``r_z`` (the gradient matrix of the node type
POINT_GRADIENTS_3D). Over an element of length L, in xi = x / L in [0, 1]:

- the centre line ``r0(xi)`` is cubic Hermite in ``(r_A, r_xA, r_B, r_xB)`` (ancf.elements.hermite,
  as the cable), so ``r0' = dr0/dx`` is ``r_x`` at the nodes;
- the directors ``d2(xi) = (1 - xi) r_yA + xi r_yB`` and ``d3(xi) = (1 - xi) r_zA + xi r_zB`` are
  linear between the nodes; a point of the section at (y, z) is at ``r0 + y d2 + z d3`` (the shape
  functions of Chrono's ChElementBeamANCF_3243, src/chrono/fea/ChElementBeamANCF_3243.cpp, whose
  strains are those of the continuum instead).

Strains at a point, of the centre line and the section's directors (a structural-mechanics
measure), all zero in a straight reference with an orthonormal frame and each a quadratic form of
e, ``s = sum_k alpha_k (U_k e).(V_k e) - c`` with U_k, V_k linear maps of e:

- axial ``eps = (r0'.r0' - 1)/2`` (stiffness EA);
- shear ``gamma_y = r0'.d2`` (GA_y) and ``gamma_z = r0'.d3`` (GA_z);
- twist ``kappa_1 = (d2'.d3 - d3'.d2)/2`` (GJ);
- bending, the rotation rates of the section frame (d1 = r0', d2, d3) about the section's axes, as
  the twist is: ``kappa_2 = (d3'.r0' - r0''.d3)/2`` about y (EI_y) and
  ``kappa_3 = (r0''.d2 - d2'.r0')/2`` about z (EI_z, the member's EI). Half of each reads the centre
  line and half the directors, so an end moment acts on the whole section frame: where a rigid
  joint makes one member's r_x another's director (a corner where bending becomes torsion), the
  moment turns that member's section instead of shearing it (with r0''.d2 alone it sheared the
  section against its own terms only, which weigh L_e / 2 at a node: a corner grew softer as the
  mesh was refined, measured 7.6e-5 of an L-frame's deflection at 8 elements, 3.0e-4 at 32);
- the section's own deformation ``eps_yy = (d2.d2 - 1)/2``, ``eps_zz = (d3.d3 - 1)/2`` (each EA) and
  ``gamma_yz = d2.d3`` (EA/2: the elastic stiffness of a material with Poisson's ratio 0, G = E/2,
  decoupled from the axial strain, so there is no Poisson locking).

Strain energy ``U = 1/2 int sum_t k_t s_t^2 dx`` over the undeformed length, each group of terms with
its own quadrature rule (`integration`, which says what each choice was measured to do). With
``s = 1/2 e^T B e - c`` (B = sum_k alpha_k (U_k^T V_k + V_k^T U_k), constant for a point),
``ds/de = B e`` and ``d2s/de2 = B``, so one kernel loop over a table of
(term, point) rows gives the energy ``k s^2 / 2``, its gradient ``k s B e`` and its exact Hessian
``k (B e (B e)^T + s B)``; a rigid motion leaves every s at zero (dot products of turned vectors).

Mass: constant and consistent, from the kinetic energy of the section field,
``T = 1/2 int rho (A |r0_t|^2 + I_z |d2_t|^2 + I_y |d3_t|^2) dx`` with the section's second moments
``I_z = int y^2 dA`` (the member's I, about the section's z axis: rho_I) and ``I_y = int z^2 dA``
(rho_I_y), for a section whose centroid is on the axis and whose y, z are principal (the mixed
term ``int y z dA d2_t.d3_t`` is zero). A rigid spin at rate w about the axis has
``T = rho (I_y + I_z) L w^2 / 2``.

What the measure does not have: Timoshenko's shear flexibility (a converged member is a quarter of
Timoshenko's P L / (k G A) softer than Euler-Bernoulli, measured, because the bending reads half
the centre line), and exact finite rotations within an element (linear directors turning by phi
over an element are shorter inside it: the twist is sin(phi) / L_e, the bending a little low), so
that a mesh should turn each element by well under 45 degrees.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.elements import hermite
from ancf.elements.base import CHUNK, ElementType, SectionSample, batch_energies, batch_forces, coordinates
from ancf.elements.hermite import MASS, basis
from ancf.elements.nodes import POINT_GRADIENTS_3D
from ancf.quadrature import Rule, gauss, lobatto3

# The element's coordinates as 8 vector slots of 3 components: coordinate 3 a + x is component x
# of slot a. Slots of the centre line's Hermite functions (r_A, r_xA, r_B, r_xB) and of the directors.
SLOTS = 8
HERMITE_SLOTS = (0, 1, 4, 5)
D2_SLOTS, D3_SLOTS = (2, 6), (3, 7)
C24 = 3 * SLOTS
PACKED = C24 * (C24 + 1) // 2
BATCH_ROWS = 3 * C24  # E, A, F: the kernels read their parameters from the parameters' arrays
POSITION_SLOT = np.array([a in (0, 4) for a in range(SLOTS)])


def _field(name: str, xi: float) -> tuple[np.ndarray, int]:
    """A field at xi as its coefficients N (8,) on the scaled slots (positions divided by L) and the
    power p of 1/L in front: field = L^-p sum_a N_a e_a_scaled."""
    N = np.zeros(SLOTS)
    if name in ("r0'", "r0''"):
        # hermite.coefficients without Numba: dS/ds = c / L^(1 - n % 2), d2S/ds2 = d / L^(2 - n % 2)
        c0, c1, c3 = 6.0 * xi * xi - 6.0 * xi, 1.0 - 4.0 * xi + 3.0 * xi * xi, 3.0 * xi * xi - 2.0 * xi
        d0, d1, d3 = 12.0 * xi - 6.0, 6.0 * xi - 4.0, 6.0 * xi - 2.0
        N[list(HERMITE_SLOTS)] = (c0, c1, -c0, c3) if name == "r0'" else (d0, d1, -d0, d3)
        return N, 0 if name == "r0'" else 1
    slots = D2_SLOTS if name.startswith("d2") else D3_SLOTS
    if name.endswith("'"):
        N[list(slots)] = (-1.0, 1.0)
        return N, 1
    N[list(slots)] = (1.0 - xi, xi)
    return N, 0


@dataclass(frozen=True)
class StrainTerm:
    """s = sum alpha (u . v) - constant over `products` (alpha, u, v) of fields, with stiffness
    factor * the member's `stiffness`, integrated by the rule of its `group`."""

    name: str
    stiffness: str
    factor: float
    products: tuple[tuple[float, str, str], ...]
    constant: float
    group: str


TERMS = (
    StrainTerm("axial", "EA", 1.0, ((0.5, "r0'", "r0'"),), 0.5, "axial"),
    StrainTerm("shear y", "GA_y", 1.0, ((1.0, "r0'", "d2"),), 0.0, "shear"),
    StrainTerm("shear z", "GA_z", 1.0, ((1.0, "r0'", "d3"),), 0.0, "shear"),
    StrainTerm("twist", "GJ", 1.0, ((0.5, "d2'", "d3"), (-0.5, "d3'", "d2")), 0.0, "twist"),
    StrainTerm("bending y", "EI_y", 1.0, ((0.5, "d3'", "r0'"), (-0.5, "r0''", "d3")), 0.0, "bending"),
    StrainTerm("bending z", "EI", 1.0, ((0.5, "r0''", "d2"), (-0.5, "d2'", "r0'")), 0.0, "bending"),
    StrainTerm("section yy", "EA", 1.0, ((0.5, "d2", "d2"),), 0.5, "section"),
    StrainTerm("section zz", "EA", 1.0, ((0.5, "d3", "d3"),), 0.5, "section"),
    StrainTerm("section yz", "EA", 0.5, ((1.0, "d2", "d3"),), 0.0, "section"),
)
STIFFNESSES = ("EA", "GA_y", "GA_z", "GJ", "EI_y", "EI")


def _quadratic_form(term: StrainTerm, xi: float) -> tuple[np.ndarray, int]:
    """B (8, 8) and the power p of 1/L of the term at xi: s = L^-p e_s^T (B (x) I3) e_s / 2 - c."""
    B, powers = np.zeros((SLOTS, SLOTS)), set()
    for alpha, u, v in term.products:
        (Nu, pu), (Nv, pv) = _field(u, xi), _field(v, xi)
        B += alpha * (np.outer(Nu, Nv) + np.outer(Nv, Nu))
        powers.add(pu + pv)
    assert len(powers) == 1, f"the products of {term.name} must carry one power of 1/L"
    return B, powers.pop()


@dataclass(frozen=True)
class Integration:
    """The Gauss rule of each group of strain terms."""

    name: str
    rules: dict

    def rule(self, group: str) -> Rule:
        return self.rules[group]


NODES = Rule("lobatto2", np.array([0.0, 1.0]), np.array([0.5, 0.5]), 1)
"""The 2-point Lobatto (trapezoidal) rule: the element's ends."""


def integration(name: str) -> Integration:
    """The named integration variant: the rule of each group of terms. The names are the
    structure's integration option (ancf.System), shared with the cables.

    ``"lobatto"`` (the default): the shear, bending and the section's own terms at the element's
    ends (2-point Lobatto), the axial term at 3 Lobatto points (as the cable's default), the twist
    at 2 Gauss points. Measured in tests/test_beam3d.py:

    - shear and bending: sampled at the nodes, the shear constraint of a slender member does not
      lock: a cantilever's tip deflection exceeds Euler-Bernoulli's by 1/(12 n^2) with n elements
      at every slenderness, plus its converged shear part. At Gauss points the shear constraint
      stiffens one element to 3/4 of the deflection, converging as 1 - 1/(4 n^2). Bending at Gauss
      points leaves the tip force's deflection 1.75 times too large on one element.
    - section: linearly interpolated unit directors that turn by phi over an element are shorter
      inside it, eps_yy = -xi (1 - xi)(1 - cos phi). Sampled at Gauss points that strain is penalized
      with EA, which dwarfs GJ and EI: a cantilever twisted or bent by 1 rad over 4 elements locks
      (it turns about half as far). At the nodes the strain is the nodal directors' own.
    - twist: the linear directors give kappa_1 = sin(phi) / L_e over an element turning by phi, so
      an element's torque is GJ sin(2 phi) / (2 L_e): keep phi well below 45 degrees per element (a
      torque beyond GJ / (2 L_e) has no equilibrium).

    Every rule keeps the linearized element's rank: its six rigid motions are its only zero-energy modes.
    ``"gauss"`` (full): every term exact for the nonlinear energy of a straight element (axial 5,
    shear 4, twist 2, bending 3, section 3 Gauss points); it locks as said above.
    """
    if name == "lobatto":
        rules = {"axial": lobatto3(), "shear": NODES, "twist": gauss(2), "bending": NODES, "section": NODES}
    elif name == "gauss":
        rules = {"axial": gauss(5), "shear": gauss(4), "twist": gauss(2), "bending": gauss(3), "section": gauss(3)}
    else:
        raise ValueError(f"unknown integration {name!r}; choose 'lobatto' or 'gauss'")
    return Integration(name, rules)


INTEGRATIONS = ("lobatto", "gauss")


def strain_table(ig: Integration):
    """The kernels' table of (term, point) rows of an integration: B (R, 8, 8), power of 1/L (R,),
    constant (R,), term index (R,) into TERMS, weight (R,) of the point on [0, 1]."""
    B, power, constant, term, weight = [], [], [], [], []
    for t, st in enumerate(TERMS):
        rule = ig.rule(st.group)
        for xi, w in zip(rule.points, rule.weights):
            b, p = _quadratic_form(st, xi)
            B.append(b)
            power.append(p)
            constant.append(st.constant)
            term.append(t)
            weight.append(w)
    return (
        np.ascontiguousarray(B),
        np.array(power, dtype=np.int64),
        np.array(constant),
        np.array(term, dtype=np.int64),
        np.array(weight),
    )


class Beam3DParameters(NamedTuple):
    """What the kernels need per element (arrays over the group's elements) and the strain table."""

    L: np.ndarray
    stiffness: np.ndarray  # (elements, len(TERMS)): each term's stiffness
    rho_A: np.ndarray
    rho_I: np.ndarray  # rho I_z, the rotary inertia of d2
    rho_I_y: np.ndarray  # rho I_y, of d3
    table_B: np.ndarray
    table_power: np.ndarray
    table_constant: np.ndarray
    table_term: np.ndarray
    table_weight: np.ndarray


@njit(cache=True, inline="always")
def _upper(i, j, n):
    """The index of entry (i, j), i <= j, in the packed upper triangle of a symmetric n x n matrix."""
    return i * n - i * (i - 1) // 2 + (j - i)


@njit(cache=True, inline="always")
def _scaled(w, j, L, D, e):
    """Element j of the batch w scaled, e (8, 3) = D e with the slots' scales D (8,): 1/L for
    positions, 1 for gradients."""
    D[:] = 1.0
    D[0] = D[4] = 1.0 / L
    for a in range(SLOTS):
        for x in range(3):
            e[a, x] = D[a] * w[(3 * a + x) * CHUNK + j]


@njit(cache=True)
def elastic_forces(p, start, nb, w, K, with_tangent):
    """Elastic forces dU/de of elements start .. start + nb - 1 (rows E of w) into rows F and, with_tangent,
    their packed upper triangles d2U/de2 into K[:, :nb]: one loop over the strain table's rows."""
    C = CHUNK
    c = C24
    for j in range(nb):
        for i in range(c):
            w[(2 * c + i) * C + j] = 0.0
    if with_tangent:
        K[:, :nb] = 0.0
    e = np.empty((SLOTS, 3))  # the scaled coordinates of one element (scratch, once per batch)
    Y = np.empty((SLOTS, 3))
    g = np.empty((SLOTS, 3))
    D = np.empty(SLOTS)
    for j in range(nb):
        L = p.L[start + j]
        _scaled(w, j, L, D, e)
        for r in range(p.table_B.shape[0]):
            B = p.table_B[r]
            Lp = L ** -p.table_power[r]
            Y[:] = 0.0
            for a in range(SLOTS):
                for b in range(SLOTS):
                    if B[a, b] != 0.0:
                        for x in range(3):
                            Y[a, x] += B[a, b] * e[b, x]
            q = 0.0
            for a in range(SLOTS):
                for x in range(3):
                    q += e[a, x] * Y[a, x]
            s = 0.5 * Lp * q - p.table_constant[r]
            wk = p.table_weight[r] * L * p.stiffness[start + j, p.table_term[r]]
            for a in range(SLOTS):
                for x in range(3):
                    g[a, x] = D[a] * Lp * Y[a, x]
                    w[(2 * c + 3 * a + x) * C + j] += wk * s * g[a, x]
            if with_tangent:
                for a in range(SLOTS):
                    for x in range(3):
                        i = 3 * a + x
                        for b in range(a, SLOTS):
                            hb = wk * s * Lp * D[a] * D[b] * B[a, b]
                            for y in range(x if b == a else 0, 3):
                                v = wk * g[a, x] * g[b, y]
                                if x == y:
                                    v += hb
                                K[_upper(i, 3 * b + y, c), j] += v


@njit(cache=True)
def strain_energy(p, start, nb, w):
    """The strain energy summed over elements start .. start + nb - 1 (rows E of w)."""
    e = np.empty((SLOTS, 3))
    D = np.empty(SLOTS)
    U = 0.0
    for j in range(nb):
        L = p.L[start + j]
        _scaled(w, j, L, D, e)
        for r in range(p.table_B.shape[0]):
            B = p.table_B[r]
            q = 0.0
            for a in range(SLOTS):
                for b in range(SLOTS):
                    if B[a, b] != 0.0:
                        for x in range(3):
                            q += e[a, x] * B[a, b] * e[b, x]
            s = 0.5 * L ** -p.table_power[r] * q - p.table_constant[r]
            U += 0.5 * p.table_weight[r] * L * p.stiffness[start + j, p.table_term[r]] * s * s
    return U


@njit(cache=True)
def slot_mass(L, rho_A, rho_I, rho_I_y, M):
    """The mass matrix M (8, 8) on the slots of one element, written into M: M_e = M (x) I3."""
    M[:] = 0.0
    h = (0, 1, 4, 5)
    for n in range(4):
        for m in range(4):
            M[h[n], h[m]] = rho_A * L * MASS[n, m] * (L if n % 2 else 1.0) * (L if m % 2 else 1.0)
    for pair, rho in (((2, 6), rho_I), ((3, 7), rho_I_y)):  # int of the linear functions: L/6 [[2, 1], [1, 2]]
        for n in range(2):
            for m in range(2):
                M[pair[n], pair[m]] = rho * L * (2.0 if n == m else 1.0) / 6.0


@njit(cache=True)
def inertia_forces(p, start, nb, w):
    """Add the inertia forces M_e a_e of elements start .. start + nb - 1 (a_e: rows A) to rows F."""
    C = CHUNK
    c = C24
    M = np.empty((SLOTS, SLOTS))
    for j in range(nb):
        k = start + j
        slot_mass(p.L[k], p.rho_A[k], p.rho_I[k], p.rho_I_y[k], M)
        for a in range(SLOTS):
            for b in range(SLOTS):
                if M[a, b] != 0.0:
                    for x in range(3):
                        w[(2 * c + 3 * a + x) * C + j] += M[a, b] * w[(c + 3 * b + x) * C + j]


@njit(cache=True)
def kinetic_energy(p, start, nb, w):
    """1/2 v^T M_e v summed over elements start .. start + nb - 1 (velocities in rows A)."""
    C = CHUNK
    c = C24
    T = 0.0
    M = np.empty((SLOTS, SLOTS))
    for j in range(nb):
        k = start + j
        slot_mass(p.L[k], p.rho_A[k], p.rho_I[k], p.rho_I_y[k], M)
        for a in range(SLOTS):
            for b in range(SLOTS):
                for x in range(3):
                    T += 0.5 * M[a, b] * w[(c + 3 * a + x) * C + j] * w[(c + 3 * b + x) * C + j]
    return T


@batch_forces.register(Beam3DParameters)
def _batch_forces(parameters, start, nb, w, K, with_tangent, with_inertia):
    """Elastic (and inertia) forces and tangents of elements start .. start + nb - 1 (elements.base)."""
    elastic_forces(parameters, start, nb, w, K, with_tangent)
    if with_inertia:
        inertia_forces(parameters, start, nb, w)


@batch_energies.register(Beam3DParameters)
def _batch_energies(parameters, start, nb, w):
    """Kinetic and strain energy of elements start .. start + nb - 1 (elements.base)."""
    return kinetic_energy(parameters, start, nb, w), strain_energy(parameters, start, nb, w)


def parameters(lengths, properties: dict, integration_name: str) -> Beam3DParameters:
    """The kernels' parameters of elements with these lengths and member properties."""
    lengths = np.ascontiguousarray(lengths, dtype=float)
    stiffness = np.stack(
        [t.factor * np.broadcast_to(np.asarray(properties[t.stiffness], dtype=float), lengths.shape) for t in TERMS],
        axis=1,
    )
    B, power, constant, term, weight = strain_table(integration(integration_name))

    def per_element(name):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(properties[name], dtype=float), lengths.shape))

    return Beam3DParameters(
        lengths,
        np.ascontiguousarray(stiffness),
        per_element("rho_A"),
        per_element("rho_I"),
        per_element("rho_I_y"),
        B,
        power,
        constant,
        term,
        weight,
    )


def mass_matrices(parameters: Beam3DParameters) -> np.ndarray:
    """Consistent mass matrices (n, 24, 24) of the elements, exact (slot_mass (x) I3)."""
    p = parameters
    out = np.empty((len(p.L), C24, C24))
    M = np.empty((SLOTS, SLOTS))
    for k in range(len(p.L)):
        slot_mass(p.L[k], p.rho_A[k], p.rho_I[k], p.rho_I_y[k], M)
        out[k] = np.kron(M, np.eye(3))
    return out


def load_vectors(parameters: Beam3DParameters, force_per_length) -> np.ndarray:
    """Generalized forces (n, 24) of constant forces per undeformed length (n, 3) on the centre line."""
    hermite_part = hermite.load_vectors(parameters.L, force_per_length, 3).reshape(-1, 4, 3)
    f = np.zeros((hermite_part.shape[0], SLOTS, 3))
    f[:, list(HERMITE_SLOTS)] = hermite_part
    return f.reshape(-1, C24)


def section_values(e, L, xi) -> SectionSample:
    """Axial strain, the section frame's rotation rates (kappa_1, kappa_2, kappa_3) (..., p, 3) in its
    own axes (twist, bending about y, bending about z: the element's measures), position and unit
    axis tangent at xi (p,) of elements of lengths L (p,) with coordinates e (..., p, 24)."""
    e = np.asarray(e, dtype=float)
    xi, L = np.asarray(xi, dtype=float), np.asarray(L, dtype=float)
    slots = e.reshape(e.shape[:-1] + (SLOTS, 3))
    S, dS, ddS = basis(xi, L)
    centre = slots[..., list(HERMITE_SLOTS), :]
    r, a, b = (np.einsum("pn,...pnc->...pc", f, centre) for f in (S, dS, ddS))
    linear = np.stack([1.0 - xi, xi], axis=-1)
    d2 = np.einsum("pn,...pnc->...pc", linear, slots[..., list(D2_SLOTS), :])
    d3 = np.einsum("pn,...pnc->...pc", linear, slots[..., list(D3_SLOTS), :])
    d2x = (slots[..., D2_SLOTS[1], :] - slots[..., D2_SLOTS[0], :]) / L[:, None]
    d3x = (slots[..., D3_SLOTS[1], :] - slots[..., D3_SLOTS[0], :]) / L[:, None]

    def dot(u, v):
        return np.einsum("...c,...c->...", u, v)

    n = dot(a, a)
    twist = 0.5 * (dot(d2x, d3) - dot(d3x, d2))
    curvature = np.stack([twist, 0.5 * (dot(d3x, a) - dot(b, d3)), 0.5 * (dot(b, d2) - dot(d2x, a))], axis=-1)
    return SectionSample(strain=0.5 * (n - 1.0), curvature=curvature, position=r, tangent=a / np.sqrt(n)[..., None])


def section_moment(curvature, properties) -> np.ndarray:
    """The torque and both bending moments (GJ kappa_1, EI_y kappa_2, EI_z kappa_3) (..., p, 3) in the
    section's axes, at points of rates kappa (..., p, 3), the stiffnesses (p,) of each point."""
    stiffness = np.stack([properties["GJ"], properties["EI_y"], properties["EI"]], axis=-1)
    return stiffness * curvature


def sample_points(integration_name: str) -> np.ndarray:
    """Points of an element (xi in [0, 1]) where its axial strain is the one the axial rule sees:
    the element ends and the axial rule's points."""
    return np.unique(np.concatenate([[0.0, 1.0], integration(integration_name).rule("axial").points]))


BEAM3D = ElementType(
    name="beam3d",
    node_type=POINT_GRADIENTS_3D,
    nodes=2,
    properties=("EA", "EI", "EI_y", "GJ", "GA_y", "GA_z", "rho_A", "rho_I", "rho_I_y"),
    integrations=INTEGRATIONS,
    batch_rows=BATCH_ROWS,
    parameters=parameters,
    mass_matrices=mass_matrices,
    load_vectors=load_vectors,
    section_values=section_values,
    sample_points=sample_points,
    section_moment=section_moment,
)
assert BEAM3D.coordinates == C24 and BEAM3D.packed == PACKED

_COORDINATES = BEAM3D.coordinates  # a compile-time constant of the kernels


@coordinates.register(Beam3DParameters)
def _coordinates(parameters):
    return _COORDINATES
