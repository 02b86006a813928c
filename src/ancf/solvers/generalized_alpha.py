"""Generalized-alpha for the index-3 DAE M q'' + C_q^T lam = F_ext - F_int(q), C(q) = 0.

Arnold & Bruels (2007): with the auxiliary acceleration aa,

    q1 = q + h v + h^2 (1/2 - beta) aa + h^2 beta aa1
    v1 = v + h (1 - gamma) aa + h gamma aa1
    (1 - alpha_m) aa1 + alpha_m aa = (1 - alpha_f) a1 + alpha_f a

and the equations of motion and constraints hold exactly at t + h. Newton solves for q1 and
lam1 with the exact tangent beta' M + K + (C_q^T lam)_q. The constraint rows and the
multipliers are scaled by beta' m + k (typical mass and stiffness entries of the coordinates the
constraints couple) so that Newton's matrix stays well conditioned as h -> 0 and on fine meshes
(Bottasso, Bauchau & Cardona 2007).
Chung-Hulbert parameters from the spectral radius at infinity rho_inf; rho_inf = 1 is the
trapezoidal rule (no numerical damping).
"""

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from ancf.assembly import csr_matvec_add
from ancf.errors import SolverError
from ancf.joints import constraint_dofs, slope_constraint_values
from ancf.solution import StepRecord, Trajectory
from ancf.solvers.linear import (
    BandedLU,
    SingularMatrixError,
    SparseLU,
    band_factor,
    band_from_upper,
    band_ldlt,
    band_pivot_ratio,
    band_solve_any,
    choose_solver,
)
from ancf.system import System, energies, evaluate


@dataclass(frozen=True)
class GeneralizedAlpha:
    """Chung-Hulbert generalized-alpha parameters from the spectral radius at infinity."""

    rho_inf: float = 0.8
    order: ClassVar[int] = 2

    def __post_init__(self):
        if not 0.0 <= self.rho_inf <= 1.0:
            raise ValueError(f"rho_inf must be in [0, 1], got {self.rho_inf}")

    @property
    def alpha_m(self) -> float:
        return (2.0 * self.rho_inf - 1.0) / (self.rho_inf + 1.0)

    @property
    def alpha_f(self) -> float:
        return self.rho_inf / (self.rho_inf + 1.0)

    @property
    def gamma(self) -> float:
        return 0.5 + self.alpha_f - self.alpha_m

    @property
    def beta(self) -> float:
        return 0.25 * (self.gamma + 0.5) ** 2


@dataclass(frozen=True)
class Newton:
    """Newton settings of a step.

    A step converges as soon as Newton's estimate of the error left in q, theta / (1 - theta)
    max|dq_k| with the contraction theta = max|dq_k| / max|dq_k-1| < 1 (Hairer & Wanner, Solving
    ODEs II, IV.8), is below xtol times 1 + the structure's size. Otherwise it converges at an
    evaluation where the last increment is below that bound, the constraint residual |C| (slopes,
    dimensionless) below xtol, and the residual norm, relative to the larger of |F_ext| and |M a|,
    below rtol or at its round-off floor (no longer decreasing).
    modified: reuse one factorization for all iterations of a step. reuse_below: reuse the
    factorization for the next increment once an increment is below reuse_below times 1 + the
    structure's size (metres, or dimensionless slopes): the matrix has then changed too little to
    slow Newton down (0: never).
    """

    rtol: float = 1e-8
    xtol: float = 1e-10
    max_iterations: int = 25
    modified: bool = False
    reuse_below: float = 1e-6

    def __post_init__(self):
        if not (self.rtol > 0 and self.xtol > 0 and self.max_iterations >= 1 and self.reuse_below >= 0):
            raise ValueError(f"Newton tolerances must be positive and max_iterations >= 1, got {self}")


