"""One sweep per folder at a time (pingrasp.study.sweep.lock): a second sweep is refused at
once, naming the folder and the owner's pid; a dead owner's lock does not block."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from pingrasp.exceptions import PingraspError
from pingrasp.study import sweep
from pingrasp.study.solver import Solver
from pingrasp.study.sweep import SweepBusy, sweep_lock
from pingrasp.study.sweep.lock import LOCK_NAME

REPO = Path(__file__).resolve().parents[1]
FULL_ONLY = dict(n_z_values=(), include_full=True, progress=False, save_results=False)
HOLD = """
import sys, time
sys.path.insert(0, {repo!r})
from pingrasp.study.sweep import sweep_lock
with sweep_lock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(120)
"""


@pytest.fixture
def holder(tmp_path):
    """Another process that holds the lock of ``tmp_path / 'out'``."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", HOLD.format(repo=str(REPO)), str(out)],
                            stdout=subprocess.PIPE, text=True)  # fmt: skip
    assert proc.stdout.readline().strip() == "held"
    yield out, proc
    if proc.poll() is None:
        proc.kill()
    proc.wait()


@pytest.fixture
def no_solve(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a refused sweep solved a row")

    monkeypatch.setattr(Solver, "solve", refuse)


def test_a_second_sweep_into_a_busy_folder_fails_at_once(holder, no_solve):
    out, proc = holder
    with pytest.raises(SweepBusy) as err:
        sweep.run_sweep(("tripod",), out, **FULL_ONLY)
    msg = str(err.value)
    assert str(out.resolve()) in msg and f"pid {proc.pid}" in msg
    assert err.value.pid == proc.pid and isinstance(err.value, PingraspError)
    assert not list((out / "rows").glob("*.json"))


def test_the_command_says_so_in_one_line_and_exits_2(holder):
    out, proc = holder
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    res = subprocess.run(
        [sys.executable, "-m", "pingrasp", "sweep", "--grasps", "tripod", "--n-z", "--out",
         str(out)], capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert f"another sweep is running in this folder (pid {proc.pid}" in res.stderr


def test_a_killed_owner_does_not_leave_the_lock_stuck(holder):
    out, proc = holder
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / LOCK_NAME).read_text().split()[0] == str(proc.pid), "its stale pid is there"
    with sweep_lock(out) as path:
        assert path.read_text().split()[0] == str(os.getpid())
    assert path.is_file() and path.read_text() == "", "released: the file stays, emptied"


def test_the_lock_is_reentrant_in_its_thread_and_refused_in_another(tmp_path):
    errors = []

    def other():
        try:
            with sweep_lock(tmp_path):
                pass
        except SweepBusy as exc:
            errors.append(exc)

    with sweep_lock(tmp_path), sweep_lock(tmp_path):
        t = threading.Thread(target=other)
        t.start()
        t.join()
    assert len(errors) == 1 and errors[0].pid == os.getpid()
    with sweep_lock(tmp_path):  # free again
        pass


def test_a_sweep_holds_the_lock_while_it_solves(tmp_path, monkeypatch):
    seen = []
    original = Solver.solve

    def probing(self, sc, *args, **kwargs):
        try:
            with sweep_lock(tmp_path):  # this thread holds it: re-entrant
                seen.append("same thread")
        except SweepBusy:  # pragma: no cover
            seen.append("busy")
        probe = subprocess.run(
            [sys.executable, "-c", "import sys; sys.path.insert(0, sys.argv[2]);"
             "from pingrasp.study.sweep import sweep_lock, SweepBusy\n"
             "try:\n with sweep_lock(sys.argv[1]): print('free')\n"
             "except SweepBusy as e: print('busy', e.pid)", str(tmp_path), str(REPO)],
            capture_output=True, text=True,
        )  # fmt: skip
        seen.append(probe.stdout.strip())
        return original(self, sc, *args, **kwargs)

    monkeypatch.setattr(Solver, "solve", probing)
    sweep.run_sweep(("tripod",), tmp_path, objectives=("j1",), overrides={"nodes": 3},
                    **FULL_ONLY)  # fmt: skip
    assert seen == ["same thread", f"busy {os.getpid()}"]


def test_a_folder_that_cannot_be_made_or_locked_is_a_one_line_error(tmp_path, no_solve):
    afile = tmp_path / "afile"
    afile.write_text("not a folder")
    for out in (afile, afile / "below"):
        with pytest.raises(PingraspError, match="cannot make the sweep's folder"):
            sweep.run_sweep(("tripod",), out, **FULL_ONLY)
    if os.geteuid() == 0:  # root writes into read-only folders
        return
    ro = tmp_path / "ro"
    (ro / "rows").mkdir(parents=True)
    ro.chmod(0o555)
    try:
        with pytest.raises(PingraspError, match="cannot lock the sweep's folder"):
            sweep.run_sweep(("tripod",), ro, **FULL_ONLY)
    finally:
        ro.chmod(0o755)
