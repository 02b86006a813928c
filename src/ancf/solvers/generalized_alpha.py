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


class State(NamedTuple):
    """The integrator's state at one instant (arrays, compiled or not)."""

    q: np.ndarray  # coordinates
    v: np.ndarray  # velocities
    a: np.ndarray  # accelerations
    aa: np.ndarray  # the auxiliary acceleration of generalized-alpha
    lam: np.ndarray  # multipliers: physical, but scaled (divided by Iteration.scale) while Newton solves


class Balance(NamedTuple):
    """The energy bookkeeping: the total energy less the work, which the integrator conserves, and the
    work of the time-varying loads, the moments and the drives since t = 0."""

    energy: float
    work: float


class EnergyCheck(NamedTuple):
    """A converged step creates energy (a spurious solution) when it raises the total energy by more
    than growth times the energy scale |T| + |U| + |V|, or than floor if that is larger."""

    growth: float
    floor: float


class _StepResult(NamedTuple):
    """One compiled step: Newton's outcome, the new state, its energies and the work over the step."""

    verdict: int
    iterations: int
    residual: float  # relative, at the last evaluation
    worst: int  # the unknown with the largest residual
    factorizations: int
    state: State
    kinetic: float
    strain: float
    potential: float
    work: float


class _Stretch(NamedTuple):
    """What _advance did: the steps done and the state and balance after them, the factorizations
    and Newton iterations of all attempts, and the verdict, residual and worst unknown of the step
    that failed (CONVERGED if none did)."""

    done: int
    state: State
    balance: Balance
    factorizations: int
    attempted: int
    verdict: int
    residual: float
    worst: int

    @classmethod
    def from_flat(cls, flat: tuple) -> "_Stretch":
        """The stretch from _flat's plain tuple (what the compiled entry hands to Python)."""
        done, q, v, a, aa, lam, energy, work, *rest = flat
        return cls(done, State(q, v, a, aa, lam), Balance(energy, work), *rest)


@njit(cache=True, inline="always")
def _flat(s):
    """A _Stretch as a plain tuple: the compiled entry returns no named tuple, because building one
    for Python unpickles its class, and a Ctrl-C arriving just then crashes the process."""
    st = s.state
    return (s.done, st.q, st.v, st.a, st.aa, st.lam, s.balance.energy, s.balance.work, s.factorizations,
            s.attempted, s.verdict, s.residual, s.worst)  # fmt: skip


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
def _iteration(eq, scheme, state, h, t1, Ma):
    """Newton's Iteration of a step of size h to the time t1 from the state (physical multipliers).

    The reference force of the residual is the largest of the applied load at t1, |M a| and, with
    drives, the constraints' reactions at the step's start with the force a drive needs to move q to t1.
    """
    beta_p = (1.0 - scheme.alpha_m) / ((1.0 - scheme.alpha_f) * scheme.beta * h * h)
    Ma[:] = 0.0
    csr_matvec_add(eq.mass_csr.indptr, eq.mass_csr.indices, eq.mass_csr.data, state.a, Ma)
    scale = beta_p * scheme.typical_mass + scheme.typical_stiffness
    F_ref = max(applied_scale(eq.loads, t1), np.sqrt(_dot(Ma, Ma)), 1e-300)
    if scheme.driven:
        F_ref = max(F_ref, reaction_scale(eq, state.q, t1, state.lam, scale))
    return Iteration(
        beta_p, scheme.gamma / (scheme.beta * h), 1.0 / (scheme.beta * h * h), scale, F_ref, scheme.size, 1.0, t1, True
    )


@njit(cache=True, inline="always")
def _predict(state, h, scheme, scale):
    """Newton's start, with the multipliers scaled: constant acceleration.

    On fine meshes, where this is far off after a spiky start, Newton restarts from rest.
    """
    am, beta, gamma = scheme.alpha_m, scheme.beta, scheme.gamma
    q, v, a, aa = state.q, state.v, state.a, state.aa
    aa1 = (a - am * aa) / (1.0 - am)
    q1 = q + h * v + h * h * ((0.5 - beta) * aa + beta * aa1)
    v1 = v + h * ((1.0 - gamma) * aa + gamma * aa1)
    return State(q1, v1, a.copy(), aa1, state.lam / scale)


