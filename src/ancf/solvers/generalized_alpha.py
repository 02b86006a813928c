"""Generalized-alpha for the index-3 DAE M q'' + C_q^T lam = F_ext(q, t) - F_int(q), C(q, t) = 0.

Arnold & Bruels (2007): with the auxiliary acceleration aa,

    q1 = q + h v + h^2 (1/2 - beta) aa + h^2 beta aa1
    v1 = v + h (1 - gamma) aa + h gamma aa1
    (1 - alpha_m) aa1 + alpha_m aa = (1 - alpha_f) a1 + alpha_f a

and the equations of motion and constraints hold exactly at t + h. Newton (ancf.solvers.newton)
solves for q1 and lam1 with the exact tangent beta' M + K + (C_q^T lam)_q. The constraint rows and
the multipliers are scaled by beta' m + k (typical mass and stiffness entries of the coordinates
the constraints couple) so that Newton's matrix stays well conditioned as h -> 0 and on fine
meshes (Bottasso, Bauchau & Cardona 2007). Chung-Hulbert parameters from the spectral radius at
infinity rho_inf; rho_inf = 1 is the trapezoidal rule (no numerical damping). Loads and drives are
evaluated at the step's end t + h; the work they do is summed over the steps (trapezoidal rule), so
that the total energy less that work is what the integrator conserves.
"""

import math
import time
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np
from numba import njit

from ancf.assembly import csr_matvec_add
from ancf.errors import Interrupted, SolverError, caused_by_ctrl_c
from ancf.initial import constraint_acceleration, constraint_velocity
from ancf.linalg import factor_and_solve
from ancf.loads import applied_scale, step_work
from ancf.solution import StepRecord, Trajectory
from ancf.solvers.newton import (
    CONVERGED,
    FAILURES,
    RAISES_ENERGY,
    Iteration,
    Newton,
    solve_newton,
    work,
)
from ancf.system import System, constraint_rows, drive_work, energies, evaluate, reaction_scale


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


class Scheme(NamedTuple):
    """The integrator's constants in compiled form."""

    alpha_m: float
    alpha_f: float
    beta: float
    gamma: float
    typical_mass: float
    typical_stiffness: float
    size: float  # 1 + the structure's size
    driven: bool  # whether drives move constraints in time (their reactions set the force scale)
    working: bool  # whether anything does work outside the potential (loads with amplitudes, moments, drives)


class _Failure(Exception):
    """A step did not converge: why, the relative residual, and the worst unknown."""

    def __init__(self, why: str, residual: float, worst: int):
        super().__init__(why)
        self.why, self.residual, self.worst = why, residual, worst


@njit(cache=True)
def _dot(x, y):
    """x . y compiled: BLAS threads on vectors this short cost more than they save, badly so on a busy machine."""
    v = 0.0
    for i in range(x.shape[0]):
        v += x[i] * y[i]
    return v


@njit(cache=True, inline="always")
def _iteration(eq, scheme, q, lam, a, h, t1, Ma):
    """Newton's Iteration of a step of size h to the time t1 from coordinates q, multipliers lam and
    accelerations a.

    The reference force of the residual is the largest of the applied load at t1, |M a| and, with
    drives, the constraints' reactions at the step's start with the force a drive needs to move q to t1.
    """
    beta_p = (1.0 - scheme.alpha_m) / ((1.0 - scheme.alpha_f) * scheme.beta * h * h)
    Ma[:] = 0.0
    csr_matvec_add(eq.mass_csr.indptr, eq.mass_csr.indices, eq.mass_csr.data, a, Ma)
    scale = beta_p * scheme.typical_mass + scheme.typical_stiffness
    F_ref = max(applied_scale(eq.loads, t1), np.sqrt(_dot(Ma, Ma)), 1e-300)
    if scheme.driven:
        F_ref = max(F_ref, reaction_scale(eq, q, t1, lam, scale))
    return Iteration(
        beta_p, scheme.gamma / (scheme.beta * h), 1.0 / (scheme.beta * h * h), scale, F_ref, scheme.size, 1.0, t1, True
    )


