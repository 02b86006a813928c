"""ancf against Exudyn 1.13.6 on cables in space (ancf.Structure(dimension=3)), the same models.

Cases (the Exudyn models and their data: benchmarks/exudyn_cable3d.py):

1. static cantilever, L = 1, 8 elements, 10 mm square steel section, clamped at the origin along
   +x, tip force k (0, 0.6, -1.0) N: k = 1 (small; also against Euler-Bernoulli F L^3 / (3 EI))
   and k = 60 (tip displacement about 14 % of L), 10 load steps.
2. the spinning, falling pendulum after Gerstmayr & Shabana (2006), in space: f = 5, A = 1e-5 f^2,
   rho = 8000 / f^2, E = 1e8 / f^4, square section, L = 1, 16 elements, pinned at the origin,
   initially along +x turning at 4 rad/s about z, gravity (0, 0, -9.81); generalized-alpha
   rho_inf = 0.8, h = 1e-3 s, 1 s; tip (x, y, z) at 0.25, 0.5, 0.75, 1 s; ancf's energy balance.
3. an L of two cables at a rigid right angle (ancf joint_method="constraint"), clamped at the
   origin, a along +x, b from (1, 0, 0) along +y, 8 elements each, steel 10 mm square. A cable
   has no torsion, so the L is a mechanism whatever the load: b turns freely about the x axis
   (a's axis), and the tangent stiffness is singular in the undeformed state. Statics: ancf
   refuses (SolverError, "a mechanism"); Exudyn's LU passes the zero pivot and returns the in-plane
   solution (printed, not compared). Dynamics (the mass makes the matrix regular): from rest under
   a constant in-plane tip force k (1, -0.5, 0) N, k = 10, and an out-of-plane one (0, 0, -0.1) N
   (the mechanism, a rigid turn of b about x, plus bending), 0.5 s at h = 1e-3 s, no gravity.

4. chains in space (--chains), speed and agreement side by side, generalized-alpha rho_inf = 0.8 at a
   fixed step, Newton as compare_exudyn.py (ancf rtol 1e-8, xtol 1e-10; Exudyn the increment, 1e-10):
   a. the reference study's stepped beam (ancf.studies.benchmarks.stepped_beam("...", 0.004, n),
      n = 32 and 512 elements per member, 64 and 1024 in all) made spatial by
      Structure.in_space(rotation_about((1, 2, 3), 1.1)), gravity turned alike; 2.5 s at h = 0.01 s,
      compare_exudyn.py's span and step. Joint at B by method T (both codes: the two collinear
      members with the same slope share one node, in Exudyn one NodePointSlope1 of both cables)
      and method C (ancf: r'_BC - mu r'_AB = 0 with a length ratio mu; Exudyn: a node per member,
      positions tied by 3 CoordinateConstraints and the slopes kept parallel by two rows of
      r'_AB x r'_BC = 0, a Python user-function ObjectConnectorCoordinateVector -- same solutions).
      Exudyn starts from a0 = 0 as in compare_exudyn.py (its consistent start diverges in the first
      step at 512 per member here too), which moves the tip by 2.7e-3 m at 2.5 s (3.3e-2 m at 0.6 s,
      where the beam falls fast); the "same start" rows (Exudyn consistent, 32 per member) agree to
      3e-10 m.
   b. a chain folded in space: members along x, y, z (0.25 m each, the folded beam's 20 mm square,
      E = 0.1 GPa, 7000 kg/m^3), pinned at the origin, gravity (0, 0, -9.81), 0.5 s at h = 1e-3 s,
      8 and 128 elements per member, both codes from consistent accelerations. "rigid": ancf method
      C (one ANGLE row per kink), Exudyn the same row by a Python user function (as the L of case
      3); "hinge" (fair to Exudyn, no user function): the positions only, ancf one shared position,
      Exudyn two nodes tied by 3 CoordinateConstraints. The user functions cost Exudyn at least
      13 % of its solve at 8 per member, 1 % at 128 (time inside them; the table prints it), so
      they do not make the ratio. The codes' gap grows from round-off (1e-14 m after 0.01 s) as the
      chains whip; at 0.3 s it falls as 1/E^2 when E is raised (measured on the hinge: 2.1e-7,
      2.2e-9, 2.0e-11 m for E x 1, 10, 100), the strain measures' eps^2/2 difference, not the
      Newton tests (tighter ones move neither code).
   Printed: ancf's tip, |tip_ancf - tip_exudyn| at the end and at a mid time, both solve times and
   the ratio Exudyn/ancf, Newton iterations and time per iteration of each code.

Both codes use the "lobatto" rule (Exudyn useReducedOrderIntegration=2) and consistent initial
accelerations; the strain measures differ (ancf (|r'|^2 - 1)/2, Exudyn |r'| - 1), so the codes
agree to the order of the strain, not to round-off. Timed: ancf solve_static / solve_dynamic on a
fresh System after a warm-up run (Numba compiled or loaded from its cache), median of repeats;
Exudyn SolveStatic / SolveDynamic (building and Assemble are setup, not timed).

    python benchmarks/compare_cable3d.py            # all cases (about two minutes after compilation)
    python benchmarks/compare_cable3d.py --no-l     # cases 1, 2 and 4
    python benchmarks/compare_cable3d.py --chains   # case 4 alone (about 40 s)
    python benchmarks/compare_cable3d.py --no-chains --no-l   # cases 1 and 2
    python benchmarks/compare_cable3d.py --stiffness-check   # also: the pendulum's gap against E
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import exudyn_cable3d as X  # noqa: E402
from exudyn_stepped_beam import EXUDYN_VERSION, import_exudyn  # noqa: E402

RHO_INF = 0.8
ANCF_NEWTON = dict(rtol=1e-8, xtol=1e-10)  # as benchmarks/compare_exudyn.py
LOAD_STEPS = 10
PENDULUM_T_END, PENDULUM_H = 1.0, 1e-3
PENDULUM_TIMES = (0.25, 0.5, 0.75, 1.0)
CANTILEVER_K = (1.0, 60.0)
L_K = 10.0
L_OUT_OF_PLANE = (0.0, 0.0, -0.1)  # N at the tip of the L: drives the mechanism
L_T_END, L_H = 0.5, 1e-3
L_TIMES = (0.1, 0.2, 0.3, 0.4, 0.5)
# 4. chains in space (--chains): the stepped beam as compare_exudyn.py's chains (2.5 s at h = 0.01 s), and
# the chain folded along x, y, z (0.5 s at h = 1e-3 s); sizes in elements per member, repeats by size
CHAIN_T_END, CHAIN_H = 2.5, 0.01
CHAIN_SIZES = (32, 512)
CHAIN_METHODS = ("transformation", "constraint")
FOLDED_T_END, FOLDED_H = 0.5, 1e-3
FOLDED_TIMES = (0.3, 0.5)
FOLDED_SIZES = (8, 128)
FOLDED_JOINTS = (("constraint", "rigid"), ("hinge", "hinge"))  # (ancf joint_method, Exudyn joint)
CHAIN_REPEATS = {8: (3, 3), 32: (3, 3), 128: (2, 1), 512: (2, 1)}  # (ancf, Exudyn) timed runs


# --- ancf's models --------------------------------------------------------------------------------
def _member(s, name, start, end, d):
    s.add_member(
        name, start, end, elements=d["elements"], width=d["width"], height=d["height"], E=d["E"], density=d["density"]
    )


def cantilever(k: float):
    import ancf

    d = X.CANTILEVER
    s = ancf.Structure(dimension=3)
    _member(s, "a", (0.0, 0.0, 0.0), (d["length"], 0.0, 0.0), d)
    s.add_support((0.0, 0.0, 0.0), "clamped")
    s.add_point_load((d["length"], 0.0, 0.0), tuple(k * f for f in X.CANTILEVER_FORCE))
    return s


def pendulum():
    import ancf

    d = X.PENDULUM
    s = ancf.Structure(dimension=3)
    _member(s, "a", (0.0, 0.0, 0.0), (d["length"], 0.0, 0.0), d)
    s.add_support((0.0, 0.0, 0.0), "pinned")
    s.set_gravity(X.GRAVITY)
    return s


def l_frame(force):
    import ancf

    d = X.L_FRAME
    s = ancf.Structure(dimension=3, joint_method="constraint")
    _member(s, "a", (0.0, 0.0, 0.0), (d["length"], 0.0, 0.0), d)
    _member(s, "b", (d["length"], 0.0, 0.0), (d["length"], d["length"], 0.0), d)
    s.add_support((0.0, 0.0, 0.0), "clamped")
    s.add_point_load((d["length"], d["length"], 0.0), tuple(force))
    return s


def ancf_static(structure, points, repeats: int) -> dict:
    """Median time of solve_static on a fresh System; positions of the mesh nodes at the points."""
    import ancf

    times, out = [], None
    for _ in range(repeats):
        system = ancf.System(structure, "lobatto")
        t0 = time.perf_counter()
        try:
            st = ancf.solve_static(system, load_steps=LOAD_STEPS)
        except ancf.SolverError as err:
            return {"ok": False, "error": f"{type(err).__name__}: {err}", "solve_wall_time_s": time.perf_counter() - t0}
        times.append(time.perf_counter() - t0)
        out = {
            "ok": True,
            "positions": [[float(v) for v in ancf.point_position(system, st.q, p)] for p in points],
            "newton_iterations": int(np.sum(st.newton_iterations)),
            "n_unknowns": system.N,
        }
    out["solve_wall_time_s"] = statistics.median(times)
    return out


def ancf_pendulum(repeats: int, t_end=PENDULUM_T_END, h=PENDULUM_H, every=0.05, rho_inf=RHO_INF) -> dict:
    """The pendulum in ancf; outputs every `every` s from t = 0 (output_times records t = 0 only if asked)."""
    import ancf

    times = sorted(set(PENDULUM_TIMES) | {round(every * i, 10) for i in range(0, int(round(t_end / every)) + 1)})
    times = [t for t in times if t <= t_end + 1e-12]
    walls, out = [], None
    for _ in range(repeats):
        system = ancf.System(pendulum(), "lobatto")
        v0 = ancf.rigid_velocity(system, angular_velocity=X.PENDULUM_OMEGA)
        t0 = time.perf_counter()
        tr = ancf.solve_dynamic(
            system,
            t_end,
            h,
            ancf.GeneralizedAlpha(rho_inf=rho_inf),
            ancf.Newton(**ANCF_NEWTON),
            output_times=times,
            initial=(system.q0, v0),
        )
        walls.append(time.perf_counter() - t0)
        tip = (X.PENDULUM["length"], 0.0, 0.0)
        E = tr.total_energy
        out = {
            "ok": bool(tr.completed),
            "message": tr.message,
            "tips": {
                float(t): [float(x) for x in ancf.point_position(system, tr.q[tr.index(t)], tip)]
                for t in PENDULUM_TIMES
                if t <= t_end + 1e-12
            },
            "t": tr.t.tolist(),
            "energy": E.tolist(),
            "kinetic0": float(tr.kinetic[0]),
            "newton_iterations": int(tr.n_iterations_all),
            "n_steps": int(tr.n_steps),
            "halvings": int(tr.n_step_reductions),
            "n_unknowns": system.N,
            "max_constraint_residual": float(np.max(tr.constraint_residual)),
            "v0_check": _rigid_velocity_check(system, v0),
        }
    out["solve_wall_time_s"] = statistics.median(walls)
    return out


def ancf_l_dynamic(force, repeats: int, t_end=L_T_END, h=L_H, times=L_TIMES) -> dict:
    import ancf

    tip = (X.L_FRAME["length"], X.L_FRAME["length"], 0.0)
    joint = (X.L_FRAME["length"], 0.0, 0.0)
    times = [0.0] + [t for t in times if t <= t_end + 1e-12]
    walls, out = [], None
    for _ in range(repeats):
        system = ancf.System(l_frame(force), "lobatto")
        t0 = time.perf_counter()
        try:
            tr = ancf.solve_dynamic(
                system, t_end, h, ancf.GeneralizedAlpha(rho_inf=RHO_INF), ancf.Newton(**ANCF_NEWTON), output_times=times
            )
        except ancf.SolverError as err:
            return {"ok": False, "error": f"{type(err).__name__}: {err}", "solve_wall_time_s": time.perf_counter() - t0}
        walls.append(time.perf_counter() - t0)
        out = {
            "ok": bool(tr.completed),
            "error": tr.message,
            "positions": {
                name: {float(t): [float(x) for x in ancf.point_position(system, tr.q[tr.index(t)], p)] for t in times}
                for name, p in (("tip", tip), ("joint", joint))
            },
            "newton_iterations": int(tr.n_iterations_all),
            "halvings": int(tr.n_step_reductions),
            "n_unknowns": system.N,
            "max_constraint_residual": float(np.max(tr.constraint_residual)),
            "energy": tr.total_energy.tolist(),
        }
    out["solve_wall_time_s"] = statistics.median(walls)
    return out


def _rigid_velocity_check(system, v0) -> float:
    """Largest deviation of the tip velocity from omega x r (rigid_velocity, reduced -> full)."""
    try:
        cmap = system.cmap
        nodes = system.mesh.find_nodes((X.PENDULUM["length"], 0.0, 0.0))
        block = cmap.position_block(nodes[0])
        tip_v = cmap.values(v0, [block])[..., 0, :3] - cmap.values(np.zeros_like(v0), [block])[..., 0, :3]
        return float(np.max(np.abs(tip_v - np.cross(X.PENDULUM_OMEGA, (X.PENDULUM["length"], 0.0, 0.0)))))
    except Exception:  # only a check: nan says it could not run
        return float("nan")


def warm_up():
    """Compile ancf's kernels (or load them): a short static and a short dynamic run, both kinds of
    structure; load Exudyn."""
    import ancf

    ancf.solve_static(ancf.System(cantilever(1.0), "lobatto"), load_steps=1)
    ancf_pendulum(1, t_end=0.01, h=PENDULUM_H, every=0.01)
    ancf_l_dynamic((1.0, 0.0, 0.0), 1, t_end=0.01, times=(0.01,))
    X.run_pendulum(0.01, PENDULUM_H, RHO_INF, (0.01,))
    X.run_cantilever(1.0, load_steps=1)


# --- 4. chains in space -----------------------------------------------------------------------------
def chain_rotation():
    import ancf

    return ancf.geometry.rotation_about((1.0, 2.0, 3.0), 1.1)


def stepped_3d(method: str, n: int):
    """The reference study's stepped beam (H2 = 0.004 m, n elements per member) in the plane turned by
    chain_rotation(), by Structure.in_space (gravity turned alike)."""
    from ancf.studies.benchmarks import stepped_beam

    return stepped_beam(method, X.STEPPED_H2, n).in_space(chain_rotation())


def folded_3d(method: str, n: int):
    """Members a, b, c along x, y, z (FOLDED3D), pinned at the origin, gravity FOLDED3D_GRAVITY;
    method "constraint" (rigid, method C) or "hinge" at both kinks."""
    import ancf

    d = dict(X.FOLDED3D, elements=n)
    s = ancf.Structure(dimension=3, joint_method=method)
    p = np.zeros(3)
    for name, direction in zip("abc", X.FOLDED3D_DIRECTIONS):
        q = p + d["length"] * np.asarray(direction, float)
        _member(s, name, tuple(p), tuple(q), d)
        p = q
    s.add_support((0.0, 0.0, 0.0), "pinned")
    s.set_gravity(X.FOLDED3D_GRAVITY)
    return s


def stepped_points():
    R = chain_rotation()
    return {"tip": tuple(R @ [X.SB.L_AB + X.SB.L_BC, 0.0, 0.0]), "B": tuple(R @ [X.SB.L_AB, 0.0, 0.0])}


def folded_points():
    L = X.FOLDED3D["length"]
    return {"tip": (L, L, L), "J1": (L, 0.0, 0.0), "J2": (L, L, 0.0)}


def ancf_chain(structure, points: dict, t_end: float, h: float, times, repeats: int) -> dict:
    """Median solve_dynamic time on a fresh System (generalized-alpha rho_inf = RHO_INF, ANCF_NEWTON,
    consistent initial accelerations), the positions of the named points at the output times."""
    import ancf

    times = sorted(set(times) | {t_end})
    walls, out = [], None
    for _ in range(repeats):
        system = ancf.System(structure, "lobatto")
        t0 = time.perf_counter()
        try:
            tr = ancf.solve_dynamic(
                system, t_end, h, ancf.GeneralizedAlpha(rho_inf=RHO_INF), ancf.Newton(**ANCF_NEWTON), output_times=times
            )
        except ancf.SolverError as err:
            return {"ok": False, "error": f"{type(err).__name__}: {err}", "solve_wall_time_s": time.perf_counter() - t0}
        walls.append(time.perf_counter() - t0)
        out = {
            "ok": bool(tr.completed),
            "error": tr.message,
            "positions": {
                name: {float(t): [float(x) for x in ancf.point_position(system, tr.q[tr.index(t)], p)] for t in times}
                for name, p in points.items()
            },
            "newton_iterations": int(tr.n_iterations_all),
            "halvings": int(tr.n_step_reductions),
            "n_unknowns": system.N,
            "max_constraint_residual": float(np.max(tr.constraint_residual)) if tr.constraint_residual.size else 0.0,
            "linear_solver": system.linear_solver().describe(),
        }
    out["solve_wall_time_s"] = statistics.median(walls)
    return out


def exudyn_chain(run, repeats: int, **kw) -> dict:
    """Median SolveDynamic time of `repeats` runs of the Exudyn model `run`; the last run's results."""
    rs = [run(**kw) for _ in range(repeats)]
    r = rs[-1]
    r["solve_wall_time_s"] = statistics.median(x["solve_wall_time_s"] for x in rs)
    r["callback_s"] = statistics.median(x["callback_s"] for x in rs)
    return r


