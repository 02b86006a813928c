"""Sweep files: a base model file, the parameters to vary and what to collect (docs/sweep.md).

The runs are every combination of one of the [[cases]], one point of the [grid] (the cartesian
product of its arrays, the last key varying fastest) and one of the [random] samples; a sweep
has at least one of the three. Every problem raises one ModelError naming the sweep file and
the key.
"""

import copy
import difflib
import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ancf.errors import ModelError
from ancf.sweep.collect import Collect
from ancf.sweep.keypaths import KeyPathError, set_value

MAX_RUNS = 100_000  # each is a task holding its model text (a few kB)
TOP_KEYS = ("base", "grid", "cases", "random", "collect")
COLLECT_KEYS = ("times", "joint_strains", "points", "energies", "statistics", "frequencies")
DISTRIBUTIONS = ("uniform", "choice")


@dataclass(frozen=True)
class Sweep:
    """A sweep file read and checked: the base model, each run's parameter values (key path ->
    value), the key paths in the order of the file, and what to collect."""

    source: str  # the sweep file, for messages ("<dict>" for one given in Python)
    base: Path
    base_document: dict
    parameters: tuple[str, ...]
    runs: tuple[dict, ...]
    collect: Collect

    def model_text(self, run: dict) -> str:
        """The base model's TOML with the run's parameter values set."""
        import tomli_w

        document = copy.deepcopy(self.base_document)
        for path, value in run.items():
            set_value(document, path, value)
        return tomli_w.dumps(document)


class _Reader:
    """Errors that name the sweep file and the key."""

    def __init__(self, source: str):
        self.source = source

    def error(self, key: str, problem) -> ModelError:
        return ModelError(f"{self.source}: {key}: {problem}" if key else f"{self.source}: {problem}")

    def table(self, data: dict, key: str) -> dict:
        value = data.get(key, {})
        if not isinstance(value, dict):
            raise self.error(key, f"must be a table [{key}]")
        return value

    def allow(self, data: dict, where: str, keys) -> None:
        for key in data:
            if key not in keys:
                close = difflib.get_close_matches(key, keys, n=1)
                hint = f"did you mean {close[0]!r}?" if close else f"allowed keys are {', '.join(keys)}"
                raise self.error(f"{where}.{key}" if where else key, f"unknown key; {hint}")


def read_sweep(sweep) -> Sweep:
    """Read and check a sweep file (a path) or a sweep given as a dict (its `base` relative to
    the current directory). Each key path is tried on the base model here, so that one naming
    nothing in it fails before anything runs."""
    if isinstance(sweep, dict):
        source, data, folder = "<dict>", sweep, Path.cwd()
    else:
        path = Path(sweep)
        source, folder = str(path), path.parent
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as err:
            raise ModelError(f"{path}: cannot read the sweep file ({getattr(err, 'strerror', None) or err})") from None
        except tomllib.TOMLDecodeError as err:
            raise ModelError(f"{path}: not valid TOML: {err}") from None
    r = _Reader(source)
    r.allow(data, "", TOP_KEYS)
    base = _base(r, data, folder)
    blocks = [_cases(r, data), _grid(r, data), _random(r, data)]
    if not any(block is not None for block in blocks):
        raise r.error("", "nothing to vary: give a [grid], [[cases]] or [random] table")
    origins = _origins(r, blocks)
    blocks = [block or [{}] for block in blocks]
    count = math.prod(len(block) for block in blocks)
    if count > MAX_RUNS:
        raise r.error("", f"{count} runs, more than {MAX_RUNS}")
    runs = tuple(a | b | c for a, b, c in itertools.product(*blocks))
    document = _base_document(r, base)
    for path, origin in origins.items():  # whether each key path names a value of the base model
        try:
            set_value(copy.deepcopy(document), path, next(run[path] for run in runs if path in run))
        except KeyPathError as err:
            raise r.error(f'{origin}."{path}"', err) from None
    collect = _collect(r, data)
    _check_points(r, collect, document, origins)
    return Sweep(source, base, document, tuple(origins), runs, collect)


def _base(r: _Reader, data: dict, folder: Path) -> Path:
    base = data.get("base")
    if base is None:
        raise r.error("base", 'missing required key: the base model file, e.g. base = "../l_frame.toml"')
    if not isinstance(base, str):
        raise r.error("base", "must be a string, the path of the base model file (relative to the sweep file)")
    return folder / base


