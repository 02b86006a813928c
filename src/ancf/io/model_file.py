"""Model files: a TOML description of a structure and its analysis, read into a ready System.

The format is documented in docs/model-file.md. Every problem in a file raises one ModelError
that names the file, the key path (``members[1].elements``, counted from 0) and the problem;
the checks of the model itself are those of ancf.model and ancf.System, wrapped with the path.
Values are checked against the ranges of real structures (PLAUSIBLE), and sizes and memory against
limits, before anything large is allocated: a bad file fails at once, never after minutes.
"""

import difflib
import math
import os
import reprlib
import tomllib
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ancf.analysis import DynamicAnalysis, ModalAnalysis, StaticAnalysis
from ancf.elements import ELEMENT_TYPES
from ancf.errors import ModelError, ObjectivityWarning
from ancf.initial import rigid_velocity
from ancf.io.results import Results
from ancf.mesh import build_mesh
from ancf.model import MEMBER_KINDS, Material, Section, Structure, check_name
from ancf.solvers.generalized_alpha import GeneralizedAlpha
from ancf.solvers.newton import Newton
from ancf.solvers.static import STATIC_NEWTON
from ancf.system import System
from ancf.time_functions import TimeFunction

_REQUIRED = object()

# Values outside these ranges (SI units) describe no structure, and make its equations singular
# in floating point: a file giving one is refused, naming the key.
PLAUSIBLE = {
    "E": (1.0, 1e14, "Pa"),  # from gels to ten times diamond
    "density": (1e-3, 1e6, "kg/m^3"),  # from a thousandth of air's to fifty times osmium's
    "width": (1e-7, 1e3, "m"),
    "height": (1e-7, 1e3, "m"),
    "A": (1e-14, 1e6, "m^2"),
    "I": (1e-28, 1e12, "m^4"),
    "length": (1e-6, 1e5, "m"),  # of a member
}
MAX_COORDINATES = 10**6  # of a mesh: about 0.7 GB and seconds to set up, far beyond planar frames' needs
MAX_LOAD_STEPS = 10**5
MAX_ITERATIONS = 1000  # Newton iterations of one solve
BYTES_PER_COORDINATE = 700  # measured: memory to set up a System (sparse pattern, element arrays)
MAX_STEPS = 10**9  # time steps of a dynamic run at most
SHORTEST_STEP_S = 1e-5  # wall time of a step of the smallest structure (measured: 12 s for 1e6 steps)
BYTES_PER_STATE = 64  # per coordinate of a recorded instant: q, v, a and multipliers, kept and copied
SAME_INSTANT = 1e-9  # output instants closer than this times the step are one (as in the solver's time grid)


@dataclass(frozen=True)
class Model:
    """A model file read and checked: the structure, its System and the analysis to run."""

    path: Path
    source: str
    name: str
    description: str
    structure: Structure
    system: System
    analysis: StaticAnalysis | DynamicAnalysis | ModalAnalysis

    def solve(self, **dynamic) -> Results:
        """Run the analysis on the system: its Results (their wall time left for the caller to set). A
        dynamic analysis takes solve_dynamic's progress, checkpoint, checkpoint_seconds and resume."""
        solution = self.analysis.solve(self.system, **dynamic)
        if self.analysis.kind == "modal":
            return Results.from_modes(solution, self.system)
        return Results.from_static(solution) if self.analysis.kind == "static" else Results.from_trajectory(solution)


