"""Exudyn models of the 3D cable comparison (benchmarks/compare_cable3d.py runs them against ancf).

Needs Exudyn 1.13.6 (the ``bench`` extra), like exudyn_stepped_beam.py, whose conventions these
models follow (its docstring says why each setting is as it is):

* ``ObjectANCFCable``: Exudyn's gradient-deficient ANCF cable in space, Hermite cubic, nodes
  ``NodePointSlope1`` with coordinates [x, y, z, x', y', z'], consistent mass matrix,
  ``useReducedOrderIntegration=2``: axial term on 3-point Lobatto (0, L/2, L), bending on 2-point
  Gauss -- the rule of ancf's "lobatto" integration. Its axial strain is |r'| - 1 (ancf:
  Green-Lagrange (|r'|^2 - 1)/2; they differ by eps^2/2), its curvature vector
  (r' x r'')/|r'|^2 with the bending energy EI/2 |kappa|^2, the same as ancf's (one bending
  stiffness, no torsion). Its tangent is by automatic differentiation (analytic, not finite
  differences).
* supports, by ``CoordinateConstraint`` to ground: pinned = x, y, z of the node; clamped (ancf:
  position fixed, the slope parallel to its initial direction, its length free) = x, y, z and the
  two slope components normal to the initial direction (the cables here start along +x or +y, so
  these are coordinates of the node).
* loads: gravity ``LoadMassProportional`` on every element; point forces ``LoadForceVector`` on a
  ``MarkerNodePosition``.
* rigid joint of two cables at an angle (the L of compare_cable3d.py), ancf's method C in space
  (ancf.constraints.slope_directions: for two members one ANGLE row
  r'_a . r'_b - c |r'_a| |r'_b| = 0, c the cosine of the reference angle): each member has its own
  node at the joint; the positions are tied by three ``CoordinateConstraint``, the slopes by an
  ``ObjectConnectorCoordinateVector`` on the two nodes' ``MarkerNodeCoordinates`` with a Python
  constraint and Jacobian user function evaluating the same ANGLE row. (``MarkerBodyRigid`` and
  so ``ObjectJointGeneric`` are not available on ``ObjectANCFCable``: the element gives no
  rotation, GetAngularVelocity is "not implemented"; a linear ``CoordinateVector`` connector
  cannot express the angle between two slopes that both turn.)
* chains in space (case 4 of compare_cable3d.py): the stepped beam in an inclined plane
  (run_stepped_beam; method T: the collinear members share one node at B, their common slope;
  method C: a node per member, positions tied, two components of r'_a x r'_b = 0 by a Python
  user-function ``ObjectConnectorCoordinateVector``, slopes_parallel) and a chain folded along
  x, y, z (run_folded3d; rigid: the ANGLE row by user function as the L; hinge: the positions
  tied only). The time spent inside the Python user functions is counted (callback_s).
* statics: ``SolveStatic``, equal load steps, full Newton on the weighted increment
  (``residualMode=1``, relTol = absTol = 1e-10).
* dynamics: generalized-alpha (Arnold/Bruels, index 3, rho_inf as given), fixed step, full Newton
  on the weighted increment at 1e-10, analytic Jacobians, EigenSparse LU, one thread; by default
  consistent initial accelerations (``computeInitialAccelerations=True``, ancf's start).

Imported with benchmarks/ on sys.path (compare_cable3d.py sets it), or run alone:
``python benchmarks/exudyn_cable3d.py``.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

import exudyn_stepped_beam as SB
import numpy as np
from exudyn_stepped_beam import EXUDYN_VERSION, exudyn_module_name, import_exudyn

# ---- problem data (SI) ---------------------------------------------------------------------------
# 1. static cantilever: steel, 10 mm square, L = 1, clamped at the origin along +x, tip force
CANTILEVER = dict(length=1.0, width=0.01, height=0.01, E=2.0e11, density=7800.0, elements=8)
CANTILEVER_FORCE = (0.0, 0.6, -1.0)  # N, times the load factor k
# 2. the pendulum of Gerstmayr & Shabana (2006) in space, f = 5: A = 1e-5 f^2, rho = 8000 / f^2,
#    E = 1e8 / f^4, a square section (width = height = sqrt(A)), so EI = E A^2 / 12
F_PENDULUM = 5.0
PENDULUM = dict(
    length=1.0,
    width=math.sqrt(1e-5 * F_PENDULUM**2),
    height=math.sqrt(1e-5 * F_PENDULUM**2),
    E=1e8 / F_PENDULUM**4,
    density=8000.0 / F_PENDULUM**2,
    elements=16,
)
PENDULUM_OMEGA = (0.0, 0.0, 4.0)  # rad/s, the initial rigid rotation about the pin
GRAVITY = (0.0, 0.0, -9.81)
# 3. an L of two steel cables meeting at a rigid right angle, clamped at the origin: a along +x,
#    b from (1, 0, 0) along +y; in-plane tip force at (1, 1, 0)
L_FRAME = dict(length=1.0, width=0.01, height=0.01, E=2.0e11, density=7800.0, elements=8)
L_FORCE = (1.0, -0.5, 0.0)  # N, times the load factor k

# 4. chains in space (compare_cable3d.py --chains):
#    a. the reference study's stepped beam (ancf.studies.benchmarks.stepped_beam, H2 = 0.004 m, the data of
#       exudyn_stepped_beam.py) in the plane turned by CHAIN_ROTATION: A at the origin, AB and BC along
#       CHAIN_ROTATION @ e_x, pinned at A, gravity CHAIN_ROTATION @ (0, -9.81, 0)
STEPPED_H2 = 0.004
#    b. a chain folded in space: members a along +x, b along +y, c along +z, each FOLDED3D["length"],
#       the material and section of the reference study's folded beam (ancf.studies.benchmarks.FOLDED),
#       pinned at the origin, gravity FOLDED3D_GRAVITY; joints rigid (method C) or hinges (positions only)
FOLDED3D = dict(length=0.25, width=0.02, height=0.02, E=0.1e9, density=7000.0)
FOLDED3D_DIRECTIONS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
FOLDED3D_GRAVITY = (0.0, 0.0, -9.81)

NEWTON = dict(residual_mode=1, per_coordinate=True, rel_tol=1e-10, abs_tol=1e-10, max_iter=25)


def section(d: dict) -> tuple[float, float, float]:
    """rho A, EA, EI of a rectangular section b x H (EI = E b H^3 / 12, ancf's one bending stiffness)."""
    A = d["width"] * d["height"]
    return d["density"] * A, d["E"] * A, d["E"] * d["width"] * d["height"] ** 3 / 12.0


class _Model:
    """An Exudyn system with the helpers the three cases share."""

    def __init__(self, exu):
        from exudyn import itemInterface as ii

        self.exu, self.ii = exu, ii
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()
        mbs = self.mbs
        mbs.AddObject(ii.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
        self.ground = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        self.ground_marker = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=self.ground, coordinate=0))
        self.elements: list[int] = []
        self._marker_checks: list = []  # (first coordinates seen, reference, connector) of each user connector
        self.callback_s, self.callback_calls = 0.0, 0  # time inside the Python user functions, their calls

    def chain(self, start, direction, d: dict, node0=None, omega=None, about=(0.0, 0.0, 0.0)):
        """A straight cable of d["elements"] elements from start along the unit direction; node0: its
        first node if it exists already. omega: initial angular velocity of a rigid rotation about `about`.
        Returns the node numbers."""
        ii, mbs = self.ii, self.mbs
        n = int(d["elements"])
        le = d["length"] / n
        t = np.asarray(direction, float)
        t = t / np.linalg.norm(t)
        nodes = [] if node0 is None else [node0]
        for i in range(0 if node0 is None else 1, n + 1):
            r = np.asarray(start, float) + i * le * t
            v = np.zeros(6)
            if omega is not None:
                w = np.asarray(omega, float)
                v[:3] = np.cross(w, r - np.asarray(about, float))
                v[3:] = np.cross(w, t)
            nodes.append(
                mbs.AddNode(
                    ii.NodePointSlope1(
                        referenceCoordinates=[*r, *t],
                        initialVelocities=list(v),
                        visualization={"show": False, "drawSize": -1.0, "color": [-1.0] * 4},
                    )
                )
            )
        rhoA, EA, EI = section(d)
        for i in range(n):
            self.elements.append(
                mbs.AddObject(
                    ii.ObjectANCFCable(
                        nodeNumbers=[nodes[i], nodes[i + 1]],
                        length=le,
                        massPerLength=rhoA,
                        axialStiffness=EA,
                        bendingStiffness=EI,
                        useReducedOrderIntegration=2,
                        visualization={"show": False, "radius": 0.0, "color": [-1.0] * 4},
                    )
                )
            )
        return nodes

    def fix(self, node, coordinates):
        """CoordinateConstraints of these coordinates of node to ground (their reference values)."""
        ii, mbs = self.ii, self.mbs
        for c in coordinates:
            m = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))
            mbs.AddObject(ii.ObjectConnectorCoordinate(markerNumbers=[self.ground_marker, m]))

    def clamp(self, node, direction):
        """ancf's clamped support: position fixed, slope parallel to direction (a coordinate axis)."""
        axis = int(np.argmax(np.abs(direction)))
        if np.count_nonzero(np.asarray(direction, float)) != 1:
            raise ValueError("clamp: the initial direction must be a coordinate axis here")
        self.fix(node, [0, 1, 2] + [3 + c for c in range(3) if c != axis])

    def gravity(self, g):
        ii, mbs = self.ii, self.mbs
        for e in self.elements:
            m = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=e))
            mbs.AddLoad(ii.LoadMassProportional(markerNumber=m, loadVector=list(g)))

    def force(self, node, f):
        ii, mbs = self.ii, self.mbs
        m = mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=node))
        mbs.AddLoad(ii.LoadForceVector(markerNumber=m, loadVector=list(f)))

    def tie_positions(self, node_a, node_b):
        """Three CoordinateConstraints x_a = x_b, y_a = y_b, z_a = z_b (a hinge: the slopes stay free)."""
        ii, mbs = self.ii, self.mbs
        for c in (0, 1, 2):
            m0 = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node_a, coordinate=c))
            m1 = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node_b, coordinate=c))
            mbs.AddObject(ii.ObjectConnectorCoordinate(markerNumbers=[m0, m1]))

    def _user_connector(self, node_a, node_b, rows, constraint, jacobian):
        """An ObjectConnectorCoordinateVector of `rows` algebraic equations on the two nodes'
        MarkerNodeCoordinates, evaluated by the Python functions constraint(a, b) -> rows values and
        jacobian(a, b) -> (rows, 12), a and b the nodes' slopes. The time spent inside the two
        functions and their calls are counted (self.callback_s, self.callback_calls): a lower bound of
        what the callbacks cost Exudyn (the crossing from C++ to Python and back is not in it)."""
        ii, mbs = self.ii, self.mbs
        ref = np.concatenate(
            [np.asarray(mbs.GetNodeParameter(n, "referenceCoordinates"), float) for n in (node_a, node_b)]
        )
        seen = []
        clock = time.perf_counter

        def user_constraint(mbs_, t, item, q, q_t, velocity_level):
            t0 = clock()
            x = np.asarray(q, float)  # MarkerNodeCoordinates passes the current coordinates, reference included
            if not seen:
                seen.append(x.copy())
            out = constraint(x[3:6], x[9:12])
            self.callback_s += clock() - t0
            self.callback_calls += 1
            return out

        def user_jacobian(mbs_, t, item, q, q_t, velocity_level):
            t0 = clock()
            x = np.asarray(q, float)
            J = jacobian(x[3:6], x[9:12])
            self.callback_s += clock() - t0
            self.callback_calls += 1
            return J

        m0 = mbs.AddMarker(ii.MarkerNodeCoordinates(nodeNumber=node_a))
        m1 = mbs.AddMarker(ii.MarkerNodeCoordinates(nodeNumber=node_b))
        connector = mbs.AddObject(
            ii.ObjectConnectorCoordinateVector(
                markerNumbers=[m0, m1],
                scalingMarker0=np.zeros((rows, 6)),  # `rows` algebraic equations (the user function's)
                scalingMarker1=np.zeros((rows, 6)),
                constraintUserFunction=user_constraint,
                jacobianUserFunction=user_jacobian,
                visualization={"show": False, "color": [-1.0] * 4},
            )
        )
        self._marker_checks.append((seen, ref, connector))
        return connector

    def rigid_angle(self, node_a, node_b):
        """ancf's method C for two cables meeting at an angle: positions tied, and one ANGLE row
        r'_a . r'_b - c |r'_a| |r'_b| = 0 (c the reference cosine) by a user-function connector."""
        self.tie_positions(node_a, node_b)
        ref = [np.asarray(self.mbs.GetNodeParameter(n, "referenceCoordinates"), float)[3:6] for n in (node_a, node_b)]
        cos0 = float(ref[0] @ ref[1] / (np.linalg.norm(ref[0]) * np.linalg.norm(ref[1])))

        def constraint(a, b):
            return [float(a @ b - cos0 * np.linalg.norm(a) * np.linalg.norm(b))]

        def jacobian(a, b):
            na, nb = np.linalg.norm(a), np.linalg.norm(b)
            J = np.zeros((1, 12))
            J[0, 3:6] = b - cos0 * nb / na * a
            J[0, 9:12] = a - cos0 * na / nb * b
            return J

        self.angle_connector = self._user_connector(node_a, node_b, 1, constraint, jacobian)

    def slopes_parallel(self, node_a, node_b):
        """Method C at a collinear joint (the slopes stay parallel, their lengths free): positions tied,
        and two components of r'_a x r'_b = 0 by a user-function connector -- the two other than
        the one along which r'_a is largest, chosen at every call (a . (r'_a x r'_b) = 0 makes that
        component depend on the two others, so the pair is regular for every direction; a fixed pair
        degenerates where the beam turns by 90 degrees). ancf's rows r'_b - mu r'_a = 0 with a length
        ratio mu of the joint's own (ancf.constraints.slope_parallel) have the same solutions; Exudyn's
        two-marker connector has no place for mu. The Jacobian is exact (the choice is piecewise fixed)."""
        self.tie_positions(node_a, node_b)

        def pair(a):
            k = int(np.argmax(np.abs(a)))
            return [c for c in range(3) if c != k]

        def constraint(a, b):
            c = np.cross(a, b)
            return [float(c[i]) for i in pair(a)]

        def skew(v):
            return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])

        def jacobian(a, b):
            rows = pair(a)
            J = np.zeros((2, 12))
            J[:, 3:6] = -skew(b)[rows]  # d(a x b)/da = -[b]x
            J[:, 9:12] = skew(a)[rows]  # d(a x b)/db = [a]x
            return J

        self._user_connector(node_a, node_b, 2, constraint, jacobian)

    def check_angle_marker(self):
        """The user functions take the marker coordinates as absolute (reference + displacement), as
        Exudyn 1.13.6 passes them for MarkerNodeCoordinates: check it at the first call, in the
        reference state. (The docs say it depends on the marker; with displacements the row would
        tie 2 r'_ref + u', a wrong joint that the joint's cosine printed by the comparison shows.)"""
        for seen, ref, connector in self._marker_checks:
            if not seen:
                self.mbs.GetObjectOutput(connector, self.exu.OutputVariableType.ConstraintEquation)
            if seen and not np.allclose(seen[0], ref, atol=1e-12):
                raise RuntimeError(f"user connector: marker coordinates {seen[0]} in the reference state are not {ref}")

    def position(self, node):
        return [float(v) for v in self.mbs.GetNodeOutput(node, self.exu.OutputVariableType.Position)]

    def newton(self, newton_settings, n):
        newton_settings.useModifiedNewton = False
        newton_settings.residualMode = n["residual_mode"]
        newton_settings.relativeTolerance = n["rel_tol"]
        newton_settings.absoluteTolerance = n["abs_tol"]
        newton_settings.maxIterations = n["max_iter"]
        newton_settings.weightTolerancePerCoordinate = n["per_coordinate"]
        newton_settings.numericalDifferentiation.forODE2 = False

    def settings(self):
        ss = self.exu.SimulationSettings()
        ss.linearSolver.solverType = self.exu.LinearSolverType.EigenSparse
        ss.linearSolver.reuseAnalyzedPattern = True
        ss.parallel.numberOfThreads = 1
        ss.solution.file.write = False
        return ss

    def solve_static(self, load_steps: int, newton=NEWTON, verbose=0) -> dict:
        mbs = self.mbs
        ss = self.settings()
        st = ss.staticSolver
        st.numberOfLoadSteps = int(load_steps)
        st.adaptiveStep = False
        st.verboseMode = verbose
        st.stabilizerODE2term = 0.0
        self.newton(st.newton, newton)
        ok, err = True, None
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ok = bool(mbs.SolveStatic(ss))
        except Exception as ex:  # Exudyn raises when the solver fails
            ok, err = False, repr(ex)
        wall = time.perf_counter() - t0
        return {"ok": ok, "error": err, "solve_wall_time_s": wall}

    def common(self) -> dict:
        return {
            "n_ode2": int(self.mbs.systemData.ODE2Size()),
            "n_ae": int(self.mbs.systemData.AEsize()),
            "exudyn_version": self.exu.config.Version(),
            "exudyn_module": exudyn_module_name(),
        }


