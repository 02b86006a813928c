"""The reference-study command on a reduced set of cases: outputs, columns and physics."""

import csv
import subprocess
import sys
import time

import pytest
from specializations import SPECIALIZATIONS

from ancf import cli
from ancf.studies import paper2019

EXPECTED_FIRST = "problem,method,integration,recovery,H2,elements_per_member,t,strain_left,strain_right,ratio".split(
    ","
)
H1 = 0.008


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "results"
    start = time.perf_counter()
    run = paper2019.run_paper(
        out,
        quick=True,
        progress=False,
        workers=1,
        heights=(0.002,),
        straight_elements=(4,),
        folded_elements=(8,),
        angles=(-90.0,),
    )
    return out, run, time.perf_counter() - start


def read_rows(out):
    with open(out / "joint_strains.csv", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [dict(zip(header, line)) for line in reader]
    return header, rows


def test_outputs_exist_and_columns(reduced):
    out, _, _ = reduced
    header, rows = read_rows(out)
    assert header[: len(EXPECTED_FIRST)] == EXPECTED_FIRST
    assert header == paper2019.COLUMNS
    # 2 problems x 2 methods x 2 integrations x 2 recoveries
    assert len(rows) == 16
    assert {r["problem"] for r in rows} == {"straight", "folded"}
    assert {r["recovery"] for r in rows} == {"kinematic", "force"}
    assert all(r["completed"] == "true" for r in rows)
    assert (out / "report.md").stat().st_size > 1000
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(pngs) >= 6
    report = (out / "report.md").read_text()
    for name in pngs:
        assert f"]({name})" in report
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".results.")]  # no temporary left
    # (no wall-time assertion: the first run after a core edit includes Numba's recompilation)


def test_joint_strain_physics(reduced):
    _, rows = read_rows(reduced[0])
    num = [
        {k: (float(v) if k in ("H2", "strain_left", "strain_right", "ratio") else v) for k, v in r.items()}
        for r in rows
    ]

    def pick(**kw):
        (r,) = [r for r in num if all(r[k] == v for k, v in kw.items())]
        return r

    for integ in ("lobatto", "gauss"):
        for problem in ("straight", "folded"):
            # method T forces equal slope lengths at B
            assert pick(problem=problem, method="transformation", integration=integ, recovery="kinematic")[
                "ratio"
            ] == pytest.approx(1.0, abs=1e-12)
            # force balance recovers method C's joint strains from method T's motion
            tf = pick(problem=problem, method="transformation", integration=integ, recovery="force")
            cf = pick(problem=problem, method="constraint", integration=integ, recovery="force")
            assert tf["strain_left"] == pytest.approx(cf["strain_left"], rel=0.02)
            assert tf["strain_right"] == pytest.approx(cf["strain_right"], rel=0.02)
        for method in ("transformation", "constraint"):
            r = pick(problem="straight", method=method, integration=integ, recovery="force")
            assert r["ratio"] == pytest.approx(H1 / r["H2"], rel=0.05)
            assert r["strain_left"] > 0  # the falling, swinging beam is stretched at B
    # Lobatto: method C's kinematic jump is right already on 4 elements, and the folded beam's two
    # recoveries agree; the folded members carry different strains.
    ck = pick(problem="straight", method="constraint", integration="lobatto", recovery="kinematic")
    assert ck["ratio"] == pytest.approx(H1 / ck["H2"], rel=0.02)
    fk = pick(problem="folded", method="constraint", integration="lobatto", recovery="kinematic")
    ff = pick(problem="folded", method="constraint", integration="lobatto", recovery="force")
    assert fk["strain_left"] == pytest.approx(ff["strain_left"], rel=0.01)
    assert fk["strain_right"] == pytest.approx(ff["strain_right"], rel=0.01)
    assert abs(ff["ratio"] - 1.0) > 0.2


def test_failed_build_keeps_earlier_output(tmp_path, monkeypatch):
    out = tmp_path / "results"
    out.mkdir()
    (out / "keep.txt").write_text("earlier run")

    def broken(tmp):
        (tmp / "partial.csv").write_text("x")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        paper2019._write_atomically(out, broken)
    assert (out / "keep.txt").read_text() == "earlier run"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]
    paper2019._write_atomically(out, lambda tmp: (tmp / "new.txt").write_text("new"))
    assert sorted(p.name for p in out.iterdir()) == ["new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_ancf_paper_parses_its_arguments(monkeypatch, tmp_path):
    seen = {}

    def fake(out_dir, quick=False, progress=True, workers=2, scheduler=None):
        seen.update(out=out_dir, quick=quick, progress=progress, workers=workers)
        return paper2019.PaperRun(out_dir, [], {}, [], 0.0, 0.0, 0.0)

    monkeypatch.setattr(paper2019, "run_paper", fake)
    assert cli.main(["paper", "--out", str(tmp_path / "x"), "--quick", "--workers", "1"]) == 0
    assert seen == dict(out=str(tmp_path / "x"), quick=True, progress=True, workers=1)
    assert cli.main(["paper", "--out", str(tmp_path / "y"), "-q"]) == 0
    assert seen == dict(out=str(tmp_path / "y"), quick=False, progress=False, workers=2)
    with pytest.raises(SystemExit):
        cli.main(["paper", "--out", str(tmp_path / "z"), "--no-progress"])  # the old flag: a usage error


STUDY_COVERAGE = (
    SPECIALIZATIONS
    + """
from ancf.studies import paper2019


cases = paper2019.study_cases((0.002,), (4,), (8,), (-90.0,), paper2019.METHODS, paper2019.INTEGRATIONS)
paper2019.warm_up_kinds(cases)
before = specializations()
for case in cases:
    paper2019.run_case(paper2019.replace(case, t_end=3 * case.step))
print({k: n for k, n in specializations().items() if n != before.get(k, 0)})
"""
)


def test_the_studys_warm_up_has_every_kernel_its_runs_call():
    """No run of the study compiles: its wall time is the solve's (the report gives compiling apart)."""
    proc = subprocess.run([sys.executable, "-c", STUDY_COVERAGE], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "{}", proc.stdout


def test_the_report_names_the_command_and_the_compile_time(reduced):
    out, run, _ = reduced
    report = (out / "report.md").read_text()
    assert "Generated by `ancf paper` --quick" in report
    assert f"Kernels compiled (or loaded from Numba's cache) first: {run.compile_wall_time_s:.1f} s" in report


def test_the_study_on_a_dask_cluster_gives_the_same_table_bit_for_bit(reduced, tmp_path):
    """`ancf paper --scheduler local`: the same runs as tasks of a LocalCluster of 2 workers; the
    joint_strains.csv is that of the process pool, but for the wall times."""
    pytest.importorskip("dask.distributed")
    out, serial, _ = reduced
    on_dask = paper2019.run_paper(
        tmp_path / "dask", quick=True, progress=False, workers=2, scheduler="local",
        heights=(0.002,), straight_elements=(4,), folded_elements=(8,), angles=(-90.0,),
    )  # fmt: skip
    assert len(on_dask.rows) == len(serial.rows) == 16

    def without_times(rows):
        return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in rows]

    assert without_times(on_dask.rows) == without_times(serial.rows)
