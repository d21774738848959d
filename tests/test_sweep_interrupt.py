"""A sweep interrupted, end to end through ``python -m pingrasp sweep``.

``kill -9`` of a ``--jobs 2`` sweep leaves no process behind (workers and multiprocessing's
resource tracker die with it) and the resumed sweep gives every row exactly once, equal
(but for times and pids) to an uninterrupted run; Ctrl-C (SIGINT to the process group)
ends a sweep within seconds with exit code 130, every finished row kept and no temporary
file left.  The tripod grasp with non-penetration at its final node (rows of about half a
second, most of it in IPOPT, where CasADi swallows a KeyboardInterrupt); the helpers are
benchmarks/kill_sweep.py's, which does the same with 10 random kills.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("kill_sweep", REPO / "benchmarks" / "kill_sweep.py")
ks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ks)

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")
N_Z = (15, 12, 9, 6, 3, 1)  # 6 x 2 synergy rows + 2 full-model rows


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """The scenario file and an uninterrupted run's rows (the reference)."""
    folder = tmp_path_factory.mktemp("interrupt")
    scenario = ks.scenario_file(folder, nodes=10, non_penetration="final")
    cmd = ks.sweep_command(scenario, folder / "reference", 1, N_Z)
    rc, _ = ks.run_to_end(cmd, folder / "reference.log", timeout=600)
    assert rc == 0, (folder / "reference.log").read_text()[-2000:]
    return folder, scenario, ks.rows_of(folder / "reference")


def _rows(out: Path) -> dict[str, str]:
    files = sorted((out / "rows").glob("*.json")) if (out / "rows").is_dir() else []
    return {p.name: p.read_text() for p in files if not p.name.startswith(".")}


def _wait_for_rows(out: Path, more_than: int, proc, timeout: float = 300) -> int:
    """Wait until ``out`` has more than ``more_than`` rows (or the sweep ended)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout and proc.poll() is None:
        n = len(_rows(out))
        if n > more_than:
            return n
        time.sleep(0.02)
    return len(_rows(out))


def test_kill_9_of_a_parallel_sweep_leaves_nothing_and_resumes_exactly(work):
    folder, scenario, reference = work
    out, log = folder / "killed", folder / "killed.log"
    cmd = ks.sweep_command(scenario, out, 2, N_Z)
    for _ in range(2):  # killed twice while its workers solve, then resumed to the end
        proc = ks.start(cmd, log)
        try:
            _wait_for_rows(out, len(_rows(out)), proc)
            assert proc.poll() is None, "the sweep ended before it could be killed"
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
            assert ks.wait_gone(proc.pid, timeout=15) is not None, (
                f"processes left: {ks.session_processes(proc.pid)}"
            )
        finally:
            ks.kill_session(proc.pid)
    assert len(_rows(out)) < len(reference)
    rc, _ = ks.run_to_end(cmd, log, timeout=600)
    assert rc == 0, log.read_text()[-2000:]
    assert ks.differences(reference, ks.rows_of(out)) == []
    assert ks.temporaries(out) == []


@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_stops_a_sweep_within_seconds_keeping_its_finished_rows(work, jobs):
    folder, scenario, reference = work
    out, log = folder / f"ctrl_c_{jobs}", folder / f"ctrl_c_{jobs}.log"
    proc = ks.start(ks.sweep_command(scenario, out, jobs, N_Z), log)
    try:
        _wait_for_rows(out, 0, proc)
        kept = _rows(out)
        assert proc.poll() is None and kept, "the sweep ended before Ctrl-C"
        t0 = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        rc = proc.wait(timeout=30)
        stopped = time.monotonic() - t0
        assert rc == 130, log.read_text()[-2000:]
        assert stopped < 5.0
        assert ks.wait_gone(proc.pid, timeout=5) is not None, ks.session_processes(proc.pid)
    finally:
        ks.kill_session(proc.pid)
    rows = _rows(out)
    assert len(rows) <= len(kept) + jobs + 1, "it stopped at once (at most the rows running)"
    assert {k: rows[k] for k in kept} == kept, "every row finished before Ctrl-C is kept"
    for name, text in rows.items():  # and the rows are right (the one solved as Ctrl-C came)
        assert ks.comparable(json.loads(text)) == ks.comparable(reference[name]), name
    assert ks.temporaries(out) == []
    assert "pingrasp: interrupted" in log.read_text()
