"""`ancf run` loses nothing: it replaces only its own files in --out, survives a kill at any step,
locks --out against a second run, and writes what a failed or interrupted run computed."""

import json
import os
import pty
import select
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest
from test_cli import L_FRAME, STEPPED, assert_clean_error, edited, failing_model, snapshot

import ancf.io
from ancf import cli

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork (and flock)")

# A model that runs for minutes: its output instants are all reached within the first second.
LONG = (("step = 0.01", "step = 1e-4"), ("t_end = 2.5", "t_end = 100.0"))
LONG_OUTPUTS = [0.001, 0.002, 0.003]


def long_model(tmp_path: Path) -> Path:
    return edited(STEPPED, tmp_path, *LONG, ("output_times = [0.6, 2.5]", f"output_times = {LONG_OUTPUTS}"))


def run_in_process(*args) -> int:
    return cli.main([*map(str, args), "-q"])


def ancf_files(out: Path) -> list[str]:
    """The files in out that `ancf run` wrote, checked against the manifest in summary.json."""
    summary = json.loads((out / "summary.json").read_text())
    assert all((out / name).is_file() for name in summary["files"]), summary["files"]
    return sorted(summary["files"])


def output_instants(out: Path) -> list[float]:
    """The output instants of the results in out; summary.json and results.h5 must agree on them."""
    summary = json.loads((out / "summary.json").read_text())
    with h5py.File(out / "results.h5") as f:
        assert f["time"][:].tolist() == [o["time"] for o in summary["outputs"]]
    shapes = [line for line in (out / "shape.pvd").read_text().splitlines() if "<DataSet" in line]
    assert len(shapes) == len(summary["outputs"])
    return [o["time"] for o in summary["outputs"]]


def hidden_entries(out: Path) -> list[str]:
    return sorted(p.name for p in out.iterdir() if p.name.startswith(".ancf-"))


def add_user_files(out: Path, model: Path) -> dict:
    """What a user keeps in a results directory: figures, notes, the model file; their contents."""
    (out / "figures").mkdir()
    (out / "figures" / "mine.png").write_bytes(b"\x89PNG\r\n\x1a\n my figure")
    (out / "notes.txt").write_text("my notes")
    shutil.copy(model, out / "model.toml")
    return {name: (out / name).read_bytes() for name in ("figures/mine.png", "notes.txt", "model.toml")}


def assert_user_files_kept(out: Path, user: dict) -> None:
    assert {name: (out / name).read_bytes() for name in user} == user


def test_a_rerun_replaces_only_the_files_that_ancf_wrote(tmp_path):
    """The README's workflow: run, plot into --out/figures, run again with the model file in --out."""
    out = tmp_path / "results"
    model = edited(STEPPED, tmp_path, ("output_times = [0.6, 2.5]", "output_times = [0.01, 0.02, 0.03]"))
    assert run_in_process("run", model, "--out", out, "--t-end", "0.03") == 0
    assert cli.main(["plot", str(out / "results.h5"), "--out", str(out / "figures")]) == 0
    figures = {p.name: p.read_bytes() for p in (out / "figures").iterdir()}
    assert "shape.png" in figures
    (out / "notes.txt").write_text("my notes")
    shutil.copy(model, out / "model.toml")
    assert len([p for p in (out / "vtk").iterdir() if p.name.startswith("shape_")]) == 3
    assert run_in_process("run", out / "model.toml", "--out", out, "--t-end", "0.01") == 0
    assert {p.name: p.read_bytes() for p in (out / "figures").iterdir()} == figures
    assert (out / "notes.txt").read_text() == "my notes" and (out / "model.toml").read_bytes() == model.read_bytes()
    assert output_instants(out) == [0.01]
    # the files of the longer earlier run that this one has not are gone; nothing else is left behind
    assert sorted(p.name for p in (out / "vtk").iterdir()) == ["joints_0000.vtp", "shape_0000.vtp"]
    assert ancf_files(out) == [
        "joints.pvd", "results.h5", "shape.pvd", "summary.json", "vtk/joints_0000.vtp", "vtk/shape_0000.vtp"
    ]  # fmt: skip
    others = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - set(ancf_files(out))
    assert others == {f"figures/{name}" for name in figures} | {"notes.txt", "model.toml"}


def step_then_kill_after(count: int, out: Path, report: int) -> None:
    """Make each step by which `ancf run` writes into out (writing a file, renaming, deleting) write
    its name to the file descriptor `report`, and the process kill itself (SIGKILL) after the
    count-th (never, if count is 0)."""
    done = []

    def step(name, function, counts=lambda *args: True):
        def then_maybe_kill(*args, **kwargs):
            result = function(*args, **kwargs)
            if counts(*args):
                done.append(name)
                os.write(report, f"{name} {stable(Path(args[-1]).name)}\n".encode())
                if len(done) == count:
                    os.kill(os.getpid(), signal.SIGKILL)
            return result

        return then_maybe_kill

    def stable(name):  # without the random part of a staging directory's name
        return f"{cli.STAGING}*" if name.startswith(cli.STAGING) else name

    def inside(*paths):
        return Path(paths[-1]).resolve().is_relative_to(out.resolve())

    ancf.io.write_hdf5 = step("write", ancf.io.write_hdf5)
    ancf.io.write_vtk = step("write", ancf.io.write_vtk)
    ancf.io.write_summary = step("write", ancf.io.write_summary)
    os.replace = step("rename", os.replace, inside)
    os.unlink = step("delete", os.unlink, inside)
    shutil.rmtree = step("remove", shutil.rmtree, inside)


