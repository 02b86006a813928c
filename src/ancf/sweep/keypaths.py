"""Model-file key paths (``sections[1].height``, ``members[*].elements``, ``analysis.step``): the
values a sweep varies, set in the parsed TOML of the base model.

A key path is names joined by dots, each name followed by any number of ``[index]`` (an array
entry, counted from 0) or ``[*]`` (every entry). It names a value that the base model has: every
table, entry and key along it must be there, so that a misspelt key fails at once.
"""

import re

EVERY = "*"  # the step of [*]
_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_-]*)((?:\[(?:\d+|\*)\])*)")
_INDEX = re.compile(r"\[(\d+|\*)\]")


class KeyPathError(ValueError):
    """A key path that is malformed or names nothing in the base model (the message says where)."""


def parse_key_path(path: str) -> tuple[str | int, ...]:
    """The steps of a key path: table keys (str), array indices (int) and EVERY."""
    steps: list[str | int] = []
    for part in path.split("."):
        match = _PART.fullmatch(part)
        if match is None:
            raise KeyPathError(
                f"not a key path: {part!r} should be a name, name[index] or name[*] (names joined by dots)"
            )
        steps.append(match.group(1))
        steps.extend(EVERY if i == EVERY else int(i) for i in _INDEX.findall(match.group(2)))
    return tuple(steps)


def set_value(document: dict, path: str, value) -> None:
    """Set the value at key path `path` in the parsed TOML `document` (in place)."""
    _set(document, parse_key_path(path), value, "")


def _set(node, steps: tuple, value, where: str) -> None:
    step, rest = steps[0], steps[1:]
    if step == EVERY or isinstance(step, int):
        if not isinstance(node, list):
            raise KeyPathError(f"{where} is {_kind(node)} in the base model, not an array")
        if step != EVERY and step >= len(node):
            raise KeyPathError(f"{where}[{step}]: no such entry, {where} has {_entries(len(node))} in the base model")
        indices = range(len(node)) if step == EVERY else [step]
    else:
        if not isinstance(node, dict):
            raise KeyPathError(f"{where} is {_kind(node)} in the base model, not a table")
        if step not in node:
            inside = f"{where} has " + (", ".join(node) or "no keys") if where else f"its tables are {', '.join(node)}"
            raise KeyPathError(f"{_join(where, step)}: no such key in the base model ({inside})")
        indices = [step]
    for i in indices:
        if rest:
            _set(node[i], rest, value, f"{where}[{i}]" if isinstance(i, int) else _join(where, i))
        else:
            node[i] = value


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _entries(count: int) -> str:
    return "no entries" if count == 0 else f"{count} (indices 0 to {count - 1})"


def _kind(value) -> str:
    return "a table" if isinstance(value, dict) else "an array" if isinstance(value, list) else f"the value {value!r}"
