"""A property-based fuzz of model files: the examples mutated (extreme numbers, wrong types, keys removed,
entries duplicated, random names) must give a Model or one ModelError naming the file, never any other
exception. read_model only (no solve); a fixed, derandomized budget. benchmarks/fuzz_model_files.py
runs the same fuzz at a release's budget."""

import copy
import json
import math
import signal
import tomllib
import warnings
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ancf
from ancf.io import read_model

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))
SECONDS_PER_FILE = 30  # reading one file longer than this is a finding: it hangs
# Findings reported and not yet fixed, by the start of their message: tolerated by the test, listed
# apart by the benchmark. Delete an entry with its fix.
KNOWN: dict[str, str] = {}

EXTREMES = [
    0, -1, 1, 2, 10**6, 10**9, 2**63 - 1, -(2**63),
    0.0, -0.0, 1e-300, 5e-324, 1e-12, 1e12, 1e200, 1e300, 1.7e308, -1e300, math.inf, -math.inf, math.nan,
    "", " ", ".", "..", "a/b", "a\\b", "\x00", "\t", "\n", "x" * 200, "static", "dynamic", "modal", "hinge",
    True, False, [], [0.0], [1.0, 2.0, 3.0], [math.nan, 0.0], [1e300, -1e300], ["a", "b"], {}, [[[[0]]]],
]  # fmt: skip
SCALES = [0, -1, 1e-300, 1e-12, 1e-6, 1 + 1e-15, 1e6, 1e12, 1e300, 10**6, 10**12]
values = st.one_of(
    st.sampled_from(EXTREMES),
    st.integers(-10, 100),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=3),  # points and vectors of the plane and of space
)


def toml_value(value) -> str:
    """value as TOML (inline tables and arrays; JSON's string escapes are TOML's)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_document(data: dict) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in data.items())


def places(data) -> list[tuple]:
    """The path (keys and indices) of every value inside data."""
    inner = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    return [(key,) + rest for key, value in inner for rest in [()] + places(value)]


def container(data, path):
    for key in path[:-1]:
        data = data[key]
    return data


@st.composite
def model_files(draw) -> str:
    """An example file with one to three mutations."""
    data = tomllib.loads(draw(st.sampled_from(EXAMPLES)).read_text())
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(places(data)))
        parent, key = container(data, path), path[-1]
        action = draw(st.sampled_from(["scale"] * 3 + ["value"] * 2 + ["remove", "duplicate", "rename"]))
        number = isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool)
        if action == "scale" and number:  # the same type, an extreme size: deeper checks are reached
            scaled = parent[key] * draw(st.sampled_from(SCALES))
            parent[key] = int(scaled) if isinstance(parent[key], int) and math.isfinite(scaled) else scaled
        elif action in ("value", "scale"):
            parent[key] = copy.deepcopy(draw(values))  # later mutations must not change EXTREMES
        elif action == "remove":
            del parent[key]
        elif action == "duplicate" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
        elif action == "rename" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = parent.pop(key)
        if not places(data):
            break
    return toml_document(data)


def _timeout(signum, frame):
    raise TimeoutError(f"reading took more than {SECONDS_PER_FILE} s")


def problem(path: Path) -> str | None:
    """What is wrong with reading the model file at path: None if it gives a Model or a ModelError
    naming the file, else the exception's type and message."""
    previous = signal.signal(signal.SIGALRM, _timeout)
    signal.alarm(SECONDS_PER_FILE)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a crossing of members, say: warnings are allowed
            read_model(path)
    except ancf.ModelError as err:
        if not str(err).startswith(f"{path}: "):
            return f"ModelError without the file name: {err}"
    except Exception as err:  # noqa: BLE001 - any other is the finding
        return f"{type(err).__name__}: {err}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return None


@settings(
    max_examples=1500,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(text=model_files())
def test_a_mutated_model_file_gives_a_model_or_one_model_error(tmp_path_factory, text):
    path = tmp_path_factory.getbasetemp() / "fuzzed.toml"
    path.write_text(text, encoding="utf-8")
    found = problem(path)
    assert found is None or found.startswith(tuple(KNOWN)), text