@dataclass(frozen=True)
class StepControl:
    """Adaptive steps from the local error estimate h^2 |beta - 1/6| max|a1 - a| (Zienkiewicz & Xie).

    A step whose estimate exceeds tol times (1 + the structure's size) is rejected and redone
    smaller; accepted steps set the next one by the usual h (tol / err)^(1/3) rule, clipped to
    [h / 5, 2 h] and to max_step.
    """

    tol: float = 1e-5
    max_step: float = math.inf

    def __post_init__(self):
        if not (self.tol > 0 and self.max_step > 0):
            raise ValueError(f"StepControl needs a positive tol and max_step, got {self}")

    def factor(self, error_ratio: float) -> float:
        """Next step over this one, for an error estimate of error_ratio times the tolerance."""
        return min(2.0, max(0.2, 0.9 * error_ratio ** (-1.0 / 3.0))) if error_ratio > 0 else 2.0


class _Failure(Exception):
    """A step did not converge: why, the relative residual, and the worst unknown."""

    def __init__(self, why: str, residual: float, worst: int):
        super().__init__(why)
        self.why, self.residual, self.worst = why, residual, worst


class _Stepper:
    """State and preallocated work arrays of one generalized-alpha integration."""

    def __init__(self, system: System, method: GeneralizedAlpha, newton: Newton, linear_solver: str):
        self.system, self.method, self.newton = system, method, newton
        n, N = system.n, system.N
        self.n = n
        self.F_ext = system.external_force
        self.R = np.empty(N)
        self.solver = choose_solver(system, linear_solver)
        if isinstance(self.solver, BandedLU):  # Newton's matrix assembled straight into the band
            self.band_args = system.kernel_args_for(self.solver.upper_pos, self.solver.U.size)
        else:  # Newton's matrix in the CSR pattern, for SuperLU
            self.data = np.empty(system.pattern.nnz)
        self.n_factorizations = 0
        self.n_iterations_all = 0
        K0 = np.zeros(system.pattern.nnz)
        system.elastic(system.q0, np.zeros(N), K0)
        csr = system.csr
        # typical stiffness and mass of the coordinates the constraints couple (all, without
        # constraints): the scale of the constraint rows and multipliers
        dofs = np.unique(constraint_dofs(system.cmap))
        dofs = dofs[dofs >= 0] if dofs.size else np.arange(n)
        self.k_typical = float(np.abs(csr(K0).diagonal()[dofs]).mean())
        self.m_typical = float(np.abs(csr(system.mass_data).diagonal()[dofs]).mean())
        extent = np.ptp(system.mesh.node_xy, axis=0).max()
        self.x_scale = 1.0 + extent
        self.Ma = np.empty(n)
        g, nw = method, newton
        self.params = np.array([g.alpha_m, g.alpha_f, g.beta, g.gamma, self.m_typical, self.k_typical, self.x_scale])
        self.settings = (nw.rtol, nw.xtol, nw.max_iterations, nw.modified, nw.reuse_below)
        self.dx = np.empty(N)
        self.saved = np.empty(N)

    def energies(self, q, v) -> tuple[float, float, float]:
        """Kinetic, strain, and potential energy of gravity and the constant loads."""
        return energies(self.system.kernel_args, q, v)

    def initial_state(self):
        """q0 at rest with consistent accelerations and multipliers: [[M, C_q^T], [C_q, 0]] [a, lam] = [F, 0]."""
        s, n = self.system, self.n
        q = s.q0
        v = np.zeros(n)
        scale = self.m_typical
        R = np.zeros(s.N)
        data = s.mass_data.copy()
        R[:n] -= self.F_ext
        s.elastic(q, R, None)
        s.constraints(q, np.zeros(s.m), scale, R, data)  # C(q0) = 0 and v = 0: zero right-hand side rows
        R[n:] = 0.0
        lu = SparseLU(s.pattern)
        lu.factor(data)
        x = -lu.solve(R)
        return q, v, x[:n].copy(), x[:n].copy(), x[n:] * scale

    def step(self, q, v, a, aa, lam, h):
        """One step of size h from (q, v, a, aa, lam): the new state, iterations, residual, energies."""
        params, settings = self.params, self.settings
        if isinstance(self.solver, BandedLU):
            b = self.solver
            verdict, it, r, worst, factorizations, state, scale, energy = _step_banded(
                self.band_args, q, v, a, aa, lam, h, params, *settings, self.R,
                b.U, b.B, b.kl, b.ku, b.piv, b.last, b.order, b.work, self.dx, self.Ma,
            )  # fmt: skip
        else:
            coefficients = _step_coefficients(self.system.kernel_args, a, h, params, self.Ma)
            state = _predict(q, v, a, aa, lam, h, params, coefficients)
            verdict, it, r, worst, factorizations = self._newton_python(state, q, coefficients, settings)
            scale = coefficients[3]
            energy = energies(self.system.kernel_args, state[0], state[1])
        self.n_factorizations += factorizations
        self.n_iterations_all += it
        if verdict == CONVERGED:
            q1, v1, a1, aa1, lam_hat = state
            return q1, v1, a1, aa1, lam_hat * scale, it, r, energy
        raise self.failure(verdict, r, worst)

    def failure(self, verdict, residual, worst) -> _Failure:
        """The failure of a step that ended with this verdict."""
        return _Failure(_FAILURES[verdict].format(self.newton.max_iterations), residual, worst)

    def advance(self, state, t, times, energy, energy_growth):
        """Fixed steps from t to each of times in one compiled call (banded solver), up to the
        first that fails or raises the energy (left undone): steps done, state, energy, the
        iterations and residuals of the steps done, and the failure of the next (None if all done)."""
        b = self.solver
        iterations, residuals = np.zeros(times.shape[0], dtype=np.int64), np.zeros(times.shape[0])
        done, *state, energy, factorizations, attempted, verdict, r, worst = _advance_banded(
            self.band_args, *state, t, times, energy, energy_growth, self.params, *self.settings, self.R,
            b.U, b.B, b.kl, b.ku, b.piv, b.last, b.order, b.work, self.dx, self.Ma, iterations, residuals,
        )  # fmt: skip
        self.n_factorizations += factorizations
        self.n_iterations_all += attempted
        failure = None if verdict == CONVERGED else self.failure(verdict, r, worst)
        return done, tuple(state), energy, iterations[:done], residuals[:done], failure

    def _newton_python(self, state, q, coefficients, settings):
        """Newton's loop with a sparse LU: the same verdicts as the compiled _newton_banded."""
        q1, v1, a1, aa1, lam_hat = state
        rtol, xtol, max_iterations, modified, reuse_below = settings
        s, R, data, n = self.system, self.R, self.data, self.n
        beta_p, scale = coefficients[0], coefficients[3]
        dq_norm = r_min = r_prev = np.inf
        factorizations = 0
        for it in range(max_iterations + 1):
            fresh = _fresh_matrix(it, dq_norm, modified, reuse_below, coefficients)
            final = _likely_final(it, dq_norm, xtol, coefficients)
            s.evaluate(q1, a1, lam_hat, scale, beta_p, R, data if fresh and not final else None)
            r, c = _residual_norms(R, n, coefficients)
            if it == 0 and r > RESTART_RESIDUAL:
                r, c = _start_at_rest(
                    s.kernel_args, q1, v1, a1, aa1, lam_hat, q, coefficients, R, data, self.dx, self.saved, r, c
                )
            verdict = _verdict(it, r, r_prev, r_min, c, dq_norm, rtol, xtol, coefficients[5], max_iterations)
            if verdict != ITERATE:
                return verdict, it, r, int(np.argmax(np.abs(R))), factorizations
            if fresh and final:
                s.evaluate(q1, a1, lam_hat, scale, beta_p, R, data)
            r_prev, r_min = r, min(r_min, r)
            if fresh:
                try:
                    self.solver.factor(data)
                except SingularMatrixError:
                    return SINGULAR, it, r, int(np.argmax(np.abs(R))), factorizations
                factorizations += 1
            dx = self.solver.solve(R)
            dq_prev, dq_norm = dq_norm, _apply_increment(dx, q1, v1, a1, aa1, lam_hat, coefficients, n)
            if _error_estimate_small(it, dq_norm, dq_prev, xtol, coefficients):
                return CONVERGED, it + 1, r, 0, factorizations
        raise AssertionError("unreachable: _verdict stops at max_iterations")