def run_killed(count: int, argv: list, out: Path) -> tuple[int, list[str]]:
    """`ancf` argv in a forked child of this process, killed after its count-th step writing to out
    (step_then_kill_after); its exit code and the steps it took."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never back into pytest
        try:
            os.close(read)
            step_then_kill_after(count, out, write)
            os._exit(cli.main([*map(str, argv), "-q"]))
        finally:
            os._exit(99)
    os.close(write)
    with os.fdopen(read) as steps:
        taken = steps.read().splitlines()
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), taken


def test_a_run_killed_after_any_step_leaves_the_old_or_the_new_results(tmp_path):
    """Killed before the new results are complete, the old ones stay untouched; killed while they
    are moved in, the next run (here one that fails) finishes that first. Hidden files left by a
    killed run are removed by the next."""
    model = edited(STEPPED, tmp_path, ("output_times = [0.6, 2.5]", "output_times = [0.01, 0.02]"))
    old = tmp_path / "old"
    assert run_in_process("run", model, "--out", old, "--t-end", "0.02") == 0
    user = add_user_files(old, model)
    before, old_files = snapshot(old), ancf_files(old)

    def copy_of_old(name):
        return Path(shutil.copytree(old, tmp_path / name))

    def rerun(out):  # one output instant: the files of 0.02 s go
        return ["run", model, "--out", out, "--t-end", "0.01"]

    out = copy_of_old("uninterrupted")
    code, steps = run_killed(0, rerun(out), out)
    assert code == 0 and output_instants(out) == [0.01] and hidden_entries(out) == []
    commit = next(i for i, s in enumerate(steps) if s == "rename .ancf-ready")
    assert [s.split()[0] for s in steps[:commit]] == ["write", "write", "write"]
    assert {"delete joints_0001.vtp", "delete shape_0001.vtp", "remove .ancf-ready"} <= set(steps[commit:])
    for count in range(1, len(steps) + 1):
        out = copy_of_old(f"killed_after_{count}")
        code, taken = run_killed(count, rerun(out), out)
        assert code == -signal.SIGKILL and taken == steps[:count], (count, taken)
        assert_user_files_kept(out, user)
        if count <= commit:  # the new results were not complete: the old ones are as they were
            assert {k: v for k, v in snapshot(out).items() if not str(k).startswith(".ancf-")} == before
        # the next run on out, even one that fails, finishes what the killed one left
        assert run_in_process("run", failing_model(tmp_path), "--out", out) == 1
        assert hidden_entries(out) == [], count
        assert_user_files_kept(out, user)
        if count <= commit:
            assert snapshot(out) == before, count
        else:
            assert output_instants(out) == [0.01] and ancf_files(out) != old_files, count


def wait_for_lock(out: Path, pid: int, timeout=120.0) -> None:
    lock, start = out / cli.LOCK, time.monotonic()
    while not (lock.exists() and lock.read_text().strip() == str(pid)):
        assert time.monotonic() - start < timeout, "the first run never took the lock"
        time.sleep(0.05)


def test_a_second_run_on_the_same_out_fails_at_once(tmp_path):
    out = tmp_path / "out"
    first = subprocess.Popen(
        [sys.executable, "-m", "ancf", "run", str(long_model(tmp_path)), "--out", str(out), "-q"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        wait_for_lock(out, first.pid)
        second = subprocess.run(
            [sys.executable, "-m", "ancf", "run", str(L_FRAME), "--out", str(out)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert_clean_error(second, 2, f"ancf: error: {out} is being written by another ancf run (pid {first.pid})")
        assert first.poll() is None
    finally:
        first.kill()
        first.wait()
    # the lock dies with the process that held it
    assert run_in_process("run", L_FRAME, "--out", out) == 0
    assert hidden_entries(out) == [] and output_instants(out) == [1.0]


INTERRUPTIBLE = """
import signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # as at a terminal, even if the test runs in the background
from ancf import cli
sys.exit(cli.main(sys.argv[1:]))
"""


def read_until(fd: int, text: str | None, timeout: float) -> str:
    """What a pseudo-terminal's master reads until text has come (None: until the other side is
    closed), or until timeout."""
    seen, start = b"", time.monotonic()
    while (text is None or text.encode() not in seen) and time.monotonic() - start < timeout:
        if select.select([fd], [], [], 0.1)[0]:
            try:
                chunk = os.read(fd, 65536)
            except OSError:  # the other side was closed
                break
            if not chunk:
                break
            seen += chunk
    return seen.decode(errors="replace")


def test_ctrl_c_stops_a_run_at_once_and_writes_what_it_reached(tmp_path):
    out = tmp_path / "out"
    master, terminal = pty.openpty()  # a terminal for stderr: the run shows its progress there
    proc = subprocess.Popen(
        [sys.executable, "-c", INTERRUPTIBLE, "run", str(long_model(tmp_path)), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=terminal,
        text=True,
    )
    os.close(terminal)
    try:
        after_the_outputs = "t = 0.003 s of 100 s\r"  # the progress shown next is beyond the last output instant
        shown = read_until(master, after_the_outputs, timeout=120)
        assert after_the_outputs in shown, shown
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        rest = read_until(master, None, timeout=30)
        code = proc.wait(timeout=30)
        stopped = time.monotonic() - sent
    finally:
        proc.kill()
        os.close(master)
    assert code == 130, (shown, rest)
    assert stopped < 2.0
    lines = [line.strip() for line in rest.replace("\r", "\n").splitlines() if line.strip() and "t = " not in line[:6]]
    assert lines == [
        f"ancf: interrupted. Wrote the 3 output instants up to t = 0.003 s to {out}/, marked incomplete "
        '("complete": false in summary.json)'
    ], rest
    assert proc.stdout.read() == ""
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["error"] == "interrupted"
    assert output_instants(out) == LONG_OUTPUTS and hidden_entries(out) == []


def ctrl_c(*args, **kwargs):
    raise KeyboardInterrupt


def ctrl_c_in_numba_callback(*args, **kwargs):
    """A Ctrl-C handled in Python code that a compiled function called: it comes as chained SystemErrors."""
    try:
        try:
            ctrl_c()
        except KeyboardInterrupt as interrupt:
            raise SystemError("_numba_unpickle returned a result with an exception set") from interrupt
    except SystemError as inner:
        raise SystemError("CPUDispatcher(_advance) returned a result with an exception set") from inner


@pytest.mark.parametrize("interrupted", [ctrl_c, ctrl_c_in_numba_callback])
def test_ctrl_c_during_a_static_run_says_that_nothing_was_written(tmp_path, monkeypatch, capsys, interrupted):
    import ancf.analysis

    out = tmp_path / "out"
    monkeypatch.setattr(ancf.analysis, "solve_static", interrupted)
    assert cli.main(["run", str(L_FRAME), "--out", str(out)]) == 130
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"ancf: interrupted. No results were written (a static analysis has no partial results); {out} was not created"
    )
    assert not out.exists()


def test_a_killed_run_resumes_from_its_checkpoint_and_ends_as_an_uninterrupted_one(tmp_path):
    """kill -9 once a checkpoint is written; `--resume` on the same --out ends with the results of a
    run that was never stopped, bit for bit, and removes the checkpoint."""
    outputs = ("output_times = [0.6, 2.5]", "output_times = [0.05, 0.4, 0.8]")
    model = edited(STEPPED, tmp_path, ("step = 0.01", "step = 2e-5"), outputs, ("t_end = 2.5", "t_end = 0.8"))
    whole, out = tmp_path / "whole", tmp_path / "out"
    assert run_in_process("run", model, "--out", whole) == 0
    command = [sys.executable, "-m", "ancf", "run", str(model), "--out", str(out), "--checkpoint-every", "0", "-q"]
    killed = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    checkpoint = out / ".ancf-checkpoint"
    deadline = time.monotonic() + 120
    while not checkpoint.exists() and killed.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    killed.kill()
    killed.wait()
    assert checkpoint.exists(), "the run ended before it wrote a checkpoint"
    assert not (out / "summary.json").exists()  # killed mid-run: nothing but the checkpoint
    assert run_in_process("run", model, "--out", out, "--resume") == 0
    assert not checkpoint.exists()
    with h5py.File(whole / "results.h5") as a, h5py.File(out / "results.h5") as b:
        for name in ("time", "q", "v", "a", "lam"):
            assert (a[name][()] == b[name][()]).all(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["statistics"]["steps"] == 40_000


def test_resume_without_a_checkpoint_or_with_another_model_is_refused(tmp_path):
    outputs = ("output_times = [0.6, 2.5]", "output_times = [0.05]")
    model = edited(STEPPED, tmp_path, ("t_end = 2.5", "t_end = 0.05"), outputs)
    out = tmp_path / "out"
    assert_clean_error(ancf_cli_run(model, "--out", out, "--resume"), 2, "--resume: no checkpoint")
    static = ancf_cli_run(L_FRAME, "--out", tmp_path / "static", "--resume")
    assert_clean_error(static, 2, "--resume", "only dynamic ones resume")


def ancf_cli_run(*args):
    return subprocess.run(
        [sys.executable, "-m", "ancf", "run", *map(str, args)], capture_output=True, text=True, timeout=300
    )