def run_cantilever(load_factor: float, elements: int | None = None, load_steps: int = 10, fast: bool = True) -> dict:
    """Case 1: the clamped cantilever under the tip force load_factor * CANTILEVER_FORCE, statics.
    Returns {"ok", "tip", "solve_wall_time_s", ...}."""
    d = dict(CANTILEVER, elements=elements or CANTILEVER["elements"])
    t_setup = time.perf_counter()
    m = _Model(import_exudyn(fast))
    nodes = m.chain((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), d)
    m.clamp(nodes[0], (1.0, 0.0, 0.0))
    m.force(nodes[-1], [load_factor * f for f in CANTILEVER_FORCE])
    m.mbs.Assemble()
    setup = time.perf_counter() - t_setup
    r = m.solve_static(load_steps)
    r.update(m.common(), setup_time_s=setup, tip=m.position(nodes[-1]) if r["ok"] else None)
    return r


def run_l_frame(load_factor: float, elements: int | None = None, load_steps: int = 10, fast: bool = True) -> dict:
    """Case 3: the L of two cables at a rigid right angle, clamped at the origin, tip force
    load_factor * L_FORCE at (1, 1, 0), statics. Returns tip and joint positions."""
    d = dict(L_FRAME, elements=elements or L_FRAME["elements"])
    t_setup = time.perf_counter()
    m = _Model(import_exudyn(fast))
    a = m.chain((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), d)
    b = m.chain((d["length"], 0.0, 0.0), (0.0, 1.0, 0.0), d)
    m.clamp(a[0], (1.0, 0.0, 0.0))
    m.rigid_angle(a[-1], b[0])
    m.force(b[-1], [load_factor * f for f in L_FORCE])
    m.mbs.Assemble()
    m.check_angle_marker()
    setup = time.perf_counter() - t_setup
    r = m.solve_static(load_steps)
    r.update(m.common(), setup_time_s=setup)
    if r["ok"]:
        r["tip"] = m.position(b[-1])
        r["joint"] = m.position(a[-1])
        sa = np.asarray(m.mbs.GetNodeOutput(a[-1], m.exu.OutputVariableType.Coordinates), float)[3:6] + [1, 0, 0]
        sb = np.asarray(m.mbs.GetNodeOutput(b[0], m.exu.OutputVariableType.Coordinates), float)[3:6] + [0, 1, 0]
        r["joint_cos"] = float(sa @ sb / (np.linalg.norm(sa) * np.linalg.norm(sb)))
    return r