@njit(cache=True, inline="always")
def _predict(q, v, a, aa, lam, h, scheme, it):
    """Newton's start (q1, v1, a1, aa1, lam / scale): constant acceleration.

    On fine meshes, where this is far off after a spiky start, Newton restarts from rest.
    """
    am, beta, gamma = scheme.alpha_m, scheme.beta, scheme.gamma
    a1 = a.copy()
    aa1 = (a - am * aa) / (1.0 - am)
    q1 = q + h * v + h * h * ((0.5 - beta) * aa + beta * aa1)
    v1 = v + h * ((1.0 - gamma) * aa + gamma * aa1)
    return q1, v1, a1, aa1, lam / it.scale


@njit(cache=True, inline="always")
def _step(eq, solver, q, v, a, aa, lam, t, t1, scheme, settings, newton_work, Ma):
    """One step from t to t1 (predictor, Newton, energies), inlined into _advance, the one compiled entry.

    Returns verdict, iterations, r, worst, factorizations, the state (q1, v1, a1, aa1, lam / scale),
    the scale, the energies (T, U, V) at the new state and the work of the loads and drives over the step.
    """
    h = t1 - t
    it = _iteration(eq, scheme, q, lam, a, h, t1, Ma)
    q1, v1, a1, aa1, lam_hat = _predict(q, v, a, aa, lam, h, scheme, it)
    verdict, k, r, worst, factorizations = solve_newton(
        eq, solver, it, settings, q, q1, v1, a1, aa1, lam_hat, newton_work
    )
    work = 0.0
    if verdict == CONVERGED and scheme.working:
        work = step_work(eq.loads, q, q1, t, t1)
        if scheme.driven:
            work += drive_work(eq, q, q1, t, t1, lam, lam_hat * it.scale)
    state = (q1, v1, a1, aa1, lam_hat)
    return verdict, k, r, worst, factorizations, state, it.scale, energies(eq, q1, v1), work


@njit(cache=True)
def _raises_energy(T, U, V, work, energy, energy_growth, energy_floor):
    """Whether a step to energies T, U, V with the work done since t = 0 from the total `energy` (less
    the work before the step) creates energy beyond round-off: more than energy_growth times the
    energy scale |T| + |U| + |V|, or than energy_floor if larger."""
    return T + U + V - work - energy > energy_growth * max(abs(T) + abs(U) + abs(V), energy_floor)


@njit(cache=True)
def _advance(
    eq, solver, q, v, a, aa, lam, t, times, energy, work, energy_growth, energy_floor, scheme, settings,
    newton_work, Ma, iterations, residuals,
):  # fmt: skip
    """Steps from t to times[0], times[1], ... while each converges and keeps the energy (_Stepper.steps).

    Returns the steps done, the state, the total energy (less the work) and the work after them,
    factorizations and Newton iterations of all attempts, and the verdict, residual and worst
    unknown of the step that failed (CONVERGED if none did); iterations and residuals of the steps
    done go into the arrays given.
    """
    factorizations = attempted = 0
    for k in range(times.shape[0]):
        verdict, it, r, worst, nf, state, scale, (T, Ue, V), step_work_done = _step(
            eq, solver, q, v, a, aa, lam, t, times[k], scheme, settings, newton_work, Ma
        )
        factorizations += nf
        attempted += it
        if verdict == CONVERGED and _raises_energy(
            T, Ue, V, work + step_work_done, energy, energy_growth, energy_floor
        ):
            verdict, worst = RAISES_ENERGY, 0
        if verdict != CONVERGED:
            return k, q, v, a, aa, lam, energy, work, factorizations, attempted, verdict, r, worst
        q, v, a, aa, lam_hat = state
        lam = lam_hat * scale
        work += step_work_done
        energy = T + Ue + V - work
        t = times[k]
        iterations[k] = it
        residuals[k] = r
    return times.shape[0], q, v, a, aa, lam, energy, work, factorizations, attempted, CONVERGED, 0.0, 0