def chain_warm_up():
    """Compile (or load) ancf's kernels of the chain cases: a few steps of each kind on a tiny mesh."""
    for method in CHAIN_METHODS:
        ancf_chain(stepped_3d(method, 4), stepped_points(), 0.05, CHAIN_H, (), 1)
    for method, _ in FOLDED_JOINTS:
        ancf_chain(folded_3d(method, 2), folded_points(), 0.01, FOLDED_H, (), 1)
    X.run_stepped_beam(4, "constraint", t_end=0.05, output_times=(0.05,))
    X.run_folded3d(2, "rigid", t_end=0.01, output_times=(0.01,))


def _pt(p):
    return "(" + ", ".join(f"{v:+.7f}" for v in p) + ")" if p is not None else "failed"


def chain_header():
    print(
        f"{'case':<26} {'n/m':>4} {'ancf N':>6} {'Exu N':>6} {'ancf tip (x, y, z) [m]':<33} "
        f"{'|d tip| [m]':>11} {'|d| mid':>9} {'ancf [s]':>8} {'Exu [s]':>8} {'Exu/ancf':>8} "
        f"{'its a/E':>11} {'ms/it a/E':>11} {'Exu py':>7}"
    )


def chain_row(case, n, pa, pb, t_end, t_mid=None, note=""):
    """One line: ancf's tip at t_end, |tip_ancf - tip_exudyn| at t_end and at t_mid, the solve
    times and their ratio, the Newton iterations, the time per iteration, and the share of
    Exudyn's solve spent inside the Python user functions (a lower bound)."""

    def tip(r, t):
        return r["positions"]["tip"].get(t) if r["ok"] else None

    a, b = tip(pa, t_end), tip(pb, t_end)
    d = math.dist(a, b) if a is not None and b is not None else float("nan")
    dm = float("nan")
    if t_mid is not None and tip(pa, t_mid) is not None and tip(pb, t_mid) is not None:
        dm = math.dist(tip(pa, t_mid), tip(pb, t_mid))
    ta, tb = pa["solve_wall_time_s"], pb["solve_wall_time_s"]
    ia, ib = pa.get("newton_iterations") or 0, pb.get("newton_iterations") or 0
    nb = f"{pb['n_ode2']}+{pb['n_ae']}"
    py = pb.get("callback_s", 0.0) / tb if tb else float("nan")
    print(
        f"{case:<26} {n:>4} {pa.get('n_unknowns', 0):>6} {nb:>6} {_pt(a):<33} {d:11.3e} {dm:9.2e} {ta:8.3f} "
        f"{tb:8.3f} {tb / ta:8.1f} {ia:>5}/{ib:<5} {1e3 * ta / max(ia, 1):5.3f}/{1e3 * tb / max(ib, 1):<5.3f} "
        f"{100 * py:6.1f}%{note}",
        flush=True,
    )
    return {
        "case": case,
        "n": n,
        "ancf_tip": a,
        "exudyn_tip": b,
        "diff": d,
        "diff_mid": dm,
        "ancf_s": ta,
        "exudyn_s": tb,
        "ratio": tb / ta,
        "ancf_its": ia,
        "exudyn_its": ib,
        "exudyn_python": py,
    }