def _solve_dynamic(m: _Model, nodes: dict, t_end, h, rho_inf, output_times, initial_accelerations, newton, verbose):
    """Generalized-alpha on model m; the positions of the named nodes at the output times."""
    exu = m.exu
    OV = exu.OutputVariableType
    sensors = {
        name: m.mbs.AddSensor(
            m.ii.SensorNode(nodeNumber=n, outputVariableType=OV.Position, storeInternal=True, writeToFile=False)
        )
        for name, n in nodes.items()
    }
    m.mbs.Assemble()
    m.check_angle_marker()
    ss = m.settings()
    ti = ss.timeIntegration
    ti.solverType = exu.DynamicSolverType.GeneralizedAlpha
    ti.startTime = 0.0
    ti.endTime = t_end
    ti.numberOfSteps = int(round(t_end / h))
    ti.verboseMode = verbose
    ti.stepInformation = 0
    ti.adaptiveStep = False
    ti.automaticStepSize = False
    ga = ti.generalizedAlpha
    ga.spectralRadius = rho_inf
    ga.useIndex2Constraints = False
    ga.useNewmark = False
    ga.computeInitialAccelerations = initial_accelerations
    ga.resetAccelerations = True  # only without computeInitialAccelerations: a0 = 0
    m.newton(ti.newton, newton)
    ss.solution.sensors.writePeriod = 0.5 * h  # every step
    ss.show.computationTime = False
    ss.show.statistics = False

    ok, err = True, None
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ok = bool(m.mbs.SolveDynamic(ss))
    except Exception as ex:  # Exudyn raises when the solver fails
        ok, err = False, repr(ex)
    wall = time.perf_counter() - t0
    solver = m.mbs.sys.get("dynamicSolver", None)
    it = solver.it if solver is not None else None
    data = {name: np.asarray(m.mbs.GetSensorStoredData(sn)) for name, sn in sensors.items()}

    def at(name, t):
        d = data[name]
        if d.ndim != 2 or d.shape[0] == 0:
            return None
        k = int(np.argmin(np.abs(d[:, 0] - t)))
        return [float(v) for v in d[k, 1:4]] if abs(d[k, 0] - t) <= 1e-6 * h else None

    first = next(iter(nodes))
    r = {
        "ok": ok and at(first, t_end) is not None,
        "error": err,
        "t_reached": float(it.currentTime) if it is not None else None,
        "solve_wall_time_s": wall,
        "newton_iterations": int(it.newtonStepsCount) if it is not None else None,
        "positions": {name: {float(t): at(name, float(t)) for t in output_times} for name in nodes},
        "callback_s": m.callback_s,
        "callback_calls": m.callback_calls,
    }
    r.update(m.common())
    return r


