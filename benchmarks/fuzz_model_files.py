"""The model-file fuzz of tests/test_fuzz_model_files.py at a release's budget: every finding (an
exception other than a ModelError naming the file, or a read slower than 30 s) is collected, not
just the first, and printed with one file that shows it; exit code 1 if one is not KNOWN.

    .venv/bin/python benchmarks/fuzz_model_files.py --examples 20000 [--seed 1]
"""

import argparse
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from hypothesis import HealthCheck, given, seed, settings

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_fuzz_model_files import KNOWN, model_files, problem  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=20000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    findings: Counter[str] = Counter()
    shown: dict[str, str] = {}
    path = Path(tempfile.mkdtemp(prefix="ancf-fuzz-")) / "fuzzed.toml"

    @seed(args.seed)
    @settings(
        max_examples=args.examples,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(text=model_files())
    def fuzz(text):
        path.write_text(text, encoding="utf-8")
        found = problem(path)
        if found is not None:
            kind = found[:160]
            findings[kind] += 1
            shown.setdefault(kind, text)

    start = time.perf_counter()
    fuzz()
    elapsed = time.perf_counter() - start
    known = {kind: next((where for start, where in KNOWN.items() if kind.startswith(start)), None) for kind in findings}
    new = sum(count for kind, count in findings.items() if known[kind] is None)
    print(
        f"{args.examples} examples (seed {args.seed}) in {elapsed:.0f} s: {sum(findings.values())} findings, {new} new"
    )
    for kind, count in findings.most_common():
        print(f"\n{count} x {kind}" + (f"\n(known: {known[kind]})" if known[kind] else "") + f"\n{shown[kind]}")
    return 1 if new else 0


if __name__ == "__main__":
    sys.exit(main())