@njit(cache=True)
def _dot(x, y):
    """x . y compiled: BLAS threads on vectors this short cost more than they save, badly so on a busy machine."""
    v = 0.0
    for i in range(x.shape[0]):
        v += x[i] * y[i]
    return v


ITERATE, CONVERGED, NOT_FINITE, MAX_ITERATIONS, DIVERGES, SINGULAR, RAISES_ENERGY = range(7)
_FAILURES = {
    NOT_FINITE: "the residual is not finite",
    MAX_ITERATIONS: "no convergence in {} iterations",
    DIVERGES: "Newton diverges",
    SINGULAR: "Newton's matrix is singular",
    RAISES_ENERGY: "the step raises the total energy (a spurious Newton solution)",
}


@njit(cache=True)
def _residual_norms(R, n, coefficients):
    """Residual norm relative to the reference force, and constraint residual |C| (unscaled)."""
    r = 0.0
    for i in range(n):
        r += R[i] * R[i]
    c = 0.0
    for i in range(n, R.shape[0]):
        c = max(c, abs(R[i]))
    return np.sqrt(r) / coefficients[4], c / coefficients[3]


@njit(cache=True)
def _verdict(it, r, r_prev, r_min, c, dq_norm, rtol, xtol, x_scale, max_iterations):
    """What Newton does next. Converged: small increment and constraint residual, and the residual
    below rtol or no longer decreasing (its round-off floor grows with stiffness and 1/h^2)."""
    if not (np.isfinite(r) and np.isfinite(c)):
        return NOT_FINITE
    if it > 0 and c <= xtol and dq_norm <= xtol * x_scale and (r <= rtol or r > 0.5 * r_prev):
        return CONVERGED
    if it == max_iterations:
        return MAX_ITERATIONS
    if r > 1e6 * min(r_min, r):
        return DIVERGES
    return ITERATE