def run_pendulum(
    t_end: float = 1.0,
    h: float = 1e-3,
    rho_inf: float = 0.8,
    output_times=(0.25, 0.5, 0.75, 1.0),
    elements: int | None = None,
    compute_initial_accelerations: bool = True,
    newton=NEWTON,
    fast: bool = True,
    verbose: int = 0,
) -> dict:
    """Case 2: the spinning, falling pendulum (Gerstmayr & Shabana 2006, in space), pinned at the
    origin, initially along +x turning at PENDULUM_OMEGA, gravity GRAVITY. Returns the tip position
    at the output times (multiples of h), "tips", and the timings."""
    d = dict(PENDULUM, elements=elements or PENDULUM["elements"])
    t_setup = time.perf_counter()
    m = _Model(import_exudyn(fast))
    nodes = m.chain((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), d, omega=PENDULUM_OMEGA)
    m.fix(nodes[0], (0, 1, 2))
    m.gravity(GRAVITY)
    setup = time.perf_counter() - t_setup
    r = _solve_dynamic(
        m, {"tip": nodes[-1]}, t_end, h, rho_inf, output_times, compute_initial_accelerations, newton, verbose
    )
    r["setup_time_s"] = setup
    r["tips"] = r["positions"]["tip"]
    return r


def run_l_frame_dynamic(
    force,
    t_end: float = 0.5,
    h: float = 1e-3,
    rho_inf: float = 0.8,
    output_times=(0.1, 0.2, 0.3, 0.4, 0.5),
    elements: int | None = None,
    compute_initial_accelerations: bool = True,
    newton=NEWTON,
    fast: bool = True,
    verbose: int = 0,
) -> dict:
    """Case 3 in dynamics: the L from rest under the constant tip force `force` (N) at (1, 1, 0),
    no gravity. Returns the positions of "tip" and "joint" at the output times."""
    d = dict(L_FRAME, elements=elements or L_FRAME["elements"])
    t_setup = time.perf_counter()
    m = _Model(import_exudyn(fast))
    a = m.chain((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), d)
    b = m.chain((d["length"], 0.0, 0.0), (0.0, 1.0, 0.0), d)
    m.clamp(a[0], (1.0, 0.0, 0.0))
    m.rigid_angle(a[-1], b[0])
    m.force(b[-1], list(force))
    setup = time.perf_counter() - t_setup
    r = _solve_dynamic(
        m,
        {"tip": b[-1], "joint": a[-1]},
        t_end,
        h,
        rho_inf,
        output_times,
        compute_initial_accelerations,
        newton,
        verbose,
    )
    r["setup_time_s"] = setup
    return r


