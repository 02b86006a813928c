"""Exudyn reference / side-by-side benchmark: the planar "stepped straight beam".

Two collinear members along +x, starting at A = (0, 0):
    AB: length 0.9 m, height H1 = 0.008 m
    BC: length 0.9 m, height H2 (0.004, 0.002, 0.001)
    width b = 0.0325 m, rho = 2766 kg/m^3, E = 6.895e9 Pa, A = b H, I = b H^3 / 12.
The beam starts at rest, undeformed and straight, and falls under gravity
(9.81 m/s^2 in -y).  A is pinned (position fixed, slope free), B is a rigid joint,
C is free.

Exudyn model (needs ``pip install exudyn==1.13.6`` -- NOT a dependency of ``ancf``):

* ``ObjectANCFCable2D`` (gradient-deficient planar ANCF cable, Hermite-cubic,
  two ``NodePoint2DSlope1`` nodes with coordinates [x, y, x', y']).
  Exudyn's element uses  eps = |r'| - 1  (not Green-Lagrange) and the material
  curvature  K = (r' x r'')_z / |r'|^2.  Quadrature (per Exudyn docs):
    useReducedOrderIntegration = 0: axial 5-pt Gauss (order 9), bending 3-pt Gauss (order 5)
    useReducedOrderIntegration = 1: axial 4-pt Gauss (order 7), bending 2-pt Gauss (order 3)
    useReducedOrderIntegration = 2: axial 3-pt Lobatto (0, L/2, L), bending 2-pt Gauss
  Mass matrix: 4-pt Gauss (exact, consistent).
* pin at A: two ``CoordinateConstraint`` (node A coordinates x, y to ground).
* rigid joint at B:
    method="transformation": both members share the node at B (single slope,
                            so the axial strain is forced continuous across B).
    method="constraint":   each member has its own node at B;
        - position: two ``CoordinateConstraint`` (x_L = x_R, y_L = y_R), and
        - slope direction: ``ObjectJointGeneric`` between two ``MarkerBodyRigid``
          (end of last AB element, start of first BC element) with
          constrainedAxes=[0,0,0,0,0,1]; its index-3 equation is
          t_x0 . t_y1 = 0 with t = r'/|r'| (tangent), n = e_z x t, i.e.
          (r'_L x r'_R)_z / (|r'_L| |r'_R|) = 0: slopes parallel, lengths free.
        (joint_variant="generic" instead puts the position into the same
         JointGeneric, constrainedAxes=[1,1,0,0,0,1].)
* gravity: ``LoadMassProportional`` on a ``MarkerBodyMass`` of every element.
* solver: implicit generalized-alpha (Arnold/Bruls), index 3, fixed step,
  sparse LU (EigenSparse), full Newton by default.

Usage:  /work/exu-venv/bin/python benchmarks/exudyn_stepped_beam.py [--study]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings

import numpy as np

# ---- problem data (SI) -----------------------------------------------------
L_AB = 0.9
L_BC = 0.9
WIDTH = 0.0325
H1 = 0.008
RHO = 2766.0
E_MOD = 6.895e9
GRAVITY = 9.81


def _section(H):
    A = WIDTH * H
    I = WIDTH * H**3 / 12.0
    return RHO * A, E_MOD * A, E_MOD * I


def run_exudyn(
    elements_per_member: int,
    H2: float = 0.004,
    method: str = "constraint",
    t_end: float = 2.5,
    h: float = 0.01,
    rho_inf: float = 0.8,
    newton_tol: float = 1e-8,
    output_times=(0.6,),
    reduced_integration=True,
    newton_abs_tol: float = 1e-8,
    newton_max_iter: int = 25,
    modified_newton: bool = False,
    adaptive_step: bool = False,
    joint_variant: str = "coord+generic",
    linear_solver: str = "sparse",
    n_threads: int = 1,
    compute_initial_accelerations: bool = False,
    newton_residual_mode: int = 1,
    verbose: int = 0,
) -> dict:
    """Build the stepped straight beam in Exudyn, simulate it, return results.

    reduced_integration: True/1 -> useReducedOrderIntegration=1, False/0 -> 0,
        2 -> 2 (Lobatto axial).
    newton_tol: Exudyn newton.relativeTolerance; newton_abs_tol: absoluteTolerance.
        newton_residual_mode=0 (Exudyn default): stop when ||R||_2/||R_0||_2 <= relTol
            OR ||R||_2 <= absTol, R = [M a - f + C_q^T lambda ; C(q)] (unscaled, mixed N/m),
            R_0 = residual of the step predictor (raised to ||R_1|| if that is larger).
            Its round-off floor grows with the mesh (~1e-7 N at 32, ~5e-6 N at 512,
            ~4e-5 N at 2048 el./member), so relTol=1e-8 is unreachable for fine meshes.
        newton_residual_mode=1 (default here): the same test applied to the ODE2 Newton
            increment: ||dq_k||_2 <= relTol*||dq_1||_2 OR ||dq_k||_2 <= absTol
            (relTol = absTol = 1e-8; dq in m and dimensionless slope units).
    compute_initial_accelerations: Exudyn computeInitialAccelerations.  True
        (consistent a0 of the pinned DAE) diverges in step 1 for >= 512 el./member at
        h=0.01 (a0 has a one-element boundary layer at the pin); False: a0 = 0
        (default here), which shifts the response by O(h) in time (tip x at 0.6 s:
        0.1632 vs 0.1301 with consistent a0, 32 el./member).
    adaptive_step=False: a Newton failure stops the run (reported in the result);
        True lets Exudyn halve the step (then n_steps may exceed t_end/h).
    """
    import exudyn as exu
    from exudyn.itemInterface import (
        LoadMassProportional,
        MarkerBodyMass,
        MarkerBodyRigid,
        MarkerNodeCoordinate,
        NodePoint2DSlope1,
        NodePointGround,
        ObjectANCFCable2D,
        ObjectConnectorCoordinate,
        ObjectGround,
        ObjectJointGeneric,
        SensorBody,
        SensorNode,
    )

    if method not in ("constraint", "transformation"):
        raise ValueError("method must be 'constraint' or 'transformation'")
    ri = int(reduced_integration)
    n = int(elements_per_member)

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()

    def add_node(x):
        return mbs.AddNode(
            NodePoint2DSlope1(
                referenceCoordinates=[x, 0.0, 1.0, 0.0],
                initialCoordinates=[0.0, 0.0, 0.0, 0.0],
                initialVelocities=[0.0, 0.0, 0.0, 0.0],
            )
        )

    # --- nodes
    le1, le2 = L_AB / n, L_BC / n
    nodes_AB = [add_node(i * le1) for i in range(n + 1)]
    if method == "transformation":
        nodes_BC = [nodes_AB[-1]] + [add_node(L_AB + (i + 1) * le2) for i in range(n)]
    else:
        nodes_BC = [add_node(L_AB)] + [add_node(L_AB + (i + 1) * le2) for i in range(n)]

    # --- elements
    rhoA1, EA1, EI1 = _section(H1)
    rhoA2, EA2, EI2 = _section(H2)
    els_AB, els_BC = [], []
    for i in range(n):
        els_AB.append(
            mbs.AddObject(
                ObjectANCFCable2D(
                    nodeNumbers=[nodes_AB[i], nodes_AB[i + 1]],
                    length=le1,
                    massPerLength=rhoA1,
                    axialStiffness=EA1,
                    bendingStiffness=EI1,
                    useReducedOrderIntegration=ri,
                    visualization={"show": False, "drawHeight": H1, "color": [-1.0, -1.0, -1.0, -1.0]},
                )
            )
        )
    for i in range(n):
        els_BC.append(
            mbs.AddObject(
                ObjectANCFCable2D(
                    nodeNumbers=[nodes_BC[i], nodes_BC[i + 1]],
                    length=le2,
                    massPerLength=rhoA2,
                    axialStiffness=EA2,
                    bendingStiffness=EI2,
                    useReducedOrderIntegration=ri,
                    visualization={"show": False, "drawHeight": H2, "color": [-1.0, -1.0, -1.0, -1.0]},
                )
            )
        )

    # --- gravity
    for e in els_AB + els_BC:
        mm = mbs.AddMarker(MarkerBodyMass(bodyNumber=e))
        mbs.AddLoad(LoadMassProportional(markerNumber=mm, loadVector=[0.0, -GRAVITY, 0.0]))

    # --- pin at A
    mbs.AddObject(ObjectGround(referencePosition=[0, 0, 0]))
    nGround = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    mG = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nGround, coordinate=0))
    for c in (0, 1):
        mA = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes_AB[0], coordinate=c))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mG, mA]))

    # --- rigid joint at B
    if method == "constraint":
        nL, nR = nodes_AB[-1], nodes_BC[0]
        mL = mbs.AddMarker(MarkerBodyRigid(bodyNumber=els_AB[-1], localPosition=[le1, 0, 0]))
        mR = mbs.AddMarker(MarkerBodyRigid(bodyNumber=els_BC[0], localPosition=[0, 0, 0]))
        if joint_variant == "coord+generic":
            for c in (0, 1):
                m0 = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nL, coordinate=c))
                m1 = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nR, coordinate=c))
                mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[m0, m1]))
            axes = [0, 0, 0, 0, 0, 1]
        elif joint_variant == "generic":
            axes = [1, 1, 0, 0, 0, 1]
        else:
            raise ValueError("joint_variant must be 'coord+generic' or 'generic'")
        mbs.AddObject(
            ObjectJointGeneric(
                markerNumbers=[mL, mR],
                constrainedAxes=axes,
                visualization={
                    "show": False,
                    "axesRadius": 0.001,
                    "axesLength": 0.01,
                    "color": [-1.0, -1.0, -1.0, -1.0],
                },
            )
        )
    else:
        nL = nR = nodes_AB[-1]

    # --- sensors (stored internally, evaluated every step; tiny cost)
    OV = exu.OutputVariableType
    sens = {
        "tip": mbs.AddSensor(
            SensorNode(nodeNumber=nodes_BC[-1], outputVariableType=OV.Position, storeInternal=True, writeToFile=False)
        ),
        "epsL": mbs.AddSensor(
            SensorBody(
                bodyNumber=els_AB[-1],
                localPosition=[le1, 0, 0],
                outputVariableType=OV.StrainLocal,
                storeInternal=True,
                writeToFile=False,
            )
        ),
        "epsR": mbs.AddSensor(
            SensorBody(
                bodyNumber=els_BC[0],
                localPosition=[0, 0, 0],
                outputVariableType=OV.StrainLocal,
                storeInternal=True,
                writeToFile=False,
            )
        ),
        "qL": mbs.AddSensor(
            SensorNode(nodeNumber=nL, outputVariableType=OV.Coordinates, storeInternal=True, writeToFile=False)
        ),
        "qR": mbs.AddSensor(
            SensorNode(nodeNumber=nR, outputVariableType=OV.Coordinates, storeInternal=True, writeToFile=False)
        ),
        "B": mbs.AddSensor(
            SensorNode(nodeNumber=nL, outputVariableType=OV.Position, storeInternal=True, writeToFile=False)
        ),
    }
    mbs.Assemble()
    n_ode2 = mbs.systemData.ODE2Size()
    n_ae = mbs.systemData.AEsize()

    # --- simulation settings
    n_steps = int(round(t_end / h))
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.solverType = exu.DynamicSolverType.GeneralizedAlpha
    ti.startTime = 0.0
    ti.endTime = t_end
    ti.numberOfSteps = n_steps
    ti.verboseMode = verbose
    ti.stepInformation = 0
    ti.adaptiveStep = adaptive_step
    ti.automaticStepSize = False
    ti.generalizedAlpha.spectralRadius = rho_inf
    ti.generalizedAlpha.useIndex2Constraints = False
    ti.generalizedAlpha.useNewmark = False
    ti.generalizedAlpha.computeInitialAccelerations = compute_initial_accelerations
    ti.generalizedAlpha.resetAccelerations = True  # used only if computeInitialAccelerations=False: a0 = 0
    ti.newton.useModifiedNewton = modified_newton
    ti.newton.relativeTolerance = newton_tol
    ti.newton.absoluteTolerance = newton_abs_tol
    ti.newton.maxIterations = newton_max_iter
    ti.newton.weightTolerancePerCoordinate = False
    ti.newton.residualMode = newton_residual_mode
    ti.newton.numericalDifferentiation.forODE2 = False  # analytic/AD Jacobian of cables
    ss.linearSolver.solverType = (
        exu.LinearSolverType.EigenSparse if linear_solver == "sparse" else exu.LinearSolverType.EXUdense
    )
    ss.parallel.numberOfThreads = n_threads
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = h * 0.999  # every step
    ss.show.computationTime = False
    ss.show.statistics = False

    ok = True
    err = None
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ok = bool(mbs.SolveDynamic(ss))
    except Exception as ex:  # Exudyn may raise on solver failure
        ok = False
        err = repr(ex)
    wall = time.perf_counter() - t0

    solver = mbs.sys.get("dynamicSolver", None)
    it = solver.it if solver is not None else None
    newton_its = int(it.newtonStepsCount) if it is not None else None
    jac_count = int(it.newtonJacobiCount) if it is not None else None
    t_reached = float(it.currentTime) if it is not None else None

    # --- extract sensor data
    data = {k: np.asarray(mbs.GetSensorStoredData(s)) for k, s in sens.items()}
    times = data["tip"][:, 0]

    refL = np.asarray(mbs.GetNodeParameter(nL, "referenceCoordinates"), float)
    refR = np.asarray(mbs.GetNodeParameter(nR, "referenceCoordinates"), float)

    def at(t):
        k = int(np.argmin(np.abs(times - t)))
        if abs(times[k] - t) > 0.25 * h:
            return None
        qL = data["qL"][k, 1:5] + refL
        qR = data["qR"][k, 1:5] + refR
        sL, sR = qL[2:4], qR[2:4]
        nsL, nsR = np.linalg.norm(sL), np.linalg.norm(sR)
        epsL, epsR = float(data["epsL"][k, 1]), float(data["epsR"][k, 1])
        return {
            "t": float(times[k]),
            "tip": data["tip"][k, 1:3].tolist(),
            "B": data["B"][k, 1:3].tolist(),
            "strain_left": epsL,  # Exudyn StrainLocal = |r'|-1 at end of last AB element
            "strain_right": epsR,  # at start of first BC element
            "strain_ratio_right_over_left": (epsR / epsL) if epsL != 0 else float("nan"),
            # own cross-check from the node slope coordinates
            "strain_left_nodes_GL": 0.5 * (nsL**2 - 1.0),
            "strain_right_nodes_GL": 0.5 * (nsR**2 - 1.0),
            "strain_left_nodes_biot": nsL - 1.0,
            "strain_right_nodes_biot": nsR - 1.0,
            "joint_angle_gap": float(math.atan2(sL[0] * sR[1] - sL[1] * sR[0], sL @ sR)),
            "joint_pos_gap": float(np.linalg.norm(qL[:2] - qR[:2])),
            "slope_angle_B_deg": float(math.degrees(math.atan2(sL[1], sL[0]))),
        }

    outputs = {float(t): at(float(t)) for t in output_times}
    final = at(t_end)

    res = {
        "ok": ok and (final is not None),
        "error": err,
        "t_reached": t_reached,
        "solve_wall_time_s": wall,
        "n_steps_requested": n_steps,
        "n_steps_done": int(round((times[-1] - 0.0) / h)) if len(times) else 0,
        "newton_iterations": newton_its,
        "jacobian_evaluations": jac_count,
        "time_per_newton_iteration_s": (wall / newton_its) if newton_its else None,
        "tip_end": final["tip"] if final else None,
        "outputs": outputs,
        "final": final,
        "n_ode2": n_ode2,
        "n_ae": n_ae,
        "exudyn_version": exu.config.Version() if hasattr(exu, "config") else exu.__version__,
        "settings": {
            "elements_per_member": n,
            "H2": H2,
            "method": method,
            "joint_variant": (joint_variant if method == "constraint" else "shared node"),
            "t_end": t_end,
            "h": h,
            "rho_inf": rho_inf,
            "alphaM": getattr(solver, "alphaM", None),
            "alphaF": getattr(solver, "alphaF", None),
            "newmarkBeta": getattr(solver, "newmarkBeta", None),
            "newmarkGamma": getattr(solver, "newmarkGamma", None),
            "newton_rel_tol": newton_tol,
            "newton_abs_tol": newton_abs_tol,
            "newton_max_iter": newton_max_iter,
            "modified_newton": modified_newton,
            "adaptive_step": adaptive_step,
            "index": 3,
            "useReducedOrderIntegration": ri,
            "linear_solver": linear_solver,
            "n_threads": n_threads,
            "computeInitialAccelerations": compute_initial_accelerations,
            "newton_residual_mode": newton_residual_mode,
        },
    }
    return res


# ---------------------------------------------------------------------------
def _fmt(x, f="{:.6g}"):
    return "-" if x is None else f.format(x)


def _row_perf(r):
    s = r["settings"]
    return (
        f"{s['method']:<14} {s['elements_per_member']:>5} {r['n_ode2']:>6} "
        f"{_fmt(r['solve_wall_time_s'], '{:8.3f}')} {r['n_steps_done']:>5} "
        f"{_fmt(r['newton_iterations'], '{:6d}')} "
        f"{_fmt(r['time_per_newton_iteration_s'] and 1e3 * r['time_per_newton_iteration_s'], '{:8.3f}')} "
        f"{'ok' if r['ok'] else 'FAIL t=' + _fmt(r['t_reached'])}"
    )


def _row_study(r, t_out=0.6):
    s = r["settings"]
    o = r["outputs"].get(t_out)
    f = r["final"]
    if o is None:
        return f"{s['method']:<14} {s['H2']:<6} {s['elements_per_member']:>4}  FAILED at t={_fmt(r['t_reached'])}"
    return (
        f"{s['method']:<14} {s['H2']:<6} {s['elements_per_member']:>4} "
        f"{o['strain_left']:+.5e} {o['strain_right']:+.5e} {o['strain_ratio_right_over_left']:7.4f} "
        f"({o['tip'][0]:+.5f},{o['tip'][1]:+.5f}) "
        + (f"({f['tip'][0]:+.5f},{f['tip'][1]:+.5f})" if f else f"FAIL t={_fmt(r['t_reached'])}")
        + f"  it={r['newton_iterations']}"
    )


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="*", default=[32, 512, 2048])
    ap.add_argument("--methods", nargs="*", default=["constraint", "transformation"])
    ap.add_argument("--H2", type=float, default=0.004)
    ap.add_argument(
        "--study", action="store_true", help="joint-strain study: 4/8/32 el. per member x H2 in 0.004/0.002/0.001"
    )
    ap.add_argument("--modified-newton", action="store_true")
    ap.add_argument("--reduced", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--h", type=float, default=0.01)
    ap.add_argument("--t-end", type=float, default=2.5)
    ap.add_argument("--max-iter", type=int, default=25)
    ap.add_argument("--adaptive", action="store_true", help="allow Exudyn step halving on failure")
    ap.add_argument("--init-acc", type=int, default=0, help="1: Exudyn computeInitialAccelerations=True; 0: a0 = 0")
    ap.add_argument("--mode", type=int, default=1, help="Exudyn newton.residualMode (0 residual, 1 increment)")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-8)
    a = ap.parse_args(argv)

    import exudyn as exu

    print(f"Exudyn {exu.config.Version()}, python {sys.version.split()[0]}")
    kw = dict(
        compute_initial_accelerations=bool(a.init_acc),
        newton_residual_mode=a.mode,
        newton_tol=a.rtol,
        newton_abs_tol=a.atol,
    )
    print(
        f"h={a.h} t_end={a.t_end} rho_inf=0.8 maxIter={a.max_iter} adaptive={a.adaptive} "
        f"modifiedNewton={a.modified_newton} useReducedOrderIntegration={a.reduced} {kw}"
    )
    if a.study:
        print("method         H2     n/m  eps_L(0.6)   eps_R(0.6)   R/L     tip(0.6)              tip(2.5)")
        for H2 in (0.004, 0.002, 0.001):
            for m in a.methods:
                for n in (4, 8, 32):
                    r = run_exudyn(
                        n,
                        H2=H2,
                        method=m,
                        reduced_integration=a.reduced,
                        modified_newton=a.modified_newton,
                        n_threads=a.threads,
                        h=a.h,
                        t_end=a.t_end,
                        newton_max_iter=a.max_iter,
                        adaptive_step=a.adaptive,
                        **kw,
                    )
                    print(_row_study(r), flush=True)
        return
    print("method         n/m   nODE2  solve[s] steps  N-its  ms/iter  status")
    for m in a.methods:
        for n in a.sizes:
            r = run_exudyn(
                n,
                H2=a.H2,
                method=m,
                reduced_integration=a.reduced,
                modified_newton=a.modified_newton,
                n_threads=a.threads,
                h=a.h,
                t_end=a.t_end,
                newton_max_iter=a.max_iter,
                adaptive_step=a.adaptive,
                **kw,
            )
            print(_row_perf(r), flush=True)
            print("      " + _row_study(r), flush=True)


if __name__ == "__main__":
    main()
