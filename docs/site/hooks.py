"""MkDocs hooks: the site's Overview and Benchmarks pages are README.md and benchmarks/README.md,
read at build time (one source for each), with their links rewritten for the site; the API reference
lists the names of `ancf.__all__`, so it cannot drift from the package."""

import re
import sys
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
PAGES = {"index.md": ROOT / "README.md", "benchmarks.md": ROOT / "benchmarks" / "README.md"}
# links as written in the repository -> the site's pages (relative to docs/)
LINKS = {"../README.md": "index.md", "README.md": "index.md", "../benchmarks/README.md": "benchmarks.md"}


def _rewrite(markdown: str, source: Path) -> str:
    """Links of a page read from `source` as the site needs them: docs/x.md -> x.md, the two READMEs
    -> their pages, other repository files -> plain text (they are not on the site)."""

    def link(match: re.Match) -> str:
        text, target = match.group(1), match.group(2)
        if re.match(r"[a-z]+://|#", target):
            return match.group(0)
        path, _, anchor = target.partition("#")
        resolved = (source.parent / path).resolve()
        for page, file in PAGES.items():
            if resolved == file:
                return f"[{text}]({page}{'#' + anchor if anchor else ''})"
        if resolved.is_relative_to(ROOT / "docs"):
            return f"[{text}]({resolved.relative_to(ROOT / 'docs').as_posix()}{'#' + anchor if anchor else ''})"
        return f"{text} (`{resolved.relative_to(ROOT).as_posix()}` in the repository)"

    return re.sub(r"(?<!!)\[([^\]]+)\]\(([^)\s]+)\)", link, markdown)


def _api_page() -> str:
    """One mkdocstrings entry per public name, by the module that defines it (`import ancf` is lazy,
    so the documentation tool cannot follow the names through the package)."""
    sys.path.insert(0, str(ROOT / "src"))
    import ancf

    entries = "\n\n".join(f"::: {ancf._API[name]}.{name}" for name in ancf.__all__)
    return (
        "# API reference\n\nThe public API is what `import ancf` gives (the names of `ancf.__all__`); "
        "each entry below is importable as `ancf.<name>`. Generated from the docstrings.\n\n" + entries + "\n"
    )


def on_files(files, config):
    for page, source in PAGES.items():
        files.append(File.generated(config, page, content=source.read_text(encoding="utf-8")))
    files.append(File.generated(config, "api.md", content=_api_page()))
    return files


def on_page_markdown(markdown, page, config, files):
    source = PAGES.get(page.file.src_uri, ROOT / "docs" / page.file.src_uri)
    markdown = _rewrite(markdown, source)
    if page.file.src_uri == "index.md":  # README's images live in docs/img
        markdown = markdown.replace("](docs/img/", "](img/")
    return markdown
