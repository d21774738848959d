"""The studies' process pool (pingrasp.study.pool): outcomes, crash isolation, worker state."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from pingrasp.study.pool import Failure, ProcessPool

_OFFSET = 0  # set in each worker by _start


def _square_or_die(task):
    """Work of the tests: task**2; "die" kills its process, "raise" raises."""
    if task == "die":
        os._exit(3)  # a crash in native code, as the worker's parent sees it
    if task == "raise":
        raise ValueError("this task raises")
    return task * task, os.getpid()


def _start(offset: int) -> None:
    global _OFFSET
    _OFFSET = offset


def _offset_plus(task: int) -> int:
    return _OFFSET + task


def test_every_task_gives_its_outcome_in_workers():
    out = dict(ProcessPool(2).run(_square_or_die, [1, 2, 3, 4, 5]))
    assert sorted(out) == [0, 1, 2, 3, 4]
    assert [out[i][0] for i in range(5)] == [1, 4, 9, 16, 25]
    assert all(pid != os.getpid() for _, pid in out.values())


def test_a_task_that_kills_its_process_is_retried_alone_and_the_others_go_on():
    tasks = [1, 2, "die", 3, 4, 5]
    out = dict(ProcessPool(2).run(_square_or_die, tasks))
    assert sorted(out) == list(range(len(tasks))), "one outcome per task"
    died = out[2]
    assert isinstance(died, Failure) and died.died and died.error
    assert [out[i][0] for i in (0, 1, 3, 4, 5)] == [1, 4, 9, 16, 25]


def test_an_exception_that_reaches_the_pool_is_a_failure_with_its_traceback():
    out = dict(ProcessPool(2).run(_square_or_die, [3, "raise"]))
    assert out[0][0] == 9
    assert isinstance(out[1], Failure) and not out[1].died
    assert "ValueError: this task raises" in out[1].error and "Traceback" in out[1].traceback


def test_the_initializer_sets_up_each_worker():
    out = dict(ProcessPool(2, initializer=_start, initargs=(100,)).run(_offset_plus, [1, 2, 3]))
    assert out == {0: 101, 1: 102, 2: 103}
    assert _OFFSET == 0, "this process is not a worker"


def test_jobs_must_be_positive():
    with pytest.raises(ValueError, match="jobs"):
        ProcessPool(0)


# -- workers die with their parent; Ctrl-C and a closed generator stop the pool at once ------

TESTS = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(TESTS)
linux_proc = pytest.mark.skipif(not os.path.isfile("/proc/self/stat"), reason="reads /proc")


def _sleepy(task):
    """Work of the tests: ("fast", x) returns x; (folder, s) marks its pid there, sleeps s."""
    kind, value = task
    if kind == "fast":
        return value
    with open(os.path.join(kind, f"{os.getpid()}.pid"), "w") as fh:
        fh.write("running")
    time.sleep(value)
    return os.getpid()


_POOL_SCRIPT = """
import sys
sys.path[:0] = [{tests!r}, {repo!r}]
from pingrasp.study.pool import ProcessPool
from test_pool import _sleepy
if __name__ == "__main__":
    for i, out in ProcessPool(2).run(_sleepy, [({folder!r}, 60)] * 4):
        print(i, out, flush=True)
"""


def _pids(folder, n, proc=None, timeout=60.0) -> list[int]:
    """The pids of the first ``n`` workers that marked themselves in ``folder``."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        pids = [int(p.split(".")[0]) for p in os.listdir(folder) if p.endswith(".pid")]
        if len(pids) >= n:
            return pids
        assert proc is None or proc.poll() is None, "the pool's process ended early"
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} workers started in {timeout} s")


def _alive(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie is not)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def _gone(pids, timeout=10.0) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if not any(_alive(p) for p in pids):
            return True
        time.sleep(0.05)
    return False


def _session(sid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == sid and fields[0] not in ("Z", "X"):
                out.append(int(d))
    return out


def _start_pool_process(tmp_path):
    script = tmp_path / "pool.py"
    script.write_text(_POOL_SCRIPT.format(tests=TESTS, repo=REPO, folder=str(tmp_path)))
    return subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip


@linux_proc
def test_workers_and_the_resource_tracker_die_with_their_parent(tmp_path):
    proc = _start_pool_process(tmp_path)
    try:
        workers = _pids(tmp_path, 2, proc)
        assert len(_session(proc.pid)) >= 3, "the parent and its two workers (and the tracker)"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        assert _gone(workers), "the workers outlived their parent"
        assert _gone(_session(proc.pid)), f"left: {_session(proc.pid)}"
    finally:
        for pid in _session(proc.pid):
            os.kill(pid, signal.SIGKILL)


@linux_proc
def test_ctrl_c_on_the_process_group_stops_the_pool_within_a_second(tmp_path):
    proc = _start_pool_process(tmp_path)
    try:
        workers = _pids(tmp_path, 2, proc)
        t0 = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        assert time.monotonic() - t0 < 3.0
        assert b"KeyboardInterrupt" in err
        assert _gone(workers, timeout=2.0)
        assert _gone(_session(proc.pid)), f"left: {_session(proc.pid)}"
        assert len(os.listdir(tmp_path)) == 3, "no worker took a cancelled task"
    finally:
        for pid in _session(proc.pid):
            os.kill(pid, signal.SIGKILL)


@linux_proc
def test_a_closed_run_kills_its_workers_and_keeps_what_it_gave(tmp_path):
    tasks = [("fast", 7)] + [(str(tmp_path), 60)] * 3
    run = ProcessPool(2).run(_sleepy, tasks)
    first = next(run)
    assert first == (0, 7)
    workers = _pids(tmp_path, 1)
    t0 = time.monotonic()
    run.close()
    assert time.monotonic() - t0 < 5.0
    assert _gone(workers, timeout=2.0)


def test_a_dead_pools_marker_folder_is_removed(tmp_path, monkeypatch):
    import tempfile

    from pingrasp.study import pool

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    (tmp_path / f"pingrasp-pool-{dead}-abc").mkdir()
    (tmp_path / f"pingrasp-pool-{os.getpid()}-def").mkdir()
    pool.remove_dead_pool_folders()
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"pingrasp-pool-{os.getpid()}-def"]