@njit(cache=True, inline="always")
def _step(eq, solver, scheme, settings, state, t, t1, newton_work, Ma):
    """One step from t to t1 (predictor, Newton, energies), inlined into _advance, the one compiled entry."""
    h = t1 - t
    it = _iteration(eq, scheme, state, h, t1, Ma)
    new = _predict(state, h, scheme, it.scale)
    verdict, k, r, worst, factorizations = solve_newton(
        eq, solver, it, settings, state.q, new.q, new.v, new.a, new.aa, new.lam, newton_work
    )
    lam1 = new.lam * it.scale
    work = 0.0
    if verdict == CONVERGED and scheme.working:
        work = step_work(eq.loads, state.q, new.q, t, t1)
        if scheme.driven:
            work += drive_work(eq, state.q, new.q, t, t1, state.lam, lam1)
    T, U, V = energies(eq, new.q, new.v)
    return _StepResult(verdict, k, r, worst, factorizations, State(new.q, new.v, new.a, new.aa, lam1), T, U, V, work)


@njit(cache=True)
def _raises_energy(step, balance, check):
    """Whether the step, from the balance before it, creates energy beyond round-off (EnergyCheck)."""
    T, U, V = step.kinetic, step.strain, step.potential
    return T + U + V - (balance.work + step.work) - balance.energy > check.growth * max(
        abs(T) + abs(U) + abs(V), check.floor
    )


@njit(cache=True)
def _advance(eq, solver, scheme, settings, check, state, balance, t, times, newton_work, Ma, iterations, residuals):
    """Steps from t to times[0], times[1], ... while each converges and keeps the energy (_Stepper.steps);
    the iterations and residuals of the steps done go into the arrays given."""
    factorizations = attempted = 0
    for k in range(times.shape[0]):
        step = _step(eq, solver, scheme, settings, state, t, times[k], newton_work, Ma)
        factorizations += step.factorizations
        attempted += step.iterations
        verdict, worst = step.verdict, step.worst
        if verdict == CONVERGED and _raises_energy(step, balance, check):
            verdict, worst = RAISES_ENERGY, 0
        if verdict != CONVERGED:
            return _flat(_Stretch(k, state, balance, factorizations, attempted, verdict, step.residual, worst))
        work = balance.work + step.work
        state, balance = step.state, Balance(step.kinetic + step.strain + step.potential - work, work)
        t = times[k]
        iterations[k] = step.iterations
        residuals[k] = step.residual
    return _flat(_Stretch(times.shape[0], state, balance, factorizations, attempted, CONVERGED, 0.0, 0))


class Counters(NamedTuple):
    """What a run counted beyond its steps."""

    factorizations: int
    iterations_all: int  # Newton iterations of every attempt, failed (halved) steps included
    perturbed_pivots: int


class _Record(NamedTuple):
    """One output instant, named as in Trajectory."""

    t: float
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    lam: np.ndarray
    kinetic: float
    strain: float
    potential: float
    work: float
    constraint_residual: float


@dataclass
class Checkpoint:
    """Everything solve_dynamic needs to go on from an accepted step as if it had never stopped
    (`resume=`): the time, the state, the energy, what was recorded and counted so far, and the
    run's settings, which a resumed run must repeat."""

    t: float
    state: State
    energy: float  # total, less the work of the loads and drives
    work: float  # of the time-varying loads, the moments and the drives since t = 0
    h_next: float
    records: list  # _Record of every output instant so far
    steps: StepRecord
    reductions: list
    counters: Counters
    settings: dict


class _Steps(NamedTuple):
    """Steps taken by _Stepper.steps: the state and balance after them, the Newton iterations and
    residuals of each, and the failure of the step after them (None if all were taken)."""

    state: State
    balance: Balance
    iterations: np.ndarray
    residuals: np.ndarray
    failure: _Failure | None