def _base_document(r: _Reader, base: Path) -> dict:
    try:
        return tomllib.loads(base.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise r.error("base", f"cannot read {base} ({getattr(err, 'strerror', None) or err})") from None
    except tomllib.TOMLDecodeError as err:
        raise r.error("base", f"{base} is not valid TOML: {err}") from None


def _flattened(table: dict, prefix: str = "", is_value=lambda value: not isinstance(value, dict)) -> dict:
    """{key path: value} of a table whose keys are key paths, written quoted ("members[*].elements")
    or as TOML dotted keys (analysis.step, which TOML nests into tables)."""
    flat = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        flat |= {path: value} if is_value(value) else _flattened(value, path, is_value)
    return flat


def _cases(r: _Reader, data: dict) -> list[dict] | None:
    if "cases" not in data:
        return None
    cases = data["cases"]
    if not isinstance(cases, list) or not cases or not all(isinstance(c, dict) for c in cases):
        raise r.error("cases", "must be a non-empty array of tables [[cases]], each key path = value")
    return [_flattened(case) for case in cases]


def _grid(r: _Reader, data: dict) -> list[dict] | None:
    if "grid" not in data:
        return None
    grid = _flattened(r.table(data, "grid"))
    if not grid:
        raise r.error("grid", "is empty: give key path = [values, ...]")
    for path, values in grid.items():
        if not isinstance(values, list) or not values:
            raise r.error(f'grid."{path}"', "must be a non-empty array of the values to run")
    if math.prod(len(values) for values in grid.values()) > MAX_RUNS:
        raise r.error("grid", f"more than {MAX_RUNS} combinations")
    return [dict(zip(grid, point)) for point in itertools.product(*grid.values())]


def _random(r: _Reader, data: dict) -> list[dict] | None:
    """`count` samples from a generator seeded with `seed`: per sample, one draw per parameter
    in the order of the file (uniform = [low, high] or choice = [values, ...])."""
    if "random" not in data:
        return None
    import numpy as np

    table = dict(r.table(data, "random"))
    seed, count = table.pop("seed", None), table.pop("count", None)
    if not _is_integer(seed) or seed < 0:
        raise r.error("random.seed", f"missing or not an integer >= 0 (got {seed!r})")
    if not _is_integer(count) or not 1 <= count <= MAX_RUNS:
        raise r.error("random.count", f"missing or not an integer from 1 to {MAX_RUNS} (got {count!r})")
    specs = _flattened(table, is_value=lambda v: not isinstance(v, dict) or any(d in v for d in DISTRIBUTIONS))
    if not specs:
        raise r.error("random", "no parameters: give key path = { uniform = [low, high] } or { choice = [...] }")
    for path, spec in specs.items():
        _check_distribution(r, f'random."{path}"', spec)
    rng = np.random.default_rng(seed)
    samples = []
    for _ in range(count):
        sample = {}
        for path, spec in specs.items():
            if "uniform" in spec:
                sample[path] = float(rng.uniform(*spec["uniform"]))
            else:
                sample[path] = spec["choice"][int(rng.integers(len(spec["choice"])))]
        samples.append(sample)
    return samples


def _check_distribution(r: _Reader, key: str, spec) -> None:
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise r.error(key, "must be { uniform = [low, high] } or { choice = [values, ...] }")
    if "uniform" in spec:
        bounds = spec["uniform"]
        numbers = isinstance(bounds, list) and len(bounds) == 2 and all(_is_number(b) for b in bounds)
        if not numbers or not bounds[0] < bounds[1]:
            raise r.error(key, f"uniform must be [low, high] with finite numbers low < high, got {bounds!r}")
    elif not isinstance(spec["choice"], list) or not spec["choice"]:
        raise r.error(key, "choice must be a non-empty array of values")


def _origins(r: _Reader, blocks: list) -> dict[str, str]:
    """The key paths of the cases, the grid and the random samples, each once and in that order,
    with the table that varies each."""
    origins: dict[str, str] = {}
    for name, block in zip(("cases", "grid", "random"), blocks):
        for path in dict.fromkeys(key for run in block or () for key in run):
            if origins.get(path, name) != name:
                raise r.error(f'{name}."{path}"', f"varied in [{origins[path]}] too: vary it in one table")
            origins[path] = name
    return origins


def _collect(r: _Reader, data: dict) -> Collect:
    table = r.table(data, "collect")
    r.allow(table, "collect", COLLECT_KEYS)
    flags = {}
    for key in ("joint_strains", "energies", "statistics", "frequencies"):
        value = table.get(key, getattr(Collect, key))
        if not isinstance(value, bool):
            raise r.error(f"collect.{key}", f"must be true or false, got {value!r}")
        flags[key] = value
    times = table.get("times")
    if times is not None and not (isinstance(times, list) and times and all(_is_number(t) for t in times)):
        raise r.error("collect.times", "must be a non-empty array of numbers: the output instants to collect at")
    points = table.get("points", [])
    if not isinstance(points, list) or not all(
        isinstance(p, list) and len(p) in (2, 3) and all(_is_number(c) for c in p) for p in points
    ):
        raise r.error("collect.points", "must be an array of points [x, y] (m), or [x, y, z] in space")
    return Collect(
        times=None if times is None else tuple(float(t) for t in times),
        points=tuple(tuple(float(c) for c in p) for p in points),
        **flags,
    )


def _check_points(r: _Reader, collect: Collect, document: dict, varied) -> None:
    """Refuse a point of collect.points with another number of coordinates than the base model's
    dimension (unless the sweep varies it): every run would fail at its end."""
    model = document.get("model")
    dimension = model.get("dimension", 2) if isinstance(model, dict) else 2
    if "model.dimension" in varied or dimension not in (2, 3):
        return  # each run's model file says what it is
    for i, point in enumerate(collect.points):
        if len(point) != dimension:
            shape = "[x, y]" if dimension == 2 else "[x, y, z]"
            raise r.error(
                f"collect.points[{i}]",
                f"{list(point)} has {len(point)} coordinates; the base model's dimension is {dimension}: give {shape}",
            )


def _is_integer(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
