"""GraspResult: JSON + NPZ round trip, atomic writes (unique temporary names, removed on
failure, modes that follow the umask), clear errors on bad files."""

import json
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from pingrasp.exceptions import PingraspError
from pingrasp.result import (
    TEMPORARY_NAME,
    GraspResult,
    atomic_write,
    atomic_write_bytes,
    atomic_write_text,
    remove_stale_temporaries,
    temporary_path,
)
from pingrasp.study.scenario import Scenario


@pytest.fixture(scope="module")
def result():
    from pingrasp.study.solver import Solver

    return Solver().solve(Scenario.load("tripod").replace(model="full", objective="j1"))


def test_round_trip(tmp_path, result):
    jpath, npath = result.save(tmp_path / "r")
    back = GraspResult.load(tmp_path / "r")
    assert back.J1 == result.J1 and back.status == result.status
    np.testing.assert_array_equal(back.trajectory, result.trajectory)
    np.testing.assert_array_equal(back.contact_points, result.contact_points)
    assert back.verification == json.loads(jpath.read_text())["verification"]
    assert GraspResult.load(npath).nodes == result.nodes
    assert set(result.summary()) >= {"status", "J1_m2", "J2", "contact_gap_m", "max_penetration_m"}


def test_no_temporary_files_left(tmp_path, result):
    result.save(tmp_path / "r")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json", "r.npz"]


def test_atomic_write_replaces_whole_file(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "old")
    atomic_write_text(p, "new")
    assert p.read_text() == "new"


def test_missing_or_bad_files_are_clear(tmp_path, result):
    with pytest.raises(PingraspError, match="result file not found"):
        GraspResult.load(tmp_path / "nothing")
    result.save(tmp_path / "r")
    (tmp_path / "r.json").write_text("{not json")
    with pytest.raises(PingraspError, match="not a valid result file"):
        GraspResult.load(tmp_path / "r")
    (tmp_path / "r.json").write_text("{}")
    with pytest.raises(PingraspError, match="missing"):
        GraspResult.load(tmp_path / "r")
    (tmp_path / "r.json").write_text("[1, 2]")
    with pytest.raises(PingraspError, match="a JSON list, not an object"):
        GraspResult.load(tmp_path / "r")
    result.save(tmp_path / "r")
    (tmp_path / "r.npz").write_bytes(b"not a zip archive")
    with pytest.raises(PingraspError, match="not a NumPy .npz archive"):
        GraspResult.load(tmp_path / "r")


def test_a_result_is_immutable(result):
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        result.J1 = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.verification = {}
    more = dataclasses.replace(result, quality={"force_closure": False})
    assert more.quality == {"force_closure": False} and result.quality == {}
    assert more.J1 == result.J1 and more.trajectory is result.trajectory


def test_the_saved_files_hold_every_field(tmp_path, result):
    import dataclasses

    jpath, _ = result.save(tmp_path / "r")
    data = json.loads(jpath.read_text())
    in_json = {f.name for f in dataclasses.fields(GraspResult)} - {
        "x", "trajectory", "joint_increments", "wrist_increments", "velocities", "torques"
    }  # fmt: skip
    assert set(data) == in_json
    back = GraspResult.load(tmp_path / "r")
    assert back.save(tmp_path / "again")[0].read_text() == jpath.read_text()


# -- atomic writes: unique temporary names, removed on failure, modes that follow the umask ---