class _Stepper:
    """The compiled equations, the linear solver and the work arrays of one generalized-alpha integration."""

    def __init__(
        self, system: System, method: GeneralizedAlpha, newton: Newton, linear_solver: str, energy_growth: float
    ):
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
        energy_floor = np.finfo(float).eps * sum(m.EA * m.length for m in system.structure.members)
        self.energy_check = EnergyCheck(energy_growth, energy_floor)

    def energies(self, q, v) -> tuple[float, float, float]:
        """Kinetic, strain, and potential energy of gravity and the constant forces."""
        return energies(self.eq, q, v)

    def perturbed_pivots(self) -> int:
        """Tiny pivots the linear solver replaced so far (a solver that pivots replaces none)."""
        counter = getattr(self.solver, "perturbed", None)
        return 0 if counter is None else int(counter[0])

    def counters(self) -> Counters:
        return Counters(self.n_factorizations, self.n_iterations_all, self.perturbed_pivots())

    def restore_counters(self, counters: Counters) -> None:
        self.n_factorizations, self.n_iterations_all, perturbed = counters
        counter = getattr(self.solver, "perturbed", None)
        if counter is not None:
            counter[0] = perturbed

    def initial_state(self, q: np.ndarray, v: np.ndarray) -> State:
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
        return State(q.copy(), v.copy(), x[:n].copy(), x[:n].copy(), x[n:] * scale)

    def step(self, state: State, t: float, h: float, balance: Balance) -> _Steps:
        """One step of size h from state at t; raises the _Failure if Newton fails or the step raises the energy."""
        taken = self.steps(state, t, np.array([t + h]), balance)
        if taken.failure is not None:
            raise taken.failure
        return taken

    def failure(self, verdict, residual, worst) -> _Failure:
        """The failure of a step that ended with this verdict."""
        return _Failure(FAILURES[verdict].format(self.newton.max_iterations), residual, worst)

    def steps(self, state: State, t: float, times: np.ndarray, balance: Balance) -> _Steps:
        """Steps from t to each of times in one compiled call, up to the first that fails or raises
        the energy (left undone)."""
        iterations, residuals = np.zeros(times.shape[0], dtype=np.int64), np.zeros(times.shape[0])
        stretch = _Stretch.from_flat(_advance(
            self.eq, self.solver, self.scheme, self.settings, self.energy_check, state, balance, float(t),
            np.ascontiguousarray(times, dtype=float), self.work, self.Ma, iterations, residuals,
        ))  # fmt: skip
        self.n_factorizations += stretch.factorizations
        self.n_iterations_all += stretch.attempted
        done, verdict = stretch.done, stretch.verdict
        failure = None if verdict == CONVERGED else self.failure(verdict, stretch.residual, stretch.worst)
        return _Steps(stretch.state, stretch.balance, iterations[:done], residuals[:done], failure)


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