@dataclass
class Checkpoint:
    """Everything solve_dynamic needs to go on from an accepted step as if it had never stopped
    (`resume=`): the time, the state, the energy, what was recorded and counted so far, and the
    run's settings, which a resumed run must repeat."""

    t: float
    state: tuple  # q, v, a, aa (the auxiliary acceleration), lam
    energy: float  # total, less the work of the loads and drives
    work: float  # of the time-varying loads, the moments and the drives since t = 0
    h_next: float
    records: list
    steps: StepRecord
    reductions: list
    counters: tuple  # factorizations, Newton iterations of all attempts, perturbed pivots
    settings: dict


class _Stepper:
    """State and preallocated work arrays of one generalized-alpha integration."""

    def __init__(self, system: System, method: GeneralizedAlpha, newton: Newton, linear_solver: str):
        self.system, self.method, self.newton = system, method, newton
        self.plan = plan = system.linear_solver(linear_solver)
        self.solver = plan.state()
        self.eq = system.equations(plan)
        self.n_factorizations = 0
        self.n_iterations_all = 0
        m_typical, k_typical = system.typical_mass_and_stiffness()
        self.size = 1.0 + system.size
        g = method
        driven = system.driven
        working = driven or system.loads_vary
        self.scheme = Scheme(g.alpha_m, g.alpha_f, g.beta, g.gamma, m_typical, k_typical, self.size, driven, working)
        self.settings = newton.compiled()
        self.work = work(system.N, newton.max_iterations)
        self.Ma = np.empty(system.n)
        # the energy of round-off strains (strain sqrt(2 eps) in every member): below it, energy
        # differences are noise (a structure at rest without loads has energies of 1e-24 J)
        self.energy_floor = np.finfo(float).eps * sum(m.EA * m.length for m in system.structure.members)

    def energies(self, q, v) -> tuple[float, float, float]:
        """Kinetic, strain, and potential energy of gravity and the constant forces."""
        return energies(self.eq, q, v)

    def perturbed_pivots(self) -> int:
        """Tiny pivots the linear solver replaced so far (a solver that pivots replaces none)."""
        counter = getattr(self.solver, "perturbed", None)
        return 0 if counter is None else int(counter[0])

    def counters(self) -> tuple[int, int, int]:
        return self.n_factorizations, self.n_iterations_all, self.perturbed_pivots()

    def restore_counters(self, counters: tuple[int, int, int]) -> None:
        self.n_factorizations, self.n_iterations_all, perturbed = counters
        counter = getattr(self.solver, "perturbed", None)
        if counter is not None:
            counter[0] = perturbed

    def initial_state(self, q: np.ndarray, v: np.ndarray):
        """The state at q, v and t = 0 with consistent accelerations and multipliers:
        [[M, C_q^T], [C_q, 0]] [a, lam] = [F_ext - F_int, gamma] (ancf.initial.constraint_acceleration)."""
        s, eq = self.system, self.eq
        n = s.n
        scale = self.scheme.typical_mass
        R = np.zeros(s.N)
        evaluate(eq, q, q, np.zeros(s.m), scale, 0.0, 1.0, 0.0, R, R[:0], False, False)  # F_int - F_ext
        R[n:] = -scale * constraint_acceleration(s, q, v)  # (the constraint rows are scaled)

        def assemble(storage):
            storage[:] = eq.mass
            constraint_rows(eq, q, 0.0, np.zeros(s.m), scale, np.zeros(s.N), storage)

        x = -factor_and_solve(self.plan, assemble, R)
        return q.copy(), v.copy(), x[:n].copy(), x[:n].copy(), x[n:] * scale

    def step(self, state, t, h, energy, work, energy_growth):
        """One step of size h from state (q, v, a, aa, lam) at t with the total `energy` (less the
        `work` done): the new state, iterations, residual, energy and work; raises the _Failure if
        Newton fails or the step raises the energy."""
        _, new, energy, work, iterations, residuals, failure = self.steps(
            state, t, np.array([t + h]), energy, work, energy_growth
        )
        if failure is not None:
            raise failure
        return new, int(iterations[0]), float(residuals[0]), energy, work

    def failure(self, verdict, residual, worst) -> _Failure:
        """The failure of a step that ended with this verdict."""
        return _Failure(FAILURES[verdict].format(self.newton.max_iterations), residual, worst)

    def steps(self, state, t, times, energy, work, energy_growth):
        """Steps from t to each of times in one compiled call, up to the first that fails or raises
        the energy (left undone): steps done, state, energy, work, the iterations and residuals of
        the steps done, and the failure of the next (None if all done)."""
        iterations, residuals = np.zeros(times.shape[0], dtype=np.int64), np.zeros(times.shape[0])
        done, *state, energy, work, factorizations, attempted, verdict, r, worst = _advance(
            self.eq, self.solver, *state, float(t), np.ascontiguousarray(times, dtype=float), energy, work,
            energy_growth, self.energy_floor, self.scheme, self.settings, self.work, self.Ma, iterations, residuals,
        )  # fmt: skip
        self.n_factorizations += factorizations
        self.n_iterations_all += attempted
        failure = None if verdict == CONVERGED else self.failure(verdict, r, worst)
        return done, tuple(state), energy, work, iterations[:done], residuals[:done], failure