def chains(a) -> list:
    """Case 4: the chains in space, ancf against Exudyn, side by side."""
    R = chain_rotation()
    if not np.allclose(R, X.chain_rotation(), atol=1e-14):
        raise RuntimeError("the Exudyn models' rotation is not ancf.geometry.rotation_about((1, 2, 3), 1.1)")
    sizes = a.chain_sizes or CHAIN_SIZES
    fsizes = a.folded_sizes or FOLDED_SIZES
    print()
    print(
        f"4 chains in space. a: the stepped beam (H2 = {X.STEPPED_H2} m) in the plane turned by "
        f"rotation_about((1, 2, 3), 1.1), pinned at A, falling, {CHAIN_T_END} s at h = {CHAIN_H} s; T: one "
        "node at B shared by both members (collinear, one slope) in both codes; C: ancf r'_BC - mu r'_AB = 0 "
        "(a length ratio mu), Exudyn a node per member, positions tied, two rows of r'_AB x r'_BC = 0 by a "
        "Python user function. b: members along x, y, z (0.25 m, 20 mm square, E = 0.1 GPa), pinned at the "
        f"origin, gravity (0, 0, -9.81), {FOLDED_T_END} s at h = {FOLDED_H} s; rigid: ancf method C (one ANGLE "
        "row per kink), Exudyn the same row by a Python user function; hinge: positions only (ancf shares the "
        "position, Exudyn ties two nodes by 3 CoordinateConstraints: no user function). Both: generalized-"
        f"alpha rho_inf = {RHO_INF}, fixed step, lobatto rule; times: the solves (median), after warm-up."
    )
    print(
        "Exudyn starts the stepped beam from a0 = 0 (as compare_exudyn.py: its consistent start diverges in "
        "the first step from 512 elements per member), ancf from consistent accelerations: that alone moves "
        "the tip by about 3e-3 m at 2.5 s; the rows 'same start' run Exudyn consistent at the smallest size. "
        "The folded chains start consistent in both codes."
    )
    print(
        "N: unknowns (Exudyn ODE2 + algebraic); |d| mid: at 0.6 s (stepped) or 0.3 s (folded); its: Newton "
        "iterations; Exu py: share of Exudyn's solve inside the Python user functions (a lower bound)."
    )
    rows = []
    chain_header()
    pts = stepped_points()
    for method in CHAIN_METHODS:
        for n in sizes:
            ra_, rb_ = CHAIN_REPEATS.get(n, (1, 1))
            ra_, rb_ = min(ra_, a.repeats), min(rb_, a.repeats)
            pa = ancf_chain(stepped_3d(method, n), pts, CHAIN_T_END, CHAIN_H, (0.6,), ra_)
            kw = dict(
                elements_per_member=n,
                method=method,
                t_end=CHAIN_T_END,
                h=CHAIN_H,
                rho_inf=RHO_INF,
                output_times=(0.6, CHAIN_T_END),
            )
            pb = exudyn_chain(X.run_stepped_beam, rb_, compute_initial_accelerations=False, **kw)
            rows.append(chain_row(f"4a stepped {method[0].upper()}", n, pa, pb, CHAIN_T_END, 0.6))
            if n == min(sizes):
                ps = exudyn_chain(X.run_stepped_beam, rb_, compute_initial_accelerations=True, **kw)
                rows.append(chain_row(f"   same start {method[0].upper()}", n, pa, ps, CHAIN_T_END, 0.6))
            if pa["ok"] and pb["ok"]:
                tip_a = np.asarray(pa["positions"]["tip"][CHAIN_T_END])
                tip_b = np.asarray(pb["positions"]["tip"][CHAIN_T_END])
                print(
                    f"{'':<26} out of the plane (R^T tip)_z: ancf {(R.T @ tip_a)[2]:+.1e} m, Exudyn "
                    f"{(R.T @ tip_b)[2]:+.1e} m; ancf {pa['linear_solver']}, "
                    f"max |C| {pa['max_constraint_residual']:.1e}, {pa['halvings']} halvings"
                )
    fpts = folded_points()
    for method, joint in FOLDED_JOINTS:
        for n in fsizes:
            ra_, rb_ = CHAIN_REPEATS.get(n, (1, 1))
            ra_, rb_ = min(ra_, a.repeats), min(rb_, a.repeats)
            pa = ancf_chain(folded_3d(method, n), fpts, FOLDED_T_END, FOLDED_H, FOLDED_TIMES, ra_)
            pb = exudyn_chain(
                X.run_folded3d,
                rb_,
                elements_per_member=n,
                joint=joint,
                t_end=FOLDED_T_END,
                h=FOLDED_H,
                rho_inf=RHO_INF,
                output_times=FOLDED_TIMES,
            )
            rows.append(chain_row(f"4b folded xyz {joint}", n, pa, pb, FOLDED_T_END, FOLDED_TIMES[0]))
    print(
        "|d| grows along the run from round-off (about 1e-14 m after 0.01 s): the two codes solve the same "
        "discrete equations up to the strain measure (ancf (|r'|^2 - 1)/2, Exudyn |r'| - 1), a difference of "
        "eps^2/2 that the whipping chains amplify (at 0.3 s it falls as 1/E^2 with E raised; tighter Newton "
        "tests move neither code: see the docstring)."
    )
    return rows


