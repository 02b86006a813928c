"""The analyses a model file asks for: static, dynamic or modal, each its settings and a `solve`
that runs the solver on a System and returns the solver's solution (ancf.io turns it into Results)."""

import warnings
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ancf.errors import MechanismWarning
from ancf.initial import rigid_velocity
from ancf.mechanisms import mechanism
from ancf.solution import Trajectory
from ancf.solvers.generalized_alpha import GeneralizedAlpha, solve_dynamic
from ancf.solvers.modal import Modes, linear_modes
from ancf.solvers.newton import Newton
from ancf.solvers.static import STATIC_NEWTON, StaticSolution, solve_static
from ancf.system import System


@dataclass(frozen=True)
class StaticAnalysis:
    """Statics by Newton's method, the loads applied in `load_steps` equal increments, at `time` (of
    the load amplitudes and the drives' motion)."""

    load_steps: int = 10
    newton: Newton = STATIC_NEWTON
    time: float = 0.0

    kind: ClassVar[str] = "static"

    def settings(self) -> dict:
        """The settings under their model-file keys."""
        return {
            "type": self.kind,
            "load_steps": self.load_steps,
            "newton_rtol": self.newton.rtol,
            "newton_xtol": self.newton.xtol,
            "max_iterations": self.newton.max_iterations,
            "time": self.time,
        }

    def solve(self, system: System) -> StaticSolution:
        """The equilibrium."""
        return solve_static(system, load_steps=self.load_steps, newton=self.newton, time=self.time)


@dataclass(frozen=True)
class DynamicAnalysis:
    """Generalized-alpha from rest to t_end; output_times None records every step (and t = 0)."""

    t_end: float
    step: float
    integrator: GeneralizedAlpha
    newton: Newton
    output_times: tuple[float, ...] | None
    start: str = "rest"  # or "static": from the static equilibrium under the loads
    velocity: tuple[float, ...] = (0.0, 0.0)  # initial rigid motion: translation [m/s] ...
    angular_velocity: float | tuple[float, ...] = (
        0.0  # ... and rotation [rad/s] about the point `about` (in space a vector)
    )
    about: tuple[float, ...] = (0.0, 0.0)

    kind: ClassVar[str] = "dynamic"
    STARTS: ClassVar[tuple[str, ...]] = ("rest", "static")

    def settings(self) -> dict:
        """The settings under their model-file keys (output_times None: every step)."""
        return {
            "type": self.kind,
            "t_end": self.t_end,
            "step": self.step,
            "rho_inf": self.integrator.rho_inf,
            "newton_rtol": self.newton.rtol,
            "newton_xtol": self.newton.xtol,
            "max_iterations": self.newton.max_iterations,
            "output_times": None if self.output_times is None else list(self.output_times),
            "start": self.start,
            "velocity": list(self.velocity),
            "angular_velocity": self.angular_velocity
            if np.ndim(self.angular_velocity) == 0
            else list(self.angular_velocity),
            "about": list(self.about),
        }

    def initial(self, system: System):
        """(q, v) at t = 0, or None for rest in the undeformed state."""
        moving = any(self.velocity) or bool(np.any(self.angular_velocity))
        if self.start == "rest" and not moving:
            return None
        q = solve_static(system).q if self.start == "static" else system.q0
        return q, rigid_velocity(system, self.velocity, self.angular_velocity, self.about, q=q)

    def solve(self, system: System, progress=None, checkpoint=None, checkpoint_seconds=60.0, resume=None) -> Trajectory:
        """The motion at the output instants; the steps are counted, not recorded (memory does not
        grow with them). SolverError and Interrupted keep the output reached in err.trajectory.
        A free motion of the structure is warned of (MechanismWarning): it may be meant."""
        _warn_of_mechanism(system, "nothing resists it but its inertia")
        return solve_dynamic(
            system, self.t_end, self.step, integrator=self.integrator, newton=self.newton,
            output_times=self.output_times, progress=progress, step_history=False, checkpoint=checkpoint,
            checkpoint_seconds=checkpoint_seconds, resume=resume, initial=self.initial(system),
        )  # fmt: skip

    def until(self, t_end: float) -> "DynamicAnalysis":
        """The same analysis stopped at t_end: later output instants are dropped and t_end is added."""
        times = self.output_times
        if times is not None:
            times = tuple(t for t in times if t < t_end * (1 - 1e-12)) + (t_end,)
        return replace(self, t_end=t_end, output_times=times)


@dataclass(frozen=True)
class ModalAnalysis:
    """The `modes` lowest linear modes (None: 10, or all if the structure has fewer) about the
    undeformed reference state (about "reference") or about the static equilibrium under the
    model's loads (about "static", reached by `static`)."""

    modes: int | None = None
    about: str = "reference"
    static: StaticAnalysis = StaticAnalysis()

    kind: ClassVar[str] = "modal"
    ABOUT: ClassVar[tuple[str, ...]] = ("reference", "static")

    def settings(self) -> dict:
        """The settings under their model-file keys (the static ones only about an equilibrium)."""
        settings = {"type": self.kind, "modes": self.modes, "about": self.about}
        if self.about == "static":
            settings.update({k: v for k, v in self.static.settings().items() if k != "type"})
        return settings

    def solve(self, system: System) -> Modes:
        """The modes, with the state they are about."""
        about = self.static.solve(system) if self.about == "static" else None
        if about is None:
            _warn_of_mechanism(system, "its lowest modes have zero frequency")
        return linear_modes(system, self.modes, about=about)


def _warn_of_mechanism(system: System, consequence: str) -> None:
    """Warn of a free motion beyond the rigid motion of what the supports leave free (ancf.mechanisms)."""
    motion = mechanism(system)
    if motion is not None:
        warnings.warn(f"{motion.describe()}: {consequence}", MechanismWarning, stacklevel=3)