def chain_rotation() -> np.ndarray:
    """The rotation that takes the stepped beam's plane into space: ancf.geometry.rotation_about((1, 2, 3), 1.1)
    (Rodrigues' formula, here without importing ancf)."""
    n = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    K = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    return np.eye(3) + math.sin(1.1) * K + (1.0 - math.cos(1.1)) * (K @ K)


def run_stepped_beam(
    elements_per_member: int,
    method: str = "transformation",
    rotation=None,
    t_end: float = 2.5,
    h: float = 0.01,
    rho_inf: float = 0.8,
    output_times=(2.5,),
    compute_initial_accelerations: bool = False,
    newton=NEWTON,
    fast: bool = True,
    verbose: int = 0,
) -> dict:
    """Case 4a: the stepped beam with ObjectANCFCable in the plane of `rotation` (default
    chain_rotation()). method "transformation": one node at B shared by AB and BC (they are collinear
    with the same slope, so ancf's map of shared coordinates is one NodePointSlope1); "constraint": a
    node of each member at B, positions tied, slopes kept parallel (slopes_parallel, two user-function
    rows). By default from a0 = 0, as exudyn_stepped_beam.py (its consistent start diverges in the
    first step from 512 elements per member at h = 0.01 s). Returns the positions of "tip" (C) and "B"."""
    R = chain_rotation() if rotation is None else np.asarray(rotation, float)
    ex = R[:, 0]
    n = int(elements_per_member)
    ab = dict(length=SB.L_AB, width=SB.WIDTH, height=SB.H1, E=SB.E_MOD, density=SB.RHO, elements=n)
    bc = dict(ab, length=SB.L_BC, height=STEPPED_H2)
    t_setup = time.perf_counter()
    m = _Model(import_exudyn(fast))
    a = m.chain((0.0, 0.0, 0.0), ex, ab)
    if method == "transformation":
        b = m.chain(SB.L_AB * ex, ex, bc, node0=a[-1])
    elif method == "constraint":
        b = m.chain(SB.L_AB * ex, ex, bc)
        m.slopes_parallel(a[-1], b[0])
    else:
        raise ValueError("method must be 'transformation' or 'constraint'")
    m.fix(a[0], (0, 1, 2))
    m.gravity(R @ np.array([0.0, -SB.GRAVITY, 0.0]))
    setup = time.perf_counter() - t_setup
    r = _solve_dynamic(
        m, {"tip": b[-1], "B": a[-1]}, t_end, h, rho_inf, output_times, compute_initial_accelerations, newton, verbose
    )
    r["setup_time_s"] = setup
    return r