@njit(cache=True)
def _error_estimate_small(it, dq_norm, dq_prev, xtol, coefficients):
    """Newton's error estimate after increment it (from 1 on): theta / (1 - theta) max|dq| <= xtol (1 + size)."""
    if it == 0 or not dq_norm < dq_prev:
        return False
    theta = dq_norm / dq_prev
    return theta / (1.0 - theta) * dq_norm <= xtol * coefficients[5]


@njit(cache=True)
def _fresh_matrix(it, dq_norm, modified, reuse_below, coefficients):
    """Whether iteration it needs Newton's matrix anew (else the last factorization serves)."""
    if it == 0:
        return True
    return not modified and dq_norm > reuse_below * coefficients[5]


RESTART_RESIDUAL = 1e4


@njit(cache=True)
def _likely_final(it, dq_norm, xtol, coefficients):
    """After an increment below xtol the next evaluation usually converges: it needs no matrix."""
    return it > 0 and dq_norm <= xtol * coefficients[5]


@njit(cache=True)
def _start_at_rest(args, q1, v1, a1, aa1, lam_hat, q, coefficients, R, data, dx, saved, r, c):
    """Newton's start q1 = q (no motion) instead of the predictor, if its residual is smaller.

    Fine meshes start with spiky consistent accelerations near supports; the first steps'
    velocities and accelerations inherit them, and the predictor can then be so far off that
    Newton diverges. The trial costs one residual evaluation, and one with the matrix only if the
    start at rest is kept. Returns the residual norms at the start kept (R and data hold its
    residual and matrix); saved is work (N,).
    """
    n = q1.shape[0]
    for i in range(n):
        dx[i] = q1[i] - q[i]
    for i in range(n, dx.shape[0]):
        dx[i] = 0.0
    saved[:] = R
    _apply_increment(dx, q1, v1, a1, aa1, lam_hat, coefficients, n)
    evaluate(args, q1, a1, lam_hat, coefficients[3], coefficients[0], R, data, False)
    r_rest, c_rest = _residual_norms(R, n, coefficients)
    if r_rest < r:
        evaluate(args, q1, a1, lam_hat, coefficients[3], coefficients[0], R, data, True)
        return r_rest, c_rest
    for i in range(dx.shape[0]):
        dx[i] = -dx[i]
    _apply_increment(dx, q1, v1, a1, aa1, lam_hat, coefficients, n)
    R[:] = saved
    return r, c