# --- the table ---------------------------------------------------------------------------------------
def _fmt(p):
    return "(" + ", ".join(f"{v:+.6f}" for v in p) + ")" if p is not None else "failed"


def row(case, point, ref, a, b, ta, tb):
    """One line: both positions, |difference|, |difference| / |displacement of ancf's point|."""
    if a is None or b is None:
        d = rel = float("nan")
    else:
        d = math.dist(a, b)
        u = math.dist(a, ref)
        rel = d / u if u > 0 else float("nan")
    print(f"{case:<28} {point:<10} {_fmt(a):<34} {_fmt(b):<34} {d:10.3e} {rel:10.3e} {_t(ta):>9} {_t(tb):>9}")
    return {"case": case, "point": point, "ancf": a, "exudyn": b, "diff": d, "rel": rel, "ancf_s": ta, "exudyn_s": tb}


def _t(x):
    return f"{1e3 * x:.1f} ms" if x is not None and x < 10 else (f"{x:.2f} s" if x is not None else "-")


def header():
    print(
        f"{'case':<28} {'point':<10} {'ancf (x, y, z) [m]':<34} {'Exudyn (x, y, z) [m]':<34} "
        f"{'|d| [m]':>10} {'|d|/|u|':>10} {'ancf':>9} {'Exudyn':>9}"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-l", action="store_true", help="leave out case 3 (the L)")
    ap.add_argument("--no-pendulum", action="store_true", help="leave out case 2")
    ap.add_argument(
        "--stiffness-check",
        action="store_true",
        help="also the pendulum to 0.25 s with E x 1, 10, 100 (the codes' gap should shrink with the strain)",
    )
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats of each static case (the pendulum: 2)")
    ap.add_argument("--chains", action="store_true", help="case 4 alone: the chains in space (about a minute)")
    ap.add_argument("--no-chains", action="store_true", help="leave out case 4")
    ap.add_argument("--chain-sizes", type=int, nargs="+", help=f"4a: elements per member (default {CHAIN_SIZES})")
    ap.add_argument("--folded-sizes", type=int, nargs="+", help=f"4b: elements per member (default {FOLDED_SIZES})")
    a = ap.parse_args(argv)

    exu = import_exudyn()
    import ancf

    print(f"ancf {ancf.__version__} from {Path(ancf.__file__).parent}; Exudyn {exu.config.Version()}")
    if not exu.config.Version().startswith(EXUDYN_VERSION):
        print(f"warning: Exudyn {exu.config.Version()} is not the {EXUDYN_VERSION} this was set up for")
    t0 = time.perf_counter()
    if not a.chains:
        warm_up()
    if not a.no_chains:
        chain_warm_up()
    print(f"warm-up (Numba compile or cache load, Exudyn import): {time.perf_counter() - t0:.1f} s")
    if a.chains:
        chains(a)
        return 0
    print("|d|: distance of the two codes' points; |u|: displacement of ancf's point from its reference; times: solves")
    rows = []
    header()

    # 1. cantilever
    tip0 = (X.CANTILEVER["length"], 0.0, 0.0)
    _, _, EI = X.section(X.CANTILEVER)
    for k in CANTILEVER_K:
        ra = ancf_static(cantilever(k), [tip0], a.repeats)
        rb = [X.run_cantilever(k, load_steps=LOAD_STEPS) for _ in range(a.repeats)]
        tb = statistics.median(r["solve_wall_time_s"] for r in rb)
        rows.append(
            row(
                f"1 cantilever k={k:g}",
                "tip",
                tip0,
                ra["positions"][0] if ra["ok"] else None,
                rb[-1]["tip"],
                ra["solve_wall_time_s"],
                tb,
            )
        )
        if k == min(CANTILEVER_K):
            L = X.CANTILEVER["length"]
            eb = [tip0[i] + k * X.CANTILEVER_FORCE[i] * L**3 / (3 * EI) for i in range(3)]
            rows.append(row(f"  Euler-Bernoulli k={k:g}", "tip", tip0, ra["positions"][0], eb, None, None))
            tr_ = math.dist(ra["positions"][0][1:], eb[1:])
            delta = math.dist(eb, tip0)
            print(
                f"{'':<28} {'':<10} (second column: linear F L^3/(3 EI), EI = {EI:.4g} N m^2; transverse (y, z) "
                f"|d| = {tr_:.3e} m = {tr_ / delta:.2e} of the deflection; x: ancf's shortening "
                f"{ra['positions'][0][0] - tip0[0]:+.3e} m against -3 delta^2 / (5 L) = {-0.6 * delta**2 / L:+.3e} m)"
            )

    # 2. pendulum
    if not a.no_pendulum:
        pa = ancf_pendulum(2)
        pb = X.run_pendulum(PENDULUM_T_END, PENDULUM_H, RHO_INF, PENDULUM_TIMES)
        ref = (X.PENDULUM["length"], 0.0, 0.0)
        for i, t in enumerate(PENDULUM_TIMES):
            rows.append(
                row(
                    "2 pendulum" if i == 0 else "",
                    f"t={t:g}",
                    ref,
                    pa["tips"].get(t) if pa["ok"] else None,
                    pb["tips"].get(t) if pb["ok"] else None,
                    pa["solve_wall_time_s"] if i == 0 else None,
                    pb["solve_wall_time_s"] if i == 0 else None,
                )
            )
        E = np.array(pa["energy"])
        drift = E - E[0]
        print(
            f"  ancf pendulum: {pa['n_steps']} steps, {pa['newton_iterations']} Newton iterations, {pa['halvings']} "
            f"halvings, {pa['n_unknowns']} unknowns, max |C| {pa['max_constraint_residual']:.1e}; Exudyn "
            f"{pb['newton_iterations']} iterations, {pb['n_ode2']} + {pb['n_ae']} unknowns "
            f"({'ok' if pb['ok'] else pb['error']})"
        )
        print(
            f"  ancf energy (kinetic + strain + potential - work), E(0) = {E[0]:.6f} J, kinetic(0) = "
            f"{pa['kinetic0']:.6f} J: E(t) - E(0) at 0.25/0.5/0.75/1 s: "
            + ", ".join(f"{drift[int(np.argmin(np.abs(np.array(pa['t']) - t)))]:+.3e}" for t in PENDULUM_TIMES)
            + f" J; max |E - E(0)| / kinetic(0) = {np.max(np.abs(drift)) / pa['kinetic0']:.3e} (outputs every 0.05 s)"
        )
        kinetic0 = X.section(X.PENDULUM)[0] * float(np.dot(X.PENDULUM_OMEGA, X.PENDULUM_OMEGA)) / 6
        kinetic0 *= X.PENDULUM["length"] ** 3
        p1 = ancf_pendulum(1, rho_inf=1.0)  # untimed: the energy balance without numerical dissipation
        E1 = np.array(p1["energy"])
        print(
            f"  ancf energy with rho_inf = 1 (no numerical dissipation): max |E - E(0)| / kinetic(0) = "
            f"{np.max(np.abs(E1 - E1[0])) / p1['kinetic0']:.3e}, E(1 s) - E(0) = {E1[-1] - E1[0]:+.3e} J; "
            f"analytic kinetic(0) = rho A omega^2 L^3 / 6 = {kinetic0:.6f} J"
        )
        print(f"  ancf rigid_velocity: tip velocity - omega x r = {pa['v0_check']:.1e} m/s")
        if a.stiffness_check:
            base = dict(X.PENDULUM)
            gaps = []
            try:
                for factor in (1.0, 10.0, 100.0):
                    X.PENDULUM = dict(base, E=base["E"] * factor)
                    ta = ancf_pendulum(1, t_end=0.25)["tips"][0.25]
                    tb = X.run_pendulum(0.25, PENDULUM_H, RHO_INF, (0.25,))["tips"][0.25]
                    gaps.append(f"E x {factor:g}: {math.dist(ta, tb):.3e} m")
            finally:
                X.PENDULUM = base
            print("  pendulum, |d tip| at 0.25 s against the stiffness (strain ~ 1/E): " + "; ".join(gaps))

    # 3. the L
    if not a.no_l:
        tip = (X.L_FRAME["length"], X.L_FRAME["length"], 0.0)
        joint = (X.L_FRAME["length"], 0.0, 0.0)
        force = tuple(L_K * f for f in X.L_FORCE)
        ra = ancf_static(l_frame(force), [tip, joint], 1)
        rb = X.run_l_frame(L_K, load_steps=LOAD_STEPS)
        print(f"3 L static, in-plane tip force {force} N (a mechanism: singular tangent):")
        print(f"  ancf:   {'tip ' + _fmt(ra['positions'][0]) if ra['ok'] else ra['error'][:400]}")
        print(
            f"  Exudyn: {'tip ' + _fmt(rb['tip']) if rb['ok'] else rb['error'][:300]}"
            + (f", cosine of the slopes at the joint {rb['joint_cos']:.1e}" if rb["ok"] else "")
        )
        for label, f in ((f"3 L dyn. in-plane k={L_K:g}", force), ("3 L dyn. out-of-plane", L_OUT_OF_PLANE)):
            da = ancf_l_dynamic(f, 2)
            db = X.run_l_frame_dynamic(f, L_T_END, L_H, RHO_INF, L_TIMES)
            for i, t in enumerate(L_TIMES):
                for name, ref in (("tip", tip), ("joint", joint)):
                    first = i == 0 and name == "tip"
                    rows.append(
                        row(
                            label if first else "",
                            f"{name} t={t:g}",
                            ref,
                            da["positions"][name][t] if da["ok"] else None,
                            db["positions"][name][t] if db["ok"] else None,
                            da["solve_wall_time_s"] if first else None,
                            db["solve_wall_time_s"] if first else None,
                        )
                    )
            if da["ok"]:
                E = np.array(da["energy"])
                print(
                    f"  {label} F = {f} N: ancf {da['newton_iterations']} Newton iterations, {da['halvings']} "
                    f"halvings, {da['n_unknowns']} unknowns, max |C| {da['max_constraint_residual']:.1e}, E - E(0) at "
                    f"the outputs {', '.join(f'{e - E[0]:+.2e}' for e in E[1:])} J; Exudyn {db['newton_iterations']} "
                    "iterations "
                    f"({'ok' if db['ok'] else db['error']})"
                )
            else:
                print(f"  {label}: ancf failed: {da['error'][:400]}; Exudyn {'ok' if db['ok'] else db['error']}")
    if not a.no_chains:
        chains(a)
    return 0


if __name__ == "__main__":
    sys.exit(main())
