"""Statics by Newton's method with load stepping: F_int(q) + C_q^T lam = s F_ext, C(q) = 0."""

from dataclasses import dataclass, field

import numpy as np

from ancf.errors import SolverError
from ancf.solvers.linear import SingularMatrixError, choose_solver
from ancf.system import System


@dataclass
class LoadStep:
    """One converged load step: its load factor and Newton's residual norms, one per iteration."""

    load_factor: float
    residuals: list[float] = field(default_factory=list)

    @property
    def iterations(self) -> int:
        return len(self.residuals) - 1


@dataclass
class StaticSolution:
    """Equilibrium coordinates q and multipliers lam (unscaled), with the Newton history."""

    system: System
    q: np.ndarray
    lam: np.ndarray
    steps: list[LoadStep]


def solve_static(
    system: System,
    load_steps: int = 10,
    rtol: float = 1e-10,
    max_iterations: int = 30,
    max_bisections: int = 8,
) -> StaticSolution:
    """Equilibrium under the structure's loads, applied in `load_steps` equal increments.

    A step converges when the residual norm falls below rtol times the norm of the applied load,
    or when Newton's increment reaches round-off.
    A step that fails is bisected up to `max_bisections` times before SolverError is raised.
    """
    system.check_supported()
    n, N = system.n, system.N
    F_ext = system.external_force
    F_ref = max(np.linalg.norm(F_ext), 1e-300)
    K0 = np.zeros(system.pattern.nnz)
    system.elastic(system.q0, np.zeros(N), K0)
    scale = float(np.abs(system.csr(K0).diagonal()[:n]).max())  # constraint rows like stiffness rows
    lu = choose_solver(system)
    x = np.concatenate([system.q0, np.zeros(system.m)])
    R = np.empty(N)
    data = np.empty(system.pattern.nnz)

    def evaluate(x, s, with_tangent):
        R[:] = 0.0
        R[:n] -= s * F_ext
        data[:] = 0.0
        system.elastic(x[:n], R, data if with_tangent else None)
        system.constraints(x[:n], x[n:], scale, R, data if with_tangent else None)
        return np.linalg.norm(R)

    steps: list[LoadStep] = []
    s_done, ds = 0.0, 1.0 / load_steps
    bisections = 0
    while s_done < 1.0 - 1e-12:
        s = min(1.0, s_done + ds)
        step = LoadStep(s)
        x_try = x.copy()
        failure = None
        for it in range(max_iterations + 1):
            r = evaluate(x_try, s, True)
            step.residuals.append(r / F_ref)
            if not np.isfinite(r):
                failure = "the residual is not finite"
                break
            if r <= rtol * F_ref:
                break
            if it == max_iterations:
                failure = f"no convergence in {max_iterations} iterations"
                break
            try:
                lu.factor(data)
            except SingularMatrixError as err:
                failure = (
                    f"the tangent matrix is singular ({err}); the structure may be unsupported "
                    "or unstable under this load"
                )
                break
            dx = lu.solve(R)
            x_try -= dx
            if np.abs(dx[:n]).max() <= 1e-14 * max(1.0, np.abs(x_try[:n]).max()):
                step.residuals.append(evaluate(x_try, s, False) / F_ref)  # converged to round-off
                break
        if failure is None:
            x, s_done = x_try, s
            steps.append(step)
            continue
        if bisections >= max_bisections:
            raise SolverError(
                f"statics: load step to load factor {s:.6g} (after {len(steps)} converged steps) failed: "
                f"{failure}; relative residual {step.residuals[-1]:.3e}. Try more load steps "
                f"(load_steps > {load_steps}) or check the supports and loads."
            )
        bisections += 1
        ds /= 2.0
    x[n:] *= scale
    return StaticSolution(system, x[:n], x[n:], steps)
