"""Each stage in its floor: the modules of src/ancf import no module of a later stage, and no import
circle closes.

The import graph is read from the sources (ast), nothing is imported. Every `import` and `from ...
import` of an ancf module counts, at the top of a module or inside a function alike: a lazy import
changes when a module is loaded, not which stage it needs. Not counted: the package __init__ that
Python runs before a submodule (importing ancf.io.results runs ancf/io/__init__.py first; the
submodule does not depend on it), and the names ancf/__init__ looks up on first use in its table
_API (strings naming the public API, which sits on top of everything).
"""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

# The stages, earliest first: a module imports modules of its own stage and of earlier ones only.
# An entry names a module or a package (all of its modules but those with an entry of their own),
# relative to ancf; "__init__" is the package ancf itself, which re-exports the API by name only.
LAYERS = [
    ["__init__", "compile_cache"],
    ["errors", "dispatch", "quadrature", "time_functions", "geometry", "mapping"],
    ["constraints", "loads"],
    ["elements.base", "elements.nodes", "elements.hermite"],
    ["elements.cable2d", "elements.cable3d", "elements.bar", "elements.beam3d"],
    ["elements"],
    ["model"],
    ["mesh"],
    ["joints"],
    ["drives", "loads.build"],
    ["assembly"],
    ["linalg"],
    ["system"],
    ["initial", "solution", "mechanisms"],
    ["solvers"],
    ["post"],
    ["analysis"],
    ["io"],
    ["plausibility"],
    ["warm_up"],
    ["sweep"],
    ["studies"],
    ["cli", "__main__"],
]


def module_name(path: Path) -> str:
    """ancf.io.results for src/ancf/io/results.py, ancf.io for src/ancf/io/__init__.py."""
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(path): path for path in sorted((SRC / "ancf").rglob("*.py"))}


def imports(module: str) -> list[tuple[str, int]]:
    """The ancf modules that `module` imports, each with the line of the import."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package, one level up per further dot
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parent + ([node.module] if node.module else []))
            for alias in node.names:  # `from ancf import constraints` imports the module ancf.constraints
                found.append((f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base, node.lineno))
    return [(target, line) for target, line in found if target in MODULES and target != module]


def layer(module: str) -> int | None:
    """The index in LAYERS of the module's stage, by its longest entry (None: it has none)."""
    name = "__init__" if module == "ancf" else module.removeprefix("ancf.")
    best, index = "", None
    for i, entries in enumerate(LAYERS):
        for entry in entries:
            covers = name == entry or (entry != "__init__" and name.startswith(entry + "."))
            if covers and len(entry) > len(best):
                best, index = entry, i
    return index


def where(module: str, line: int) -> str:
    """file:line: the import statement, for a failure message."""
    path = MODULES[module]
    text = path.read_text(encoding="utf-8").splitlines()[line - 1].strip()
    return f"{path.relative_to(SRC.parent)}:{line}: {text}"


def stage(module: str) -> str:
    return " / ".join(LAYERS[layer(module)])


def test_every_module_has_a_stage_and_every_entry_one_place():
    entries = [entry for entries in LAYERS for entry in entries]
    assert len(entries) == len(set(entries)), "an entry of LAYERS is given twice"
    missing = [str(MODULES[m].relative_to(SRC.parent)) for m in MODULES if layer(m) is None]
    assert not missing, f"modules in no stage (add them to LAYERS in tests/test_layers.py): {missing}"


def test_no_module_imports_from_a_later_stage():
    upward = [
        f"{where(module, line)}\n    {module} (stage {stage(module)}) imports {target} (later stage {stage(target)})"
        for module in MODULES
        for target, line in imports(module)
        if layer(target) > layer(module)
    ]
    assert not upward, "imports from a later stage:\n" + "\n".join(upward)


def test_no_import_circle():
    graph = {module: imports(module) for module in MODULES}
    done: set[str] = set()

    def circle_from(start: str) -> list[tuple[str, int]] | None:
        """A circle reachable from start, as (module, line of its import of the next) pairs."""
        path: list[tuple[str, int]] = []  # the modules being visited, each with the import followed
        on_path: dict[str, int] = {}

        def visit(module: str):
            on_path[module] = len(path)
            for target, line in graph[module]:
                path.append((module, line))
                if target in on_path:
                    return path[on_path[target] :]
                if target not in done and (circle := visit(target)) is not None:
                    return circle
                path.pop()
            del on_path[module]
            done.add(module)
            return None

        return visit(start)

    for module in MODULES:
        if module not in done and (circle := circle_from(module)) is not None:
            raise AssertionError("an import circle:\n" + "\n".join(where(m, line) for m, line in circle))
