"""Statics by Newton's method with load stepping: F_int(q) + C_q^T lam = s F_ext, C(q) = 0."""

from dataclasses import dataclass, field

import numpy as np

from ancf.errors import ModelError, SolverError
from ancf.loads import applied_scale
from ancf.mechanisms import free_motion
from ancf.solvers.newton import (
    CONVERGED,
    FAILURES,
    MAX_ITERATIONS,
    SINGULAR,
    Iteration,
    Newton,
    residual_norms,
    solve_newton,
    work,
)
from ancf.system import System, evaluate, reaction_scale

STATIC_NEWTON = Newton(reuse_below=0.0)


@dataclass
class LoadStep:
    """One converged load step: its load factor and Newton's relative residuals, one per evaluation."""

    load_factor: float
    residuals: list[float]

    @property
    def iterations(self) -> int:
        return len(self.residuals) - 1


@dataclass
class StaticSolution:
    """Equilibrium coordinates q and multipliers lam (unscaled), with the Newton history."""

    system: System
    q: np.ndarray
    lam: np.ndarray
    steps: list[LoadStep] = field(default_factory=list)
    bisections: int = 0
    time: float = 0.0  # of the load amplitudes and the drives' motion
    perturbed_pivots: int = 0  # tiny pivots the sparse solver replaced

    @property
    def newton_iterations(self) -> int:
        return sum(s.iterations for s in self.steps)


@dataclass
class _Attempt:
    """A load step that failed: its load factor, verdict, residuals and the worst unknown."""

    load_factor: float
    verdict: int
    residuals: np.ndarray
    worst: int


def solve_static(
    system: System, load_steps: int = 10, newton: Newton | None = None, max_bisections: int = 8, time: float = 0.0
) -> StaticSolution:
    """Equilibrium under the structure's loads at `time` (of their amplitudes and the drives' motion),
    the loads applied in `load_steps` equal increments (the drives' positions at once).

    Each load step is a Newton solve with the convergence test of dynamics (ancf.solvers.newton:
    Newton's error estimate, or a small increment with the residual below rtol or at its round-off
    floor). By default full Newton (STATIC_NEWTON: a fresh matrix every iteration), which converges
    quadratically to round-off in the few solves of statics. A step that fails is bisected, up to
    `max_bisections` times in all, before SolverError is raised saying what the failures suggest.
    """
    if isinstance(load_steps, bool) or not isinstance(load_steps, int) or load_steps < 1:
        raise ValueError(f"load_steps must be a positive integer, got {load_steps!r}")
    newton = newton or STATIC_NEWTON
    settings = newton.compiled()
    system.check_supported()
    motion = free_motion(system)
    if motion is not None:
        raise ModelError(
            f"{motion.describe()}: statics finds no equilibrium for it; support or brace it (a dynamic analysis "
            "can run it)"
        )
    plan = system.linear_solver()
    solver = plan.state()
    eq = system.equations(plan)
    _, k_typical = system.typical_mass_and_stiffness()
    size = 1.0 + system.size
    time = float(time)
    F_norm, driven = applied_scale(system.loads, time), system.driven
    zeros = np.zeros(system.n)  # rates: statics moves nothing
    w = work(system.N, settings.max_iterations)
    q, lam_hat = system.q0, np.zeros(system.m)
    solution = StaticSolution(system, q, lam_hat, time=time)
    s_done, ds = 0.0, 1.0 / load_steps
    failed: list[_Attempt] = []
    while s_done < 1.0 - 1e-12:
        s = min(1.0, s_done + ds)
        F_ref = max(s * F_norm, 1e-300)
        if driven:  # the drives' reactions and the force to move the structure where they prescribe
            F_ref = max(F_ref, reaction_scale(eq, q, time, lam_hat * k_typical, k_typical))
        it = Iteration(0.0, 0.0, 0.0, k_typical, F_ref, size, s, time, False)
        q_try, lam_try = q.copy(), lam_hat.copy()
        verdict, k, _, worst, _ = solve_newton(
            eq, solver, it, settings, q, q_try, zeros.copy(), zeros.copy(), zeros.copy(), lam_try, w
        )
        residuals = w.residuals[: k + 1].copy()
        if verdict == CONVERGED:
            evaluate(eq, q_try, zeros, lam_try, it.scale, 0.0, s, it.time, w.R, w.R[:0], False, False)
            final = residual_norms(w.R, system.n, it)[0]
            q, lam_hat, s_done = q_try, lam_try, s
            solution.steps.append(LoadStep(s, [*residuals[:k], final]))
            continue
        failed.append(_Attempt(s, verdict, residuals, worst))
        if solution.bisections >= max_bisections:
            raise SolverError(_failure_message(system, newton, failed, s_done, ds, load_steps))
        solution.bisections += 1
        ds /= 2.0
    solution.q, solution.lam = q, lam_hat * k_typical
    counter = getattr(solver, "perturbed", None)
    solution.perturbed_pivots = 0 if counter is None else int(counter[0])
    return solution


def _failure_message(
    system: System, newton: Newton, failed: list[_Attempt], s_done: float, ds: float, steps: int
) -> str:
    """What failed, and what would help, read from the failed attempts."""
    last = failed[-1]
    why = FAILURES[last.verdict].format(newton.max_iterations)
    head = (
        f"statics: the load step to load factor {last.load_factor:.6g} failed ({why}; relative residual "
        f"{last.residuals[-1]:.3e}, largest at the {system.describe_unknown(last.worst)}), {len(failed)} attempts "
        f"with the load increment halved down to {ds:.3g} of the load (load_steps = {steps})"
    )
    still_converging = all(a.verdict == MAX_ITERATIONS and a.residuals[-1] < 1e-2 * a.residuals[0] for a in failed)
    if still_converging:
        return (
            f"{head}. Newton was still converging when it stopped at max_iterations = {newton.max_iterations}: "
            "allow more iterations"
        )
    if last.verdict == SINGULAR and s_done == 0.0:
        return (
            f"{head}. The tangent stiffness is singular at the start: part of the structure can move without "
            "deforming (a mechanism: check the supports and hinges, and brace what only bars hold)"
        )
    if last.verdict == SINGULAR:
        return (
            f"{head}. The tangent stiffness becomes singular beyond load factor {s_done:.6g}: a limit point "
            "(buckling or snap-through), which statics cannot pass; a dynamic analysis can"
        )
    where = "already in the first load increment" if s_done == 0.0 else f"beyond load factor {s_done:.6g}"
    return (
        f"{head}. Smaller load increments did not help: no equilibrium was found {where}; the structure may "
        "be unstable under this load, or the loads or supports may not be what was meant"
    )
