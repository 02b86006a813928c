"""The code's layout: what a node's coordinates mean is said where node types, elements and geometry
are (elements/, geometry.py), and nowhere else; so is the plane's rotation matrix."""

import re
from pathlib import Path

from ancf.elements import ELEMENT_TYPES

SOURCE = Path(__file__).resolve().parent.parent / "src" / "ancf"
OWNERS = ("elements", "geometry.py")
# [[c, -s], [s, c]] or a one-line variant: a 2 x 2 rotation written out
ROTATION = re.compile(r"\[\[\s*[\w.()]+\s*,\s*-\s*[\w.()]+\s*\]\s*,\s*\[\s*[\w.()]+\s*,\s*[\w.()]+\s*\]\]")


def outside_owners():
    for path in sorted(SOURCE.rglob("*.py")):
        if path.relative_to(SOURCE).parts[0] not in OWNERS:
            yield path, path.read_text()


def block_names() -> set[str]:
    return {b.name for t in ELEMENT_TYPES.values() for b in t.blocks}


def test_no_module_but_the_owners_names_a_coordinate_block():
    names = block_names()
    assert {"r", "r_s"} <= names  # the planar beam's position and slope
    # a one-letter name ("r") is too common a string (a file mode): it counts where it is compared
    patterns = [re.compile(rf"""["']{re.escape(n)}["']""") for n in names if len(n) > 1]
    patterns += [re.compile(rf"""==\s*["']{re.escape(n)}["']|["']{re.escape(n)}["']\s*==""") for n in names]
    found = [
        f"{path.relative_to(SOURCE)}:{i + 1}: {line.strip()}"
        for path, text in outside_owners()
        for i, line in enumerate(text.splitlines())
        if any(p.search(line) for p in patterns)
    ]
    assert not found, "coordinate blocks named outside the node types and elements:\n" + "\n".join(found)


def test_no_module_but_geometry_writes_a_rotation_matrix():
    found = [
        f"{path.relative_to(SOURCE)}:{text[: m.start()].count(chr(10)) + 1}: {m.group(0)}"
        for path, text in outside_owners()
        for m in ROTATION.finditer(text)
    ]
    assert not found, "rotation matrices written outside ancf.geometry:\n" + "\n".join(found)


def test_the_checks_would_find_what_they_look_for():
    assert ROTATION.search("A = np.array([[c, -s], [s, c]])")
    assert ROTATION.search((SOURCE / "geometry.py").read_text())
    assert any(re.search(r"""["']r_s["']""", p.read_text()) for p in (SOURCE / "elements").glob("*.py"))