class _Run:
    """One run of solve_dynamic: where it is (time, state, energy balance, next adaptive step), what
    it recorded and counted so far, and the steps that take it on: compiled stretches of fixed
    steps, and steps from Python that are halved when they fail."""

    def __init__(
        self, system: System, stepper: _Stepper, settings: dict, *, step, outputs, record_every_step, step_control,
        max_step_halvings, compiled, progress, checkpoint, checkpoint_seconds, step_history,
    ):  # fmt: skip
        self.system, self.stepper, self.settings = system, stepper, settings
        self.step, self.outputs, self.record_every_step = step, outputs, record_every_step
        self.step_control, self.adaptive = step_control, step_control is not None
        self.max_step_halvings = max_step_halvings
        # fixed steps run in compiled stretches up to the next output instant (or progress call); a
        # step that fails there is halved from Python
        self.compiled_stretches = compiled and not self.adaptive
        self.progress, self.checkpoint, self.checkpoint_seconds = progress, checkpoint, checkpoint_seconds
        self.t, self.h_next = 0.0, step
        self.state: State | None = None  # (state and balance: set by start or resume)
        self.balance: Balance | None = None
        self.records: list[_Record] = []
        self.steps = StepRecord(step_history)
        self.reductions: list[tuple[float, float, str]] = []
        self.start_jump = 0.0  # the drives' rates just after t = 0 less the start's (0 on resuming)
        self.longest = 16  # steps in the first compiled stretch; then as many as take STRETCH_SECONDS
        self.saved = time.perf_counter()  # when the last checkpoint was handed out (or the run started)

    def start(self, q: np.ndarray, v: np.ndarray) -> None:
        """From q, v at t = 0, recorded if it is an output instant. How far v is from the drives'
        rates just after t = 0 is kept (a drive whose rate jumps there gives the start an impulse)."""
        if self.system.driven:
            self.start_jump = constraint_velocity(self.system, q, v, np.nextafter(0.0, 1.0)) / (1.0 + np.abs(v).max())
        self.state = self.stepper.initial_state(q, v)
        self.balance = Balance(sum(self.stepper.energies(self.state.q, self.state.v)), 0.0)
        if self.record_every_step or np.any(np.abs(self.outputs) <= 1e-12):
            self.record(0.0)

    def resume(self, checkpoint: Checkpoint) -> None:
        """From where the checkpoint's run was."""
        self.t, self.h_next = checkpoint.t, checkpoint.h_next
        self.state = State(*(x.copy() for x in checkpoint.state))
        self.balance = Balance(checkpoint.energy, checkpoint.work)
        self.records, self.steps = list(checkpoint.records), checkpoint.steps.copy()
        self.reductions = list(checkpoint.reductions)
        self.stepper.restore_counters(checkpoint.counters)

    def record(self, t: float) -> None:
        """The current state as the output instant t."""
        s = self.state
        T, U, V = self.stepper.energies(s.q, s.v)
        C = self.system.constraint_violation(s.q, t)
        self.records.append(_Record(t, s.q.copy(), s.v.copy(), s.a.copy(), s.lam.copy(), T, U, V, self.balance.work, C))

    def trajectory(self, completed: bool = True, message: str = "") -> Trajectory:
        """The output instants recorded so far."""
        columns = [np.array(c) for c in zip(*self.records)] if self.records else [np.zeros(0)] * len(_Record._fields)
        columns = dict(zip(_Record._fields, columns))
        columns["lam"] = columns["lam"].reshape(len(self.records), self.system.m)
        s = self.stepper
        return Trajectory(
            self.system, **columns, steps=self.steps, reductions=self.reductions, n_factorizations=s.n_factorizations,
            n_iterations_all=s.n_iterations_all, perturbed_pivots=s.perturbed_pivots(), completed=completed,
            message=message,
        )  # fmt: skip

    def stopped(self, error: type[Exception], message: str) -> Exception:
        """The error that ends the run, with the trajectory so far in its `trajectory`."""
        err = error(message)
        err.trajectory = self.trajectory(False, message)
        return err

    def show_progress(self) -> None:
        if self.progress is not None:
            self.progress(self.t)

    def save_checkpoint(self) -> None:
        """Hands a Checkpoint to `checkpoint` if checkpoint_seconds of wall time passed since the last."""
        if self.checkpoint is not None and time.perf_counter() - self.saved >= self.checkpoint_seconds:
            saved = Checkpoint(
                t=self.t, state=State(*(x.copy() for x in self.state)), energy=self.balance.energy,
                work=self.balance.work, h_next=self.h_next, records=list(self.records), steps=self.steps.copy(),
                reductions=list(self.reductions), counters=self.stepper.counters(), settings=self.settings,
            )  # fmt: skip
            self.checkpoint(saved)
            self.saved = time.perf_counter()

    def run(self, t_end: float) -> Trajectory:
        """Steps on to t_end: the whole trajectory, or Interrupted (Ctrl-C) with the one so far."""
        if self.adaptive:
            stretches = [np.unique(np.concatenate([self.outputs[self.outputs > 0], [t_end]]))]
        else:
            stretches = _time_grid(t_end, self.step, self.outputs)
        try:
            for targets in stretches:
                self.run_through(targets)
        except (KeyboardInterrupt, SystemError) as stop:
            if not caused_by_ctrl_c(stop):
                raise
            message = (
                f"dynamics: interrupted at t = {self.t:.6g} s. Output instants kept in err.trajectory: "
                f"{len(self.records)}."
            )
            raise self.stopped(Interrupted, message) from None
        return self.trajectory()

    def run_through(self, targets: np.ndarray) -> None:
        """Steps to each of the targets after t (fixed steps, or the output instants with step control)."""
        outputs, tolerance = self.outputs, 1e-9 * self.step
        wanted = np.ones(targets.shape, dtype=bool) if self.record_every_step else _wanted(targets, outputs, tolerance)
        i = int(np.searchsorted(targets, self.t, side="right"))  # 0 but after a resume
        while i < targets.shape[0]:
            failure = None
            if self.compiled_stretches:
                i, failure = self.compiled_stretch(targets, wanted, i)
                if failure is None:
                    continue
            self.halving_steps(targets[i], failure)
            if wanted[i]:
                self.record(targets[i])
            i += 1
            self.save_checkpoint()

    def compiled_stretch(self, targets: np.ndarray, wanted: np.ndarray, i: int) -> tuple[int, _Failure | None]:
        """Steps to targets[i], targets[i + 1], ... in one compiled call, up to the next wanted one
        and at most `longest`: the index of the first target not reached, and the failure of the
        step to it (None if all were reached)."""
        rest = wanted[i : i + self.longest]
        end = i + (int(np.argmax(rest)) if rest.any() else rest.shape[0] - 1)
        started = time.perf_counter()
        taken = self.stepper.steps(self.state, self.t, targets[i : end + 1], self.balance)
        done = taken.iterations.shape[0]
        if done:
            per_step = (time.perf_counter() - started) / done
            self.longest = int(min(STRETCH, max(16, STRETCH_SECONDS / max(per_step, 1e-9))))
            times = targets[i : i + done]
            self.steps.add(times, np.diff(times, prepend=self.t), taken.iterations, taken.residuals)
            self.t, self.state, self.balance, i = float(times[-1]), taken.state, taken.balance, i + done
            if wanted[i - 1]:
                self.record(self.t)
            self.show_progress()
            if taken.failure is None:  # (else the failed attempt, counted, would be made again)
                self.save_checkpoint()
        return i, taken.failure

    def halving_steps(self, t_next: float, failure: _Failure | None) -> None:
        """Steps from Python to t_next: one, or with step control as many as the error allows, each
        halved when it fails; failure: that of the compiled attempt at the whole step."""
        h = self.h_next if self.adaptive else t_next - self.t
        halvings = 0
        while self.t < t_next - 1e-12 * t_next:
            h = min(h, t_next - self.t)
            try:
                if failure is not None:
                    raise failure
                taken = self.stepper.step(self.state, self.t, h, self.balance)
            except _Failure as fail:
                failure = None
                h = self.halved(h, halvings, fail)
                halvings += 1
                continue
            if self.adaptive:
                ratio = self.error_ratio(taken.state, h)
                if ratio > 1.0:
                    self.reductions.append((self.t, h, f"local error {ratio:.2f} times the tolerance"))
                    h *= self.step_control.factor(ratio)
                    continue
                self.h_next = min(h * self.step_control.factor(ratio), self.step_control.max_step)
            self.take(taken, t_next, h)
            if self.adaptive:
                h = self.h_next
                self.save_checkpoint()  # (a fixed step halved goes on with the halved step: not from a checkpoint)
            self.show_progress()

    def halved(self, h: float, halvings: int, fail: _Failure) -> float:
        """The step to try after one of size h failed: h / 2; SolverError after max_step_halvings in a row."""
        if halvings >= self.max_step_halvings:
            message = (
                f"dynamics: Newton failed at t = {self.t:.6g} s with step {h:.3e} s after {halvings} halvings: "
                f"{fail.why}; relative residual {fail.residual:.3e}, largest at the "
                f"{self.system.describe_unknown(fail.worst)}. Output instants kept in err.trajectory: "
                f"{len(self.records)}."
            )
            if self.start_jump > 1e-8:
                message += (
                    f" The drives' rates jump as the run starts (C_q v + C_t = {self.start_jump:.3g} just after "
                    "t = 0, from the start's velocities): an impulse the structure may not take; start the drives "
                    "smoothly (spin_up, or a table whose first stretch is flat) or give the start their velocity"
                )
            raise self.stopped(SolverError, message) from None
        self.reductions.append((self.t, h, fail.why))
        return h / 2.0

    def error_ratio(self, new: State, h: float) -> float:
        """The local error estimate of the step of size h to `new` over its tolerance (StepControl)."""
        error = h * h * abs(self.stepper.method.beta - 1.0 / 6.0) * np.abs(new.a - self.state.a).max()
        return error / (self.step_control.tol * self.stepper.size)

    def take(self, taken: _Steps, t_next: float, h: float) -> None:
        """Goes on by the step of size h taken from Python (to t_next exactly if that close)."""
        t = t_next if abs(self.t + h - t_next) <= 1e-12 * t_next else self.t + h
        self.steps.add([t], [t - self.t], taken.iterations, taken.residuals)
        self.t, self.state, self.balance = t, taken.state, taken.balance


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
    stepper = _Stepper(system, integrator, newton, linear_solver, energy_growth)
    settings = dict(
        coordinates=system.n, multipliers=system.m, t_end=t_end, step=step, integrator=integrator, newton=newton,
        outputs=outputs.tolist(), record_every_step=record_every_step, max_step_halvings=max_step_halvings,
        energy_growth=energy_growth, linear_solver=stepper.plan.describe(), step_control=step_control,
        step_history=step_history, initial=None if initial is None else [np.asarray(x).tolist() for x in initial],
    )  # fmt: skip
    if resume is not None and resume.settings != settings:
        changed = sorted(k for k in settings if resume.settings.get(k) != settings[k])
        raise ValueError(f"the checkpoint is of another run: {', '.join(changed)} differ")
    run = _Run(
        system, stepper, settings, step=step, outputs=outputs, record_every_step=record_every_step,
        step_control=step_control, max_step_halvings=max_step_halvings, compiled=compiled, progress=progress,
        checkpoint=checkpoint, checkpoint_seconds=checkpoint_seconds, step_history=step_history,
    )  # fmt: skip
    if resume is None:
        run.start(*_initial_coordinates(system, initial))
    else:
        run.resume(resume)
    return run.run(t_end)