@njit(cache=True)
def _apply_increment(dx, q1, v1, a1, aa1, lam_hat, coefficients, n):
    """Subtract Newton's increment from q and lam and update v, a, aa consistently; returns max |dq|."""
    beta_p, gamma_p, inv_bh2 = coefficients[0], coefficients[1], coefficients[2]
    dq_norm = 0.0
    for i in range(n):
        d = dx[i]
        q1[i] -= d
        a1[i] -= beta_p * d
        v1[i] -= gamma_p * d
        aa1[i] -= inv_bh2 * d
        dq_norm = max(dq_norm, abs(d))
    for i in range(n, dx.shape[0]):
        lam_hat[i - n] -= dx[i]
    return dq_norm


@njit(cache=True)
def _step_coefficients(args, a, h, params, Ma):
    """[beta', gamma', 1 / (beta h^2), scale of the constraint rows, reference force, size scale] of a step.

    params: alpha_m, alpha_f, beta, gamma, typical mass and stiffness entry, 1 + structure size.
    The reference force of the residual is the larger of |F_ext| and |M a| at the step's start.
    """
    am, af, beta, gamma, m_typical, k_typical, x_scale = params
    beta_p = (1.0 - am) / ((1.0 - af) * beta * h * h)
    F_ext = args[0]
    Ma[:] = 0.0
    indptr, indices, values = args[6]
    csr_matvec_add(indptr, indices, values, a, Ma, Ma.shape[0])
    F_ref = max(np.sqrt(_dot(F_ext, F_ext)), np.sqrt(_dot(Ma, Ma)), 1e-300)
    return np.array([beta_p, gamma / (beta * h), 1.0 / (beta * h * h), beta_p * m_typical + k_typical, F_ref, x_scale])


@njit(cache=True)
def _predict(q, v, a, aa, lam, h, params, coefficients):
    """Newton's start (q1, v1, a1, aa1, lam / scale): constant acceleration.

    On fine meshes, where this is far off after a spiky start, Newton restarts from rest
    (_start_at_rest).
    """
    am, beta, gamma = params[0], params[2], params[3]
    a1 = a.copy()
    aa1 = (a - am * aa) / (1.0 - am)
    q1 = q + h * v + h * h * ((0.5 - beta) * aa + beta * aa1)
    v1 = v + h * ((1.0 - gamma) * aa + gamma * aa1)
    return q1, v1, a1, aa1, lam / coefficients[3]


@njit(cache=True)
def _step_banded(
    args, q, v, a, aa, lam, h, params, rtol, xtol, max_iterations, modified, reuse_below, R, U, B, kl, ku, piv,
    last, order, work, dx, Ma,
):  # fmt: skip
    """One step with the banded solver, compiled whole (predictor, Newton, energies): one call a step.

    Returns verdict, iterations, r, worst, factorizations, the state (q1, v1, a1, aa1, lam / scale),
    scale and the energies (T, U, V) at the new state.
    """
    coefficients = _step_coefficients(args, a, h, params, Ma)
    q1, v1, a1, aa1, lam_hat = _predict(q, v, a, aa, lam, h, params, coefficients)
    verdict, it, r, worst, factorizations = _newton_banded(
        args, q1, v1, a1, aa1, lam_hat, q, coefficients, rtol, xtol, max_iterations, modified, reuse_below, R,
        U, B, kl, ku, piv, last, order, work, dx,
    )  # fmt: skip
    return (
        verdict, it, r, worst, factorizations, (q1, v1, a1, aa1, lam_hat), coefficients[3], energies(args, q1, v1)
    )  # fmt: skip