STRETCH = 4096  # fixed steps per compiled call at most: the time grid is made a stretch at a time
STRETCH_SECONDS = 0.2  # wall time of a compiled stretch at most: progress shown, Ctrl-C seen, this often


def _close(times: np.ndarray, tolerance: float) -> np.ndarray:
    """Sorted times without the points closer than tolerance to the one before (the first is kept)."""
    times = np.unique(times)
    return times[np.concatenate([[True], np.diff(times) > tolerance])] if times.size else times


def _time_grid(t_end: float, step: float, outputs: np.ndarray, stretch: int = STRETCH):
    """The multiples of the step up to t_end with every output instant inserted exactly, t_end the
    last, a stretch of about `stretch` steps at a time (so that memory does not grow with the steps).
    Stretches are cut half a step after a multiple: no two points closer than 1e-9 step lie in two."""
    tolerance = 1e-9 * step
    outputs = _close(outputs[outputs > 0], tolerance)
    last = int(math.floor(t_end / step * (1 + 1e-12)))
    for first in range(0, max(last, 1), stretch):
        end = min(first + stretch, last)
        low, high = (first + 0.5) * step if first else 0.0, (end + 0.5) * step if end < last else math.inf
        inside = outputs[(outputs > low) & (outputs <= high)]
        grid = np.concatenate([np.arange(first + 1, end + 1) * step, inside, [t_end] if end == last else []])
        grid = _close(grid[grid > 0], tolerance)
        if end == last:
            grid[-1] = t_end
        yield grid


def _wanted(targets: np.ndarray, outputs: np.ndarray, tolerance: float) -> np.ndarray:
    """Which targets are output instants (within tolerance of one); outputs sorted."""
    if not outputs.size:
        return np.zeros(targets.shape, dtype=bool)
    k = np.searchsorted(outputs, targets)
    below, above = outputs[np.clip(k - 1, 0, outputs.size - 1)], outputs[np.clip(k, 0, outputs.size - 1)]
    return np.minimum(np.abs(below - targets), np.abs(above - targets)) <= tolerance


