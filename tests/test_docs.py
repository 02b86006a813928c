"""The documentation stands alone: no file a user gets refers outside the repository, and every
relative link in the Markdown files points at a file (and heading) that exists."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
USER_FILES = sorted(
    [ROOT / "README.md", ROOT / "CHANGELOG.md", *ROOT.glob("docs/**/*.md"), *ROOT.glob("benchmarks/*.md")]
    + [
        *ROOT.glob("src/ancf/**/*.py"),
        *(p for p in ROOT.glob("examples/**/*") if p.is_file()),
        *ROOT.glob("benchmarks/*.py"),
    ]
)
# what a user cannot follow: our brief, the sibling folders of the checkout, internal labels
OUTSIDE = re.compile(r"PHYSICS\.md|DESIGN\.md|\.\./shared|\.\./\.library|\bissue \d+|\bmethod R\b|Findings, \d")
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def anchors(markdown: str) -> set[str]:
    """The anchors MkDocs (and GitHub) give the headings: lower case, punctuation dropped, spaces to '-'."""
    out = set()
    for heading in re.findall(r"^#+\s+(.+?)\s*$", markdown, flags=re.M):
        text = re.sub(r"[`*$\\]", "", heading).lower()
        out.add(re.sub(r"\s+", "-", re.sub(r"[^\w\s-]", "", text)).strip("-"))
    return out


@pytest.mark.parametrize("path", USER_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_nothing_refers_outside_the_repository(path):
    for number, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
        assert not OUTSIDE.search(line), f"{path.relative_to(ROOT)}:{number}: {line.strip()}"


@pytest.mark.parametrize("path", [p for p in USER_FILES if p.suffix == ".md"], ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path):
    for target in LINK.findall(path.read_text()):
        if re.match(r"[a-z]+:|mailto:", target):
            continue
        file, _, anchor = target.partition("#")
        linked = (path.parent / file).resolve() if file else path
        assert linked.exists(), f"{path.relative_to(ROOT)}: link to {target}: no such file"
        assert linked.is_relative_to(ROOT), f"{path.relative_to(ROOT)}: link to {target} leaves the repository"
        if anchor and linked.suffix == ".md":
            assert anchor in anchors(linked.read_text()), f"{path.relative_to(ROOT)}: link to {target}: no such heading"