def run_folded3d(
    elements_per_member: int,
    joint: str = "rigid",
    t_end: float = 0.5,
    h: float = 1e-3,
    rho_inf: float = 0.8,
    output_times=(0.5,),
    compute_initial_accelerations: bool = True,
    newton=NEWTON,
    fast: bool = True,
    verbose: int = 0,
) -> dict:
    """Case 4b: the chain folded in space (a along x, b along y, c along z), pinned at the origin,
    falling under FOLDED3D_GRAVITY. joint "rigid": ancf's method C, a node of each member at each
    joint, positions tied and the ANGLE row by a Python user function (rigid_angle); "hinge": the
    positions tied only (three CoordinateConstraints, no user function). Returns the positions of
    "tip" (the end of c) and the joints "J1", "J2"."""
    d = dict(FOLDED3D, elements=int(elements_per_member))
    t_setup = time.perf_counter()
    m = _Model(import_exudyn(fast))
    start = np.zeros(3)
    members = []
    for direction in FOLDED3D_DIRECTIONS:
        members.append(m.chain(start, direction, d))
        start = start + d["length"] * np.asarray(direction, float)
    for left, right in zip(members, members[1:]):
        if joint == "rigid":
            m.rigid_angle(left[-1], right[0])
        elif joint == "hinge":
            m.tie_positions(left[-1], right[0])
        else:
            raise ValueError("joint must be 'rigid' or 'hinge'")
    m.fix(members[0][0], (0, 1, 2))
    m.gravity(FOLDED3D_GRAVITY)
    setup = time.perf_counter() - t_setup
    nodes = {"tip": members[-1][-1], "J1": members[0][-1], "J2": members[1][-1]}
    r = _solve_dynamic(m, nodes, t_end, h, rho_inf, output_times, compute_initial_accelerations, newton, verbose)
    r["setup_time_s"] = setup
    return r