class _Table:
    """A TOML table being read: allow() refuses unknown keys, the getters check types and know the key path."""

    def __init__(self, data: dict, path: str, file: Path):
        self.data, self.path, self.file = data, path, file

    def key_path(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str | None, problem) -> ModelError:
        where = self.path if key is None else self.key_path(key)
        return ModelError(f"{self.file}: {where}: {problem}" if where else f"{self.file}: {problem}")

    def allow(self, *keys: str) -> None:
        """Refuse any key but these, suggesting the nearest allowed one."""
        for key in self.data:
            if key not in keys:
                close = difflib.get_close_matches(key, keys, n=1)
                hint = f"did you mean {close[0]!r}?" if close else f"allowed keys are {', '.join(keys)}"
                raise self.error(key, f"unknown key; {hint}")

    def get(self, key: str, kind, default=None):
        """The value of key converted by `kind`, or default (_REQUIRED: the key must be there)."""
        if key not in self.data:
            if default is _REQUIRED:
                raise self.error(key, "missing required key")
            return default
        try:
            return kind(self.data[key])
        except _Invalid as err:
            raise self.error(key, err) from None

    def table(self, key: str) -> "_Table":
        """The sub-table at key (empty if absent)."""
        value = self.data.get(key, {})
        if not isinstance(value, dict):
            raise self.error(key, f"must be a table [{self.key_path(key)}], got {_describe(value)}")
        return _Table(value, self.key_path(key), self.file)

    def tables(self, key: str, required: bool = False) -> list["_Table"]:
        """The array of tables at key ([[key]] entries), each with its indexed path."""
        value = self.data.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, f"must be an array of tables [[{self.key_path(key)}]], got {_describe(value)}")
        if required and not value:
            raise self.error(key, f"missing: add at least one [[{self.key_path(key)}]] entry")
        return [_Table(v, f"{self.key_path(key)}[{i}]", self.file) for i, v in enumerate(value)]


class _Invalid(Exception):
    """A value of the wrong type or out of range (the message says which)."""


