"""Functions of time: the amplitudes of loads and the motions of drives.

A `TimeFunction` is one of a few kinds (constant, step, ramp, harmonic, piecewise-linear table,
constant rate, smooth spin-up), declared in Python and evaluated with its first two time
derivatives by the compiled `evaluate_function`, at the integrator's exact instants. Load
amplitudes use the value; drives (rheonomic constraints) also use the derivatives, for a
consistent start and the work they do on the structure.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ancf.errors import ModelError

CONSTANT, STEP, RAMP, HARMONIC, TABLE, RATE, SPIN_UP = range(7)
KINDS = {"constant": CONSTANT, "step": STEP, "ramp": RAMP, "harmonic": HARMONIC, "table": TABLE, "rate": RATE}
KINDS["spin_up"] = SPIN_UP


LONGEST = 1e9  # s, about 32 years: a time or duration beyond it describes no analysis
LARGEST = 1e15  # a value, amplitude or rate beyond it (in SI units) describes no structure's motion


def finite_number(value, what: str, bound: float = LARGEST) -> float:
    """value as a float, or a ModelError saying that `what` must be a finite number of magnitude at
    most `bound` (beyond it the function's arithmetic overflows or underflows in the solver)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ModelError(f"{what} must be finite, got {value!r}")
    if abs(value) > bound:
        raise ModelError(f"{what} = {value:g} is beyond {bound:g} in magnitude, the range of real analyses")
    return value


def finite_time(value, what: str) -> float:
    """finite_number for a time or duration [s] (at most LONGEST), or a frequency [Hz] (1 / LONGEST)."""
    return finite_number(value, what, LONGEST)


@dataclass(frozen=True)
class TimeFunction:
    """A scalar function of time t [s]; build one with the class methods (`TimeFunction.ramp(0, 2)`)."""

    kind: str
    parameters: tuple[float, ...] = ()
    times: tuple[float, ...] = ()
    values: tuple[float, ...] = ()

    @classmethod
    def constant(cls, value: float = 1.0) -> "TimeFunction":
        return cls("constant", (finite_number(value, "constant value"),))

    @classmethod
    def step(cls, at: float, value: float = 1.0) -> "TimeFunction":
        """0 before t = at, `value` from then on."""
        return cls("step", (finite_time(at, "step time"), finite_number(value, "step value")))

    @classmethod
    def ramp(cls, start: float, end: float, value: float = 1.0) -> "TimeFunction":
        """0 until `start`, linear to `value` at `end`, then constant."""
        start, end = finite_time(start, "ramp start"), finite_time(end, "ramp end")
        if not end > start:
            raise ModelError(f"a ramp must end after it starts, got start {start} and end {end}")
        return cls("ramp", (start, end, finite_number(value, "ramp value")))

    @classmethod
    def harmonic(cls, frequency: float, amplitude: float = 1.0, phase: float = 0.0) -> "TimeFunction":
        """amplitude sin(2 pi frequency t + phase), frequency in Hz, phase in rad."""
        f = finite_time(frequency, "harmonic frequency")
        if f <= 0.0:
            raise ModelError(f"a harmonic frequency must be positive, got {f}")
        amplitude, phase = finite_number(amplitude, "harmonic amplitude"), finite_number(phase, "harmonic phase")
        return cls("harmonic", (f, amplitude, phase))

    @classmethod
    def table(cls, times, values) -> "TimeFunction":
        """Piecewise linear through (times[i], values[i]), constant beyond the ends; times increasing."""
        try:
            t = [float(x) for x in times]
            v = [float(x) for x in values]
        except (TypeError, ValueError):
            raise ModelError("a table's times and values must be lists of numbers") from None
        if len(t) != len(v) or len(t) < 2:
            raise ModelError(f"a table needs as many times as values, at least 2, got {len(t)} and {len(v)}")
        if not all(math.isfinite(x) for x in t + v):
            raise ModelError("a table's times and values must be finite")
        for i, x in enumerate(t):
            finite_time(x, f"a table's times[{i}]")
        for i, x in enumerate(v):
            finite_number(x, f"a table's values[{i}]")
        bad = [i for i in range(1, len(t)) if not t[i] > t[i - 1]]
        if bad:
            i = bad[0]
            raise ModelError(
                f"a table's times must be increasing: times[{i}] = {t[i]} does not exceed times[{i - 1}] = {t[i - 1]}"
            )
        return cls("table", (), tuple(t), tuple(v))

    @classmethod
    def rate(cls, rate: float, value: float = 0.0) -> "TimeFunction":
        """value + rate t: a drive at a constant rate (rad/s or m/s)."""
        return cls("rate", (finite_number(value, "initial value"), finite_number(rate, "rate")))

    @classmethod
    def spin_up(cls, omega: float, duration: float) -> "TimeFunction":
        """An angle whose rate rises smoothly from 0 to omega over `duration`, then stays:
        (omega/T)[t^2/2 + (T/2pi)^2 (cos(2pi t/T) - 1)] for t < T, then omega (t - T/2)."""
        T = finite_time(duration, "spin-up duration")
        if T <= 0.0:
            raise ModelError(f"a spin-up duration must be positive, got {T}")
        return cls("spin_up", (finite_number(omega, "spin-up rate omega"), T))

    @property
    def continuous(self) -> bool:
        """Whether the value is continuous in time (every kind but a step): what a drive can follow."""
        return self.kind != "step"

    def __call__(self, t):
        """(value, first, second time derivative) at t (a number or an array)."""
        table = time_functions([self])
        t = np.asarray(t, dtype=float)
        out = np.array([evaluate_function(table, 0, float(x)) for x in t.ravel()]).reshape(*t.shape, 3)
        return out[..., 0], out[..., 1], out[..., 2]


class TimeFunctions(NamedTuple):
    """Time functions as compiled code reads them, one row each."""

    kind: np.ndarray  # (k,)
    parameters: np.ndarray  # (k, 3)
    times: np.ndarray  # (k, longest table) table times, padded with the last
    values: np.ndarray  # (k, longest table)
    size: np.ndarray  # (k,) points of each table (0: no table)


def time_functions(functions) -> TimeFunctions:
    """The compiled form of a list of TimeFunctions."""
    k = len(functions)
    width = max([1] + [len(f.times) for f in functions])
    out = TimeFunctions(
        np.array([KINDS[f.kind] for f in functions], dtype=np.int64),
        np.zeros((k, 3)),
        np.zeros((k, width)),
        np.zeros((k, width)),
        np.array([len(f.times) for f in functions], dtype=np.int64),
    )
    for i, f in enumerate(functions):
        out.parameters[i, : len(f.parameters)] = f.parameters
        if f.times:
            out.times[i] = f.times[-1]
            out.values[i] = f.values[-1]
            out.times[i, : len(f.times)] = f.times
            out.values[i, : len(f.values)] = f.values
    return out


@njit(cache=True)
def evaluate_function(f, i, t):
    """Function i of the TimeFunctions f at time t: value, first and second derivative."""
    kind, p = f.kind[i], f.parameters[i]
    if kind == CONSTANT:
        return p[0], 0.0, 0.0
    if kind == STEP:
        return (p[1] if t >= p[0] else 0.0), 0.0, 0.0
    if kind == RAMP:
        if t <= p[0]:
            return 0.0, 0.0, 0.0
        if t >= p[1]:
            return p[2], 0.0, 0.0
        slope = p[2] / (p[1] - p[0])
        return slope * (t - p[0]), slope, 0.0
    if kind == HARMONIC:
        w = 2.0 * np.pi * p[0]
        s, c = np.sin(w * t + p[2]), np.cos(w * t + p[2])
        return p[1] * s, p[1] * w * c, -p[1] * w * w * s
    if kind == RATE:
        return p[0] + p[1] * t, p[1], 0.0
    if kind == SPIN_UP:
        omega, T = p[0], p[1]
        if t >= T:
            return omega * (t - 0.5 * T), omega, 0.0
        w = 2.0 * np.pi / T
        value = omega / T * (0.5 * t * t + (np.cos(w * t) - 1.0) / (w * w))
        return value, omega / T * (t - np.sin(w * t) / w), omega / T * (1.0 - np.cos(w * t))
    # a table
    n = f.size[i]
    times, values = f.times[i], f.values[i]
    if t <= times[0]:
        return values[0], 0.0, 0.0
    if t >= times[n - 1]:
        return values[n - 1], 0.0, 0.0
    k = np.searchsorted(times[:n], t, side="right") - 1
    slope = (values[k + 1] - values[k]) / (times[k + 1] - times[k])
    return values[k] + slope * (t - times[k]), slope, 0.0