@njit(cache=True)
def _raises_energy(T, U, V, energy, energy_growth):
    """Whether a step to energies T, U, V from the total `energy` creates energy (beyond round-off)."""
    return T + U + V - energy > energy_growth * (abs(T) + abs(U) + abs(V))


@njit(cache=True)
def _advance_banded(
    args, q, v, a, aa, lam, t, times, energy, energy_growth, params, rtol, xtol, max_iterations, modified,
    reuse_below, R, U, B, kl, ku, piv, last, order, work, dx, Ma, iterations, residuals,
):  # fmt: skip
    """Steps from t to times[0], times[1], ... while each converges and keeps the energy (_Stepper.advance).

    Returns the steps done, the state and energy after them, factorizations and Newton iterations
    of all attempts, and the verdict, residual and worst unknown of the step that failed
    (CONVERGED if none did); iterations and residuals of the steps done go into the arrays given.
    """
    factorizations = attempted = 0
    for k in range(times.shape[0]):
        verdict, it, r, worst, nf, state, scale, (T, Ue, V) = _step_banded(
            args, q, v, a, aa, lam, times[k] - t, params, rtol, xtol, max_iterations, modified, reuse_below, R,
            U, B, kl, ku, piv, last, order, work, dx, Ma,
        )  # fmt: skip
        factorizations += nf
        attempted += it
        if verdict == CONVERGED and _raises_energy(T, Ue, V, energy, energy_growth):
            verdict, worst = RAISES_ENERGY, 0
        if verdict != CONVERGED:
            return k, q, v, a, aa, lam, energy, factorizations, attempted, verdict, r, worst
        q, v, a, aa, lam_hat = state
        lam = lam_hat * scale
        energy = T + Ue + V
        t = times[k]
        iterations[k] = it
        residuals[k] = r
    return times.shape[0], q, v, a, aa, lam, energy, factorizations, attempted, CONVERGED, 0.0, 0


@njit(cache=True)
def _newton_banded(
    args, q1, v1, a1, aa1, lam_hat, q, coefficients, rtol, xtol, max_iterations, modified, reuse_below, R,
    U, B, kl, ku, piv, last, order, work, dx,
):  # fmt: skip
    """Newton's loop of one step, compiled, with the banded solver; returns verdict, iterations, r, worst, LUs.

    args are the System's kernel_args_for the band U, so evaluate writes Newton's matrix into U.
    """
    n = q1.shape[0]
    N = R.shape[0]
    data = U.reshape(-1)
    ldlt = False  # Newton's matrix is symmetric: LDL^T without pivoting, LU if that fails
    beta_p, scale = coefficients[0], coefficients[3]
    dq_norm = r_min = r_prev = np.inf
    factorizations = 0
    for it in range(max_iterations + 1):
        fresh = _fresh_matrix(it, dq_norm, modified, reuse_below, coefficients)
        final = _likely_final(it, dq_norm, xtol, coefficients)
        evaluate(args, q1, a1, lam_hat, scale, beta_p, R, data, fresh and not final)
        r, c = _residual_norms(R, n, coefficients)
        if it == 0 and r > RESTART_RESIDUAL:
            r, c = _start_at_rest(args, q1, v1, a1, aa1, lam_hat, q, coefficients, R, data, dx, work[:N], r, c)
        verdict = _verdict(it, r, r_prev, r_min, c, dq_norm, rtol, xtol, coefficients[5], max_iterations)
        if verdict != ITERATE:
            return verdict, it, r, int(np.argmax(np.abs(R))), factorizations
        if fresh and final:
            evaluate(args, q1, a1, lam_hat, scale, beta_p, R, data, True)
        r_prev, r_min = r, min(r_min, r)
        if fresh:
            ldlt, info = band_ldlt(U), 0
            if not ldlt:  # the failed LDL^T spoilt U: assemble again, LU with pivoting
                evaluate(args, q1, a1, lam_hat, scale, beta_p, R, data, True)
                band_from_upper(U, B, kl)
                info = band_factor(B, kl, ku, piv, last)
            ratio = band_pivot_ratio(U[:N], 0) if ldlt else band_pivot_ratio(B, kl)
            if info != 0 or not ratio > 1e-20:
                return SINGULAR, it, r, int(np.argmax(np.abs(R))), factorizations
            factorizations += 1
        for i in range(N):
            work[i] = R[order[i]]
        work[N:] = 0.0
        band_solve_any(U, B, kl, ku, piv, last, ldlt, work)
        for i in range(N):
            dx[order[i]] = work[i]
        dq_prev, dq_norm = dq_norm, _apply_increment(dx, q1, v1, a1, aa1, lam_hat, coefficients, n)
        if _error_estimate_small(it, dq_norm, dq_prev, xtol, coefficients):
            return CONVERGED, it + 1, r, 0, factorizations
    return MAX_ITERATIONS, max_iterations, r_prev, 0, factorizations