def main(argv=None):
    ap = argparse.ArgumentParser(description="The Exudyn 3D cable cases alone (compare_cable3d.py runs both codes).")
    ap.add_argument("--k", type=float, nargs="+", default=[1.0, 60.0], help="load factors of the cantilever")
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--h", type=float, default=1e-3)
    a = ap.parse_args(argv)
    exu = import_exudyn()
    print(f"Exudyn {exu.config.Version()} ({exudyn_module_name()}; set up for {EXUDYN_VERSION})")
    for k in a.k:
        r = run_cantilever(k)
        print(f"cantilever k = {k:g}: ok {r['ok']}, tip {r['tip']}, {r['solve_wall_time_s']:.3f} s")
    r = run_l_frame(10.0)
    print(f"L static, k = 10: ok {r['ok']}, tip {r.get('tip')}, cos at the joint {r.get('joint_cos')}")
    r = run_l_frame_dynamic([10.0 * f for f in L_FORCE])
    print(f"L dynamic, k = 10: ok {r['ok']} ({r['error']}), {r['solve_wall_time_s']:.3f} s")
    print(f"  tip {r['positions']['tip']}")
    times = tuple(t for t in (0.25, 0.5, 0.75, 1.0) if t <= a.t_end + 1e-12)
    r = run_pendulum(a.t_end, a.h, output_times=times)
    print(f"pendulum: ok {r['ok']} ({r['error']}), {r['solve_wall_time_s']:.3f} s, {r['newton_iterations']} iterations")
    for t, p in r["tips"].items():
        print(f"  t = {t:g}: tip {p}")


if __name__ == "__main__":
    main()