@pytest.fixture(params=[0o022, 0o077], ids=["umask022", "umask077"])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_every_file_follows_the_umask(tmp_path, umask, result):
    from pingrasp.study import sweep
    from pingrasp.study.sweep import SweepRow

    want = 0o666 & ~umask
    atomic_write_text(tmp_path / "a.txt", "a")
    atomic_write_bytes(tmp_path / "b.bin", b"b")
    jpath, npath = result.save(tmp_path / "results" / "r")
    row = SweepRow(key="k", grasp="tripod", model="full", n_z=None, objective="j1",
                   settings_hash="h", scenario={}, settings={}, status="Solve_Succeeded",
                   converged=True, J=1e-20, J1_m2=1e-20, J2=0.0)  # fmt: skip
    sweep.write_row(tmp_path / "rows" / "k.json", row)
    sweep.make_tables([row], tmp_path / "tables")
    sweep.objectives_plot([row], tmp_path / "tables" / "objectives.png")
    with sweep.sweep_lock(tmp_path / "locked"):
        pass
    files = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert len(files) == 10
    assert {p.name: _mode(p) for p in files} == {p.name: want for p in files}
    atomic_write_text(tmp_path / "a.txt", "again")  # a replaced file: the umask's mode too
    assert _mode(tmp_path / "a.txt") == want


def test_temporary_names_are_unique_hidden_and_beside_the_target(tmp_path):
    names = {temporary_path(tmp_path / "x.json") for _ in range(100)}
    assert len(names) == 100
    for p in names:
        assert p.parent == tmp_path and p.name.startswith(".x.json.") and p.suffix == ".tmp"
        assert TEMPORARY_NAME.match(p.name)["pid"] == str(os.getpid())


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "old")
    with pytest.raises(RuntimeError), atomic_write(p) as fh:
        fh.write("half of the new")
        raise RuntimeError("the writer fails")
    assert p.read_text() == "old"
    assert [q.name for q in tmp_path.iterdir()] == ["a.txt"]


_WRITER = """
import sys
sys.path.insert(0, {repo!r})
from pingrasp.result import atomic_write_text
for _ in range(200):
    atomic_write_text(sys.argv[1], sys.argv[2] * 20000)
"""


def test_two_concurrent_writers_of_one_file(tmp_path):
    """Two processes and two threads replace one file: no error, never half a file, no
    temporary left (a fixed temporary name fails here)."""
    target = tmp_path / "same.txt"
    script = _WRITER.format(repo=str(Path(__file__).resolve().parents[1]))
    procs = [subprocess.Popen([sys.executable, "-c", script, str(target), c]) for c in "ab"]
    errors, seen = [], set()

    def write_and_read(c):
        try:
            for _ in range(100):
                atomic_write_text(target, c * 20000)
                if target.exists():
                    seen.add(target.read_text())
        except Exception as exc:  # pragma: no cover - the failure this test looks for
            errors.append(exc)

    threads = [threading.Thread(target=write_and_read, args=(c,)) for c in "cd"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [p.wait(timeout=120) for p in procs] == [0, 0]
    assert not errors
    assert seen <= {c * 20000 for c in "abcd"}, "a reader saw half a file"
    assert target.read_text() in {c * 20000 for c in "abcd"}
    assert [p.name for p in tmp_path.iterdir()] == ["same.txt"]


def test_stale_temporaries_of_dead_writers_are_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    stale = tmp_path / f".r.json.{dead}.0123456789ab.tmp"
    live = temporary_path(tmp_path / "r.json")
    other = tmp_path / ".notes.tmp"
    for p in (stale, live, other):
        p.write_text("x")
    assert remove_stale_temporaries(tmp_path) == [stale]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, other.name])


def test_the_model_label_names_the_synergies_and_a_residual_off_them(result):
    import dataclasses

    assert result.model_label() == "full model"
    on = dataclasses.replace(result, n_z=5, model="synergy")
    assert on.model_label() == "n_z = 5"
    off = dataclasses.replace(on, info={**result.info, "residual": {"bound_rad": 0.1}})
    assert off.model_label() == "n_z = 5, residual <= 0.1 rad"
    info = {**result.info, "residual": {"bound_rad": 0.1, "patterns": ["ring_*", "little_*"]}}
    thumb = dataclasses.replace(on, info=info)
    assert thumb.model_label() == "n_z = 5, residual <= 0.1 rad on ring_*, little_*"