def _describe(value) -> str:
    kinds = {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array"}
    kind = kinds.get(type(value), "a table" if isinstance(value, dict) else type(value).__name__)
    return f"{kind} ({reprlib.repr(value)})" if not isinstance(value, dict) else kind


def _string(value) -> str:
    if not isinstance(value, str):
        raise _Invalid(f"must be a string, got {_describe(value)}")
    return value


def _name(value) -> str:
    try:
        return check_name(_string(value))
    except ModelError as err:
        raise _Invalid(str(err)) from None


def _line(value) -> str:
    value = _string(value)
    if not value.isprintable():
        raise _Invalid(f"must be one line of printable characters, got {value!r}")
    return value


def _text(value) -> str:
    value = _string(value)
    if not value.replace("\n", " ").replace("\t", " ").isprintable():
        raise _Invalid(f"must be printable text (lines and tabs allowed), got {reprlib.repr(value)}")
    return value


def _number(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Invalid(f"must be a number, got {_describe(value)}")
    return float(value)


def _finite(value) -> float:
    value = _number(value)
    if not math.isfinite(value):
        raise _Invalid(f"must be a finite number, got {value!r}")
    return value


def _positive(value) -> float:
    value = _number(value)
    if not (math.isfinite(value) and value > 0):
        raise _Invalid(f"must be positive and finite, got {value!r}")
    return value


def _integer(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _Invalid(f"must be an integer, got {_describe(value)}")
    return value


def _count(value) -> int:
    value = _integer(value)
    if value < 1:
        raise _Invalid(f"must be at least 1, got {value}")
    return value


def _vector(dimension: int):
    """The check of a point or vector of the structure's dimension: [x, y] or [x, y, z], finite."""
    shape = "a pair of numbers [x, y]" if dimension == 2 else "three numbers [x, y, z]"

    def check(value) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != dimension:
            raise _Invalid(f"must be {shape} (the model's dimension is {dimension}), got {_describe(value)}")
        return tuple(_finite(v) for v in value)

    return check


def _finite_numbers(value) -> list[float]:
    if not isinstance(value, list):
        raise _Invalid(f"must be an array of numbers, got {_describe(value)}")
    return [_finite(v) for v in value]


def _strings(value) -> list[str]:
    if not isinstance(value, list):
        raise _Invalid(f"must be an array of strings, got {_describe(value)}")
    return [_string(v) for v in value]


def _at_most(limit: int, why: str):
    """A check of counts from 1 to limit."""

    def check(value):
        value = _count(value)
        if value > limit:
            raise _Invalid(f"{value} is more than {limit} ({why})")
        return value

    return check


_load_steps = _at_most(MAX_LOAD_STEPS, "each is a Newton solve")
_iterations = _at_most(MAX_ITERATIONS, "Newton converges in a few iterations or not at all")


def _one_of_numbers(*choices):
    def check(value):
        value = _integer(value)
        if value not in choices:
            raise _Invalid(f"must be one of {', '.join(map(str, choices))}, got {value}")
        return value

    return check


def _one_of(*choices):
    def check(value):
        value = _string(value)
        if value not in choices:
            raise _Invalid(f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}")
        return value

    return check


def _wrapped(t: _Table, key: str | None, call, *args, **kwargs):
    """call(*args, **kwargs) (ancf.model or a solver setting); its ModelError or ValueError gets the key path."""
    try:
        return call(*args, **kwargs)
    except (ModelError, ValueError) as err:
        raise t.error(key, err) from None


def _named(tables: list[_Table], read) -> dict[str, object]:
    """Read every table with read(table) -> object, keyed by its unique `name`."""
    out: dict[str, object] = {}
    for t in tables:
        obj = read(t)
        name = t.get("name", _name, _REQUIRED)
        if name in out:
            raise t.error("name", f"{name!r} is used twice")
        out[name] = obj
    return out


def _plausible(t: _Table, key: str | None, value: float | None, quantity: str | None = None) -> None:
    """Refuse a value outside the PLAUSIBLE range of `quantity` (default: key); the error names key
    (None: the table)."""
    quantity = quantity or key
    low, high, unit = PLAUSIBLE[quantity]
    if value is not None and not low <= value <= high:
        raise t.error(
            key, f"{quantity} = {value:g} {unit} is outside [{low:g}, {high:g}] {unit}, the range of real structures"
        )


def _material(t: _Table) -> Material:
    t.allow("name", "E", "density")
    E, density = t.get("E", _number, _REQUIRED), t.get("density", _number, _REQUIRED)
    material = _wrapped(t, None, Material, E=E, density=density)
    _plausible(t, "E", E)
    _plausible(t, "density", density)
    return material


def _section(t: _Table) -> Section:
    t.allow("name", "width", "height", "A", "I")
    given = {key: t.get(key, _number) for key in ("width", "height", "A", "I")}
    width, height, A, I = given.values()  # noqa: E741
    if width is not None and height is not None and A is None and I is None:
        section = _wrapped(t, None, Section.rectangle, width, height)
    elif A is not None and width is None and height is None:
        section = _wrapped(t, None, Section, A, 0.0 if I is None else I)
    else:
        raise t.error(None, "give either width and height (a rectangle) or A and I (A alone for bars)")
    for key, value in given.items():
        _plausible(t, key, value)
    return section


def _member_end(t: _Table, start: tuple[float, ...]) -> tuple[float, ...]:
    """The end point: `end`, or in the plane `length` and `angle` (degrees from +x, counter-clockwise)."""
    end = t.get("end", _vector(len(start)))
    if len(start) == 3:
        if end is None or "length" in t.data or "angle" in t.data:
            raise t.error(None, "give end = [x, y, z] (length and angle are for planar models)")
        return end
    length, angle = t.get("length", _positive), t.get("angle", _finite)
    if end is not None and length is None and angle is None:
        return end
    if end is None and length is not None and angle is not None:
        a = math.radians(angle)
        return (start[0] + length * math.cos(a), start[1] + length * math.sin(a))
    raise t.error(None, "give either end = [x, y] or both length and angle")


def _boolean(value) -> bool:
    if not isinstance(value, bool):
        raise _Invalid(f"must be true or false, got {_describe(value)}")
    return value


def _add_member(structure: Structure, t: _Table, sections: dict, materials: dict) -> None:
    t.allow(
        "name", "start", "end", "length", "angle", "section", "material", "elements", "kind", "lumped_mass", "section_y"
    )
    name = t.get("name", _name, _REQUIRED)
    start = t.get("start", _vector(structure.dimension), _REQUIRED)
    end = _member_end(t, start)
    refs = {}
    for key, table in (("section", sections), ("material", materials)):
        ref = t.get(key, _string, _REQUIRED)
        if ref not in table:
            raise t.error(key, f"no {key} called {ref!r}; the {key}s are {', '.join(map(repr, table))}")
        refs[key] = table[ref]
    elements = t.get("elements", _integer, _REQUIRED)
    kind = t.get("kind", _one_of(*MEMBER_KINDS), "beam")
    lumped = t.get("lumped_mass", _boolean, False)
    section_y = t.get("section_y", _vector(structure.dimension))
    options = dict(elements=elements, kind=kind, lumped_mass=lumped, section_y=section_y)
    member = _wrapped(t, None, structure.add_member, name, start, end, **options, **refs)
    _plausible(t, None, member.length, "length")


# the keys of each kind of time function (model-file amplitude and drive motion tables), after `kind`
FUNCTION_KEYS = {
    "constant": ("value",),
    "step": ("at", "value"),
    "ramp": ("start", "end", "value"),
    "harmonic": ("frequency", "amplitude", "phase"),
    "table": ("times", "values"),
    "rate": ("rate", "value"),
    "spin_up": ("omega", "duration"),
}
_REQUIRED_FUNCTION_KEYS = {"step": 1, "ramp": 2, "harmonic": 1, "table": 2, "rate": 1, "spin_up": 2}


def _time_function(t: _Table, key: str) -> TimeFunction | None:
    """The time function in the inline table at key, e.g. {kind = "ramp", start = 0, end = 2} (None if absent)."""
    if key not in t.data:
        return None
    f = t.table(key)
    kind = f.get("kind", _one_of(*FUNCTION_KEYS), _REQUIRED)
    keys = FUNCTION_KEYS[kind]
    f.allow("kind", *keys)
    required = _REQUIRED_FUNCTION_KEYS.get(kind, 0)
    read = _finite_numbers if kind == "table" else _finite
    values = {k: f.get(k, read, _REQUIRED if i < required else None) for i, k in enumerate(keys)}
    given = {k: v for k, v in values.items() if v is not None}
    return _wrapped(f, None, getattr(TimeFunction, kind), **given)


def _add_loads(structure: Structure, loads: _Table) -> None:
    loads.allow("gravity", "gravity_amplitude", "point", "distributed", "moment")
    vector = _vector(structure.dimension)
    gravity = loads.get("gravity", vector)
    gravity_amplitude = _time_function(loads, "gravity_amplitude")
    if gravity is None and gravity_amplitude is not None:
        vector = "[gx, gy]" if structure.dimension == 2 else "[gx, gy, gz]"
        raise loads.error("gravity_amplitude", f"an amplitude without gravity = {vector}")
    if gravity is not None:
        _wrapped(loads, "gravity", structure.set_gravity, gravity, gravity_amplitude)
    for t in loads.tables("point"):
        t.allow("point", "force", "amplitude")
        point, force = t.get("point", vector, _REQUIRED), t.get("force", vector, _REQUIRED)
        _wrapped(t, None, structure.add_point_load, point, force, _time_function(t, "amplitude"))
    for t in loads.tables("distributed"):
        t.allow("member", "force_per_length", "amplitude")
        member, force = t.get("member", _string, _REQUIRED), t.get("force_per_length", vector, _REQUIRED)
        _wrapped(t, "member", structure.member, member)
        _wrapped(t, None, structure.add_distributed_load, member, force, _time_function(t, "amplitude"))
    for t in loads.tables("moment"):
        t.allow("point", "moment", "amplitude", "member")
        moment_value = _finite if structure.dimension == 2 else vector
        point, moment = t.get("point", vector, _REQUIRED), t.get("moment", moment_value, _REQUIRED)
        member = t.get("member", _string)
        if member is not None:
            _wrapped(t, "member", structure.member, member)
        _check_moment(t, structure, moment)
        _wrapped(t, None, structure.add_moment, point, moment, _time_function(t, "amplitude"), member)


ROLLS = 1e6  # a moment of ROLLS times 2 pi EI / L rolls a member up into a million circles


def _check_moment(t: _Table, structure: Structure, moment) -> None:
    """Refuse a moment beyond ROLLS times the largest 2 pi EI / L of the beams: the moment that rolls
    a cantilever up into one full circle."""
    scale = max((2 * math.pi * m.EI / m.length for m in structure.members if m.EI), default=0.0)
    size = math.hypot(*np.atleast_1d(moment))
    if scale and size > ROLLS * scale:
        raise t.error(
            "moment",
            f"|M| = {size:g} N m is {size / scale:.3g} times the largest 2 pi EI / L of the members ({scale:.4g} N m, "
            "the moment that rolls a cantilever up into a circle): no structure's load",
        )


def _add_drive(structure: Structure, t: _Table) -> None:
    space = structure.dimension == 3
    motions = ("x", "y", "z", "angle") if space else ("x", "y", "angle")
    t.allow("point", "kind", *motions, *(("axis",) if space else ()))
    point, kind = t.get("point", _vector(structure.dimension), _REQUIRED), t.get("kind", _string, "clamped")
    motion = {key: _time_function(t, key) for key in motions}
    axis = {"axis": t.get("axis", _vector(3))} if space else {}
    _wrapped(t, None, structure.add_drive, point, kind, **motion, **axis)


def _fill(structure: Structure, root: _Table) -> Structure:
    """Materials, sections, members, joints, supports, drives and loads into the structure."""
    materials = _named(root.tables("materials", required=True), _material)
    sections = _named(root.tables("sections", required=True), _section)
    for t in root.tables("members", required=True):
        _add_member(structure, t, sections, materials)
    for t in root.tables("joints"):
        t.allow("point", "method", "members")
        point, method = t.get("point", _vector(structure.dimension), _REQUIRED), t.get("method", _string, _REQUIRED)
        members = t.get("members", _strings)
        _wrapped(t, None, structure.add_joint, point, method, members)
    for t in root.tables("supports"):
        t.allow("point", "kind", "normal")
        point, kind = t.get("point", _vector(structure.dimension), _REQUIRED), t.get("kind", _string, _REQUIRED)
        _wrapped(t, None, structure.add_support, point, kind, t.get("normal", _vector(structure.dimension)))
    for t in root.tables("drives"):
        _add_drive(structure, t)
    _add_loads(structure, root.table("loads"))
    return structure


def _bytes(size: float) -> str:
    """A size in bytes for people: 373 GiB."""
    units = ["B", "KiB", "MiB", "GiB", "TiB"]
    while size >= 1024 and len(units) > 1:
        size /= 1024
        units.pop(0)
    return f"{size:.3g} {units[0]}"


def _memory() -> int:
    """This machine's memory in bytes (16 GiB where the system does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 16 * 2**30


def _check_size(members: list[_Table], structure: Structure) -> None:
    """Refuse a mesh of more than MAX_COORDINATES coordinates before anything is allocated, naming the
    member with the most elements."""
    per_member = [
        (m.elements * (m.element_type.nodes - 1) + 1) * m.element_type.node_coordinates for m in structure.members
    ]
    total = sum(per_member)
    if total > MAX_COORDINATES:
        t = members[max(range(len(per_member)), key=per_member.__getitem__)]
        raise t.error(
            "elements",
            f"{t.data['elements']} elements make {total:.3g} coordinates in all, which would need about "
            f"{_bytes(total * BYTES_PER_COORDINATE)} to set up; at most {MAX_COORDINATES:g} are allowed",
        )


def _culprit(structure: Structure, integration: str) -> str:
    """Key path of the first member, joint, support, drive, point load or moment that makes System()
    fail ('' if none)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the full structure's build has given them
        bare = replace(structure, joints=[], supports=[], point_loads=[], distributed_loads=[], moments=[], drives=[])
        for i in range(len(structure.members)):
            try:
                build_mesh(replace(bare, members=structure.members[: i + 1]))
            except ModelError:
                return f"members[{i}]"
        partial = replace(structure, joints=[], supports=[], point_loads=[], moments=[], drives=[])
        kinds = ("joints", "joints"), ("supports", "supports"), ("drives", "drives"), ("point_loads", "loads.point")
        for attr, path in (*kinds, ("moments", "loads.moment")):
            items = getattr(structure, attr)
            for i in range(len(items)):
                partial = replace(partial, **{attr: items[: i + 1]})
                try:
                    System(partial, integration)
                except ModelError:
                    return f"{path}[{i}]"
    return ""


def _method_key(system: System, point: tuple[float, ...]) -> str:
    """Key path of the setting that gives the joint at point its method: the last [[joints]] entry
    there, or model.joint_method."""
    p = system.mesh.find_point(point)
    entries = [i for i, joint in enumerate(system.structure.joints) if system.mesh.find_point(joint.point) == p]
    return f"joints[{entries[-1]}].method" if entries else "model.joint_method"


def _system(file: Path, structure: Structure, integration: str) -> System:
    """The System; a ModelError from building it is given the key path of the item that caused it,
    a warning (about the geometry, a moment along a cable, ...) the file's name."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        try:
            system = System(structure, integration)
        except ModelError as err:
            raise _Table({}, _culprit(structure, integration), file).error(None, err) from None
    for w in caught:
        if issubclass(w.category, ObjectivityWarning):  # a model file's results must not depend on its orientation
            key = _method_key(system, w.message.point)
            raise _Table({}, key, file).error(None, f"{w.message} (a model file refuses it; the Python API warns)")
    for w in caught:
        message = f"{file}: {w.message}" if issubclass(w.category, UserWarning) else w.message
        warnings.warn_explicit(message, w.category, w.filename, w.lineno)
    return system


def _check_joint_entries(joints: list[_Table], system: System) -> None:
    """Refuse a second [[joints]] entry for a point (one method would silently win)."""
    first: dict[int, int] = {}
    for i, (t, joint) in enumerate(zip(joints, system.structure.joints)):
        p = system.mesh.find_point(joint.point)
        if p in first:
            other = system.structure.joints[first[p]]
            raise t.error(
                None,
                f"the joint at {other.point} is already given by joints[{first[p]}] (method {other.method!r}, "
                f"here {joint.method!r}): give each joint once",
            )
        first[p] = i


def _check_run_size(t: _Table, t_end: float, step: float, instants: float, recorded: str, coordinates: int) -> None:
    """Refuse a dynamic run of more than MAX_STEPS steps, or whose recorded states would not fit in
    this machine's memory (the steps themselves take none: the time grid is made as they go)."""
    steps = t_end / step
    if steps > MAX_STEPS:
        raise t.error(
            "step",
            f"the step {step:g} s gives {steps:.3g} steps to t_end = {t_end:g} s, more than {MAX_STEPS:.0e} "
            f"(at {SHORTEST_STEP_S * 1e6:g} microseconds a step, the least one takes, over "
            f"{MAX_STEPS * SHORTEST_STEP_S / 3600:.2g} hours): a larger step or a shorter t_end",
        )
    need = BYTES_PER_STATE * coordinates * instants
    if need > _memory():
        raise t.error(
            "step",
            f"the step {step:g} s gives {steps:.3g} steps to t_end = {t_end:g} s, {recorded}: that would need "
            f"about {_bytes(need)} of memory, and this machine has {_bytes(_memory())}",
        )


DEFAULT_INSTANTS = 200  # output instants of a dynamic analysis that names none (besides t = 0 and t_end)


def _default_output_times(t_end: float, step: float) -> tuple[float, ...] | None:
    """Every step (None) up to DEFAULT_INSTANTS steps; else every k-th step, the fewest k that give
    at most DEFAULT_INSTANTS instants, with t = 0 and t_end."""
    steps = int(math.floor(t_end / step * (1 + 1e-12)))
    if steps <= DEFAULT_INSTANTS:
        return None
    every = math.ceil(steps / DEFAULT_INSTANTS)
    times = [k * every * step for k in range(steps // every + 1)]
    if t_end - times[-1] <= SAME_INSTANT * step:
        times.pop()
    return (*times, t_end)


def _output_times(t: _Table, t_end: float, step: float, coordinates: int) -> tuple[float, ...] | None:
    """The output instants (None: every step), checked; the run's memory is checked before they are built."""
    times, every = t.get("output_times", _finite_numbers), t.get("output_every", _positive)
    if times is not None and every is not None:
        raise t.error("output_every", "give output_times or output_every, not both")
    if every is not None and every < step:
        raise t.error("output_every", f"{every:g} s is shorter than the step {step:g} s; leave it out for every step")
    if times is not None:
        instants, recorded = len(times), f"{len(times)} output instants"
    elif every is not None:
        instants = t_end / every + 1
        recorded = f"{instants:.3g} output instants"
    else:
        instants, recorded = min(t_end / step, DEFAULT_INSTANTS) + 2, f"at most {DEFAULT_INSTANTS} of them recorded"
    _check_run_size(t, t_end, step, instants, recorded, coordinates)
    if every is not None:
        return tuple(k * every for k in range(int(math.floor(t_end / every * (1 + 1e-12))) + 1))
    if times is None:
        return _default_output_times(t_end, step)
    if not times:
        raise t.error("output_times", "is empty; leave it out to record every step")
    for i, ti in enumerate(times):
        if not 0.0 <= ti <= t_end * (1 + 1e-12):
            raise t.error(f"output_times[{i}]", f"the instant {ti} is outside [0, t_end = {t_end}]")
        if i and ti <= times[i - 1]:
            raise t.error(f"output_times[{i}]", f"instants must increase, but {ti} follows {times[i - 1]}")
        if i and ti - times[i - 1] <= SAME_INSTANT * step:
            raise t.error(
                f"output_times[{i}]",
                f"the instant {ti!r} is {ti - times[i - 1]:.2g} s after {times[i - 1]!r}, too close to be another: "
                f"instants less than {SAME_INSTANT:g} of the step apart are one",
            )
    return tuple(times)


def _static(t: _Table, *extra: str) -> StaticAnalysis:
    """The static settings of table t (which may also hold the keys `extra`)."""
    t.allow("type", "load_steps", "newton_rtol", "newton_xtol", "max_iterations", "time", *extra)
    d = Newton()
    newton = replace(
        STATIC_NEWTON,
        rtol=t.get("newton_rtol", _positive, d.rtol),
        xtol=t.get("newton_xtol", _positive, d.xtol),
        max_iterations=t.get("max_iterations", _iterations, d.max_iterations),
    )
    time = t.get("time", _finite, 0.0)
    if time < 0.0:
        raise t.error("time", f"must be 0 or later, got {time}")
    return StaticAnalysis(t.get("load_steps", _load_steps, StaticAnalysis.load_steps), newton, time)


def _check_turns_something(t: _Table, system: System, angular_velocity, moving: np.ndarray) -> None:
    """Refuse an initial rotation that moves no coordinate (its rates `moving`): in space, one about
    the line of a straight structure's members, about which a cable has nothing to turn."""
    omega = math.hypot(*np.ravel(angular_velocity))
    if np.abs(moving).max(initial=0.0) <= 1e-9 * omega * (1.0 + np.abs(system.q0).max(initial=0.0)):
        raise t.error(
            "angular_velocity",
            "the rotation moves nothing: every member lies on its axis through `about`, and a cable has "
            "nothing to turn about its own axis (it carries no torsion)",
        )


def _check_speed(t: _Table, system: System, velocity, angular_velocity, about) -> None:
    """Refuse an initial motion that moves a node faster than the fastest wave speed sqrt(E / rho) of
    the members: its strains would be of order one, beyond any structure's."""
    positions = system.mesh.node_position - np.asarray(about, dtype=float)
    spin = np.broadcast_to(np.ravel(angular_velocity), (3,) if system.structure.dimension == 3 else (1,))
    reach = np.linalg.norm(positions, axis=1).max()
    speed = math.hypot(*velocity) + math.hypot(*spin) * reach
    wave = max(math.sqrt(m.material.E / m.material.density) for m in system.structure.members)
    if speed > wave:
        key = "velocity" if math.hypot(*velocity) * 2 > speed else "angular_velocity"
        raise t.error(
            key,
            f"the initial motion moves nodes at up to {speed:.3g} m/s, faster than the members' wave speed "
            f"sqrt(E / density) = {wave:.4g} m/s: their strains would be of order one",
        )


def _analysis(t: _Table, system: System) -> StaticAnalysis | DynamicAnalysis | ModalAnalysis:
    kind = t.get("type", _one_of("static", "dynamic", "modal"), "static")
    if kind == "static":
        return _static(t)
    if kind == "modal":
        about = t.get("about", _one_of(*ModalAnalysis.ABOUT), ModalAnalysis.about)
        static = _static(t, "modes", "about") if about == "static" else StaticAnalysis()
        if about == "reference":
            t.allow("type", "modes", "about")
        modes = t.get("modes", _count, None)
        free = system.n - system.m
        if modes is not None and modes > free:
            raise t.error("modes", f"{modes} modes asked, the structure has {free} degrees of freedom")
        return ModalAnalysis(modes=modes or min(10, free), about=about, static=static)
    d = Newton()
    t.allow(
        "type",
        "t_end",
        "step",
        "rho_inf",
        "newton_rtol",
        "newton_xtol",
        "max_iterations",
        "output_times",
        "output_every",
        "start",
        "velocity",
        "angular_velocity",
        "about",
    )
    t_end, step = t.get("t_end", _positive, _REQUIRED), t.get("step", _positive, _REQUIRED)
    if step > t_end:
        raise t.error("step", f"the time step {step} is longer than t_end = {t_end}")
    rho_inf = t.get("rho_inf", _finite, GeneralizedAlpha.rho_inf)
    newton = Newton(
        rtol=t.get("newton_rtol", _positive, d.rtol),
        xtol=t.get("newton_xtol", _positive, d.xtol),
        max_iterations=t.get("max_iterations", _iterations, d.max_iterations),
    )
    integrator = _wrapped(t, "rho_inf", GeneralizedAlpha, rho_inf=rho_inf)
    start = t.get("start", _one_of(*DynamicAnalysis.STARTS), "rest")
    d = system.structure.dimension
    zero = (0.0,) * d
    velocity, about = t.get("velocity", _vector(d), zero), t.get("about", _vector(d), zero)
    angular_velocity = t.get("angular_velocity", _finite if d == 2 else _vector(d), 0.0 if d == 2 else zero)
    _check_speed(t, system, velocity, angular_velocity, about)
    moving = np.zeros(system.n)
    try:  # the supports may forbid the motion: say so now, not after the static start
        if velocity != zero or np.any(angular_velocity):
            moving = rigid_velocity(system, velocity, angular_velocity, about)
    except ValueError as err:
        key = "velocity" if velocity != zero else "angular_velocity"
        raise t.error(key, str(err).removeprefix("rigid_velocity: ")) from None
    if velocity == zero and np.any(angular_velocity):
        _check_turns_something(t, system, angular_velocity, moving)
    output_times = _output_times(t, t_end, step, system.N)
    return DynamicAnalysis(
        t_end, step, integrator, newton, output_times, start, velocity, angular_velocity, about
    )  # fmt: skip


def read_model(path) -> Model:
    """Read, check and build the model file at path; any problem raises one ModelError."""
    path = Path(path)
    try:
        source = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ModelError(f"{path}: cannot read the model file ({getattr(err, 'strerror', None) or err})") from None
    try:
        data = tomllib.loads(source)
    except tomllib.TOMLDecodeError as err:
        raise ModelError(f"{path}: not valid TOML: {err}") from None
    except RecursionError:
        raise ModelError(f"{path}: arrays or tables nested too deeply") from None
    root = _Table(data, "", path)
    root.allow("model", "materials", "sections", "members", "joints", "supports", "drives", "loads", "analysis")
    model = root.table("model")
    model.allow("name", "description", "integration", "joint_method", "dimension")
    name = model.get("name", _line, path.stem)
    description = model.get("description", _text, "")
    dimension = model.get("dimension", _one_of_numbers(2, 3), 2)
    integration = model.get("integration", _one_of(*ELEMENT_TYPES[("beam", dimension)].integrations), "lobatto")
    joint_method = model.get("joint_method", _string, Structure.joint_method)
    structure = _wrapped(model, "joint_method", Structure, joint_method=joint_method, dimension=dimension)
    structure = _fill(structure, root)
    _check_size(root.tables("members"), structure)
    system = _system(path, structure, integration)
    _check_joint_entries(root.tables("joints"), system)
    analysis = _analysis(root.table("analysis"), system)
    return Model(path, source, name, description, structure, system, analysis)