def _time_grid(t_end: float, step: float, output_times) -> np.ndarray:
    """Multiples of the step up to t_end, with every output instant inserted exactly."""
    k = int(math.floor(t_end / step * (1 + 1e-12)))
    grid = np.concatenate([np.arange(1, k + 1) * step, np.asarray(output_times, dtype=float), [t_end]])
    grid = np.unique(grid[grid > 0])
    keep = np.concatenate([[True], np.diff(grid) > 1e-9 * step])
    grid = grid[keep]
    grid[-1] = t_end
    return grid


def solve_dynamic(
    system: System,
    t_end: float,
    step: float,
    integrator: GeneralizedAlpha | None = None,
    newton: Newton | None = None,
    output_times=None,
    max_step_halvings: int = 30,
    energy_growth: float = 1e-3,
    linear_solver: str = "auto",
    step_control: StepControl | None = None,
    progress=None,
) -> Trajectory:
    """Integrate from rest in the undeformed state to t_end with steps of `step`.

    output_times: instants to record (hit exactly); None records every step (and t = 0).
    step_control: adaptive steps with error control, starting from `step`; None: fixed steps.
    A step is halved and retried when Newton fails, or when it would raise the total energy by
    more than `energy_growth` times the energy scale (|T| + |U| + |V|): generalized-alpha does not
    create energy, so such a step has converged to a spurious solution. After max_step_halvings
    halvings in a row SolverError is raised; its `trajectory` holds every output instant so far.
    progress(t) is called after every step if given.
    """
    integrator = integrator or GeneralizedAlpha()
    newton = newton or Newton()
    if not (step > 0 and t_end > 0 and math.isfinite(step) and math.isfinite(t_end)):
        raise ValueError(f"t_end and step must be positive, got t_end={t_end}, step={step}")
    record_every_step = output_times is None
    outputs = np.array([] if output_times is None else sorted(output_times), dtype=float)
    if outputs.size and (outputs[0] < 0 or outputs[-1] > t_end * (1 + 1e-12)):
        raise ValueError(f"output instants must lie in [0, t_end = {t_end}], got {list(outputs)}")
    stepper = _Stepper(system, integrator, newton, linear_solver)
    steps = StepRecord()
    records: list[tuple] = []
    reductions: list[tuple[float, float, str]] = []

    def record(t, state):
        q, v, a, _, lam = state
        T, U, V = stepper.energies(q, v)
        C = np.abs(slope_constraint_values(system.cmap, q)).max(initial=0.0)
        records.append((t, q.copy(), v.copy(), a.copy(), lam.copy(), T, U, V, C))

    def trajectory(completed=True, message=""):
        cols = [np.array(c) for c in zip(*records)] if records else [np.zeros(0)] * 9
        t, q, v, a, lam, T, U, V, C = cols
        return Trajectory(
            system, t, q, v, a, lam.reshape(len(records), system.m), T, U, V, C,
            steps, reductions, stepper.n_factorizations, stepper.n_iterations_all, completed, message,
        )  # fmt: skip

    state = stepper.initial_state()
    energy = sum(stepper.energies(state[0], state[1]))
    t = 0.0
    if record_every_step or np.any(np.abs(outputs) <= 1e-12):
        record(0.0, state)
    adaptive = step_control is not None
    targets = (
        np.unique(np.concatenate([outputs[outputs > 0], [t_end]])) if adaptive else _time_grid(t_end, step, outputs)
    )
    wanted = np.array([record_every_step or bool(np.any(np.abs(outputs - tt) <= 1e-9 * step)) for tt in targets])
    # fixed steps with the banded solver run in compiled stretches up to the next output instant;
    # a step that fails there goes on below, where it is halved
    compiled_stretches = not adaptive and progress is None and isinstance(stepper.solver, BandedLU)
    h_next = step
    i = 0
    while i < targets.shape[0]:
        failed = None
        if compiled_stretches:
            rest = wanted[i:]
            end = i + int(np.argmax(rest)) if rest.any() else targets.shape[0] - 1
            done, state, energy, its, res, failed = stepper.advance(
                state, t, targets[i : end + 1], energy, energy_growth
            )
            if done:
                times = targets[i : i + done]
                steps.t.extend(times.tolist())
                steps.h.extend(np.diff(times, prepend=t).tolist())
                steps.iterations.extend(its.tolist())
                steps.residual.extend(res.tolist())
                t, i = float(times[-1]), i + done
                if wanted[i - 1]:
                    record(t, state)
            if i > end:
                continue
        t_next = targets[i]
        h = h_next if adaptive else t_next - t
        depth = 0
        while t < t_next - 1e-12 * t_next:
            h = min(h, t_next - t)
            try:
                if failed is not None:  # the attempt at the full step, made in the compiled stretch
                    failed, failure = None, failed
                    raise failure
                *new, its, r, (T, U, V) = stepper.step(*state, h)
                if _raises_energy(T, U, V, energy, energy_growth):
                    raise stepper.failure(RAISES_ENERGY, r, 0)
                if adaptive:
                    g = integrator
                    error = h * h * abs(g.beta - 1.0 / 6.0) * np.abs(new[2] - state[2]).max()
                    ratio = error / (step_control.tol * stepper.x_scale)
                    if ratio > 1.0:
                        reductions.append((t, h, f"local error {ratio:.2f} times the tolerance"))
                        h *= step_control.factor(ratio)
                        continue
                    h_next = min(h * step_control.factor(ratio), step_control.max_step)
            except _Failure as fail:
                if depth < max_step_halvings:
                    reductions.append((t, h, fail.why))
                    h /= 2.0
                    depth += 1
                    continue
                message = (
                    f"dynamics: Newton failed at t = {t:.6g} s with step {h:.3e} s after {depth} halvings: "
                    f"{fail.why}; relative residual {fail.residual:.3e}, largest at the "
                    f"{system.describe(fail.worst)}. Output up to t = {t:.6g} s is kept."
                )
                err = SolverError(message)
                err.trajectory = trajectory(False, message)
                raise err from None
            state, energy = tuple(new), T + U + V
            t_taken = t
            t = t_next if abs(t + h - t_next) <= 1e-12 * t_next else t + h
            steps.t.append(t)
            steps.h.append(t - t_taken)
            steps.iterations.append(its)
            steps.residual.append(r)
            if adaptive:
                h = h_next
            if progress is not None:
                progress(t)
        if wanted[i]:
            record(t_next, state)
        i += 1
    return trajectory()