def _initial_coordinates(system: System, initial) -> tuple[np.ndarray, np.ndarray]:
    """(q, v) at t = 0, checked against the joints and drives: the reference at rest if initial is None."""
    if initial is None:
        q, v = system.q0, np.zeros(system.n)
        if not system.driven:  # the reference at rest keeps the joints' constraints
            return q, v
    else:
        q, v = (np.array(x, dtype=float) for x in initial)
        if q.shape != (system.n,) or v.shape != (system.n,):
            raise ValueError(
                f"initial: q and v must each have the {system.n} reduced coordinates, got {q.shape}, {v.shape}"
            )
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            raise ValueError("initial: q and v must be finite")
    position = system.constraint_violation(q)
    velocity = constraint_velocity(system, q, v) / (1.0 + np.abs(v).max())
    if max(position, velocity) > 1e-8:
        start = "the reference at rest" if initial is None else "the initial state"
        hint, which = "", "joints'"
        if system.driven:
            which = "joints' and drives'"
            hint = (
                ": a drive that moves at t = 0 needs a start that moves with it (initial velocities, e.g. "
                "ancf.rigid_velocity with the drive's angular_velocity; in a model file [analysis] "
                "angular_velocity), or a motion that starts from rest (spin_up)"
            )
        raise ValueError(
            f"initial: {start} violates the {which} constraints at t = 0 by {position:.3g} (C) "
            f"and {velocity:.3g} (C_q v + C_t){hint}"
        )
    return q, v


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
    *,
    step_history: bool = True,
    compiled: bool = True,
    checkpoint=None,
    checkpoint_seconds: float = 30.0,
    resume: Checkpoint | None = None,
    initial=None,
) -> Trajectory:
    """Integrate from t = 0 to t_end with steps of `step`, from rest in the undeformed state or
    from initial = (q, v): reduced coordinates and velocities (ancf.rigid_velocity for a rigid
    motion, a StaticSolution's q for a start from equilibrium).

    output_times: instants to record (hit exactly); None records every step (and t = 0).
    step_control: adaptive steps with error control, starting from `step`; None: fixed steps.
    A step is halved and retried when Newton fails, or when it would raise the total energy by
    more than `energy_growth` times the energy scale (|T| + |U| + |V|, at least the energy of
    round-off strains): generalized-alpha does not create energy, so such a step has converged to
    a spurious solution. After max_step_halvings halvings in a row SolverError is raised; its
    `trajectory` holds every output instant so far. progress(t) is called about every
    STRETCH_SECONDS of wall time and at the output instants. step_history=False keeps only the counts of the steps
    (Trajectory.steps), so memory does not grow with them; compiled=False takes every fixed step
    from Python instead of in compiled stretches (the same steps, slower: for checking).
    checkpoint(Checkpoint) is called about every checkpoint_seconds of wall time after an accepted
    step; solve_dynamic(..., resume=that checkpoint) with the same arguments goes on from there and
    ends with the trajectory of an uninterrupted run, bit for bit.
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
    settings = dict(
        coordinates=system.n, multipliers=system.m, t_end=t_end, step=step, integrator=integrator, newton=newton,
        outputs=outputs.tolist(), record_every_step=record_every_step, max_step_halvings=max_step_halvings,
        energy_growth=energy_growth, linear_solver=stepper.plan.describe(), step_control=step_control,
        step_history=step_history, initial=None if initial is None else [np.asarray(x).tolist() for x in initial],
    )  # fmt: skip
    if resume is not None and resume.settings != settings:
        changed = sorted(k for k in settings if resume.settings.get(k) != settings[k])
        raise ValueError(f"the checkpoint is of another run: {', '.join(changed)} differ")
    steps = StepRecord(step_history) if resume is None else resume.steps.copy()
    records: list[tuple] = [] if resume is None else list(resume.records)
    reductions: list[tuple[float, float, str]] = [] if resume is None else list(resume.reductions)

    def record(t, state):
        q, v, a, _, lam = state
        T, U, V = stepper.energies(q, v)
        C = system.constraint_violation(q, t)
        records.append((t, q.copy(), v.copy(), a.copy(), lam.copy(), T, U, V, work, C))

    def trajectory(completed=True, message=""):
        cols = [np.array(c) for c in zip(*records)] if records else [np.zeros(0)] * 10
        t, q, v, a, lam, T, U, V, W, C = cols
        return Trajectory(
            system, t, q, v, a, lam.reshape(len(records), system.m), T, U, V, W, C,
            steps, reductions, stepper.n_factorizations, stepper.n_iterations_all, stepper.perturbed_pivots(),
            completed, message,
        )  # fmt: skip

    if resume is None:
        state = stepper.initial_state(*_initial_coordinates(system, initial))
        energy, work, t, h_next = sum(stepper.energies(state[0], state[1])), 0.0, 0.0, step
        if record_every_step or np.any(np.abs(outputs) <= 1e-12):
            record(0.0, state)
    else:
        state, energy, work = tuple(x.copy() for x in resume.state), resume.energy, resume.work
        t, h_next = resume.t, resume.h_next
        stepper.restore_counters(resume.counters)
    saved = time.perf_counter()

    def save_now():
        nonlocal saved
        if checkpoint is not None and time.perf_counter() - saved >= checkpoint_seconds:
            copies = tuple(x.copy() for x in state)
            counters = stepper.counters()
            checkpoint(
                Checkpoint(
                    t, copies, energy, work, h_next, list(records), steps.copy(), list(reductions), counters, settings
                )
            )
            saved = time.perf_counter()

    adaptive = step_control is not None
    if adaptive:
        stretches = [np.unique(np.concatenate([outputs[outputs > 0], [t_end]]))]
    else:
        stretches = _time_grid(t_end, step, outputs)
    # fixed steps run in compiled stretches up to the next output instant (or progress call); a
    # step that fails there goes on below, where it is halved
    compiled_stretches = compiled and not adaptive
    longest = 16  # steps in the first compiled stretch; then as many as take STRETCH_SECONDS
    try:
        for targets in stretches:
            wanted = np.ones(targets.shape, dtype=bool) if record_every_step else _wanted(targets, outputs, 1e-9 * step)
            i = int(np.searchsorted(targets, t, side="right"))  # 0 but after a resume
            while i < targets.shape[0]:
                failed = None
                if compiled_stretches:
                    rest = wanted[i : i + longest]
                    end = i + (int(np.argmax(rest)) if rest.any() else rest.shape[0] - 1)
                    started = time.perf_counter()
                    done, state, energy, work, its, res, failed = stepper.steps(
                        state, t, targets[i : end + 1], energy, work, energy_growth
                    )
                    if done:
                        per_step = (time.perf_counter() - started) / done
                        longest = int(min(STRETCH, max(16, STRETCH_SECONDS / max(per_step, 1e-9))))
                        times = targets[i : i + done]
                        steps.add(times, np.diff(times, prepend=t), its, res)
                        t, i = float(times[-1]), i + done
                        if wanted[i - 1]:
                            record(t, state)
                        if progress is not None:
                            progress(t)
                        if failed is None:  # (else the failed attempt, counted, would be made again)
                            save_now()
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
                        new, its, r, new_energy, new_work = stepper.step(state, t, h, energy, work, energy_growth)
                        if adaptive:
                            g = integrator
                            error = h * h * abs(g.beta - 1.0 / 6.0) * np.abs(new[2] - state[2]).max()
                            ratio = error / (step_control.tol * stepper.size)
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
                            f"{system.describe_unknown(fail.worst)}. Output instants kept in err.trajectory: "
                            f"{len(records)}."
                        )
                        err = SolverError(message)
                        err.trajectory = trajectory(False, message)
                        raise err from None
                    state, energy, work = new, new_energy, new_work
                    t_taken = t
                    t = t_next if abs(t + h - t_next) <= 1e-12 * t_next else t + h
                    steps.add([t], [t - t_taken], [its], [r])
                    if adaptive:
                        h = h_next
                        save_now()  # (a fixed step halved goes on with the halved step: not from a checkpoint)
                    if progress is not None:
                        progress(t)
                if wanted[i]:
                    record(t_next, state)
                i += 1
                save_now()
    except (KeyboardInterrupt, SystemError) as stop:
        if not caused_by_ctrl_c(stop):
            raise
        message = f"dynamics: interrupted at t = {t:.6g} s. Output instants kept in err.trajectory: {len(records)}."
        err = Interrupted(message)
        err.trajectory = trajectory(False, message)
        raise err from None
    return trajectory()
