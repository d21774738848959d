"""GraspResult: JSON + NPZ round trip, atomic writes, clear errors on bad files."""

import json

import numpy as np
import pytest

from pingrasp.exceptions import PingraspError
from pingrasp.result import GraspResult, atomic_write_text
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
        "x", "trajectory", "joint_increments", "wrist_increments"
    }  # fmt: skip
    assert set(data) == in_json
    back = GraspResult.load(tmp_path / "r")
    assert back.save(tmp_path / "again")[0].read_text() == jpath.read_text()
