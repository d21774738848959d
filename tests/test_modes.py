"""The solve's choices as string enums, and the whole-number check (pingrasp.modes)."""

import json

import numpy as np
import pytest

from pingrasp.exceptions import ScenarioError
from pingrasp.modes import (
    MAX_NODES,
    HandModel,
    Objective,
    Planes,
    Posture,
    node_count,
    whole_number,
)


def test_members_read_as_their_values():
    assert Objective.J1_J2 == "j1+j2" and str(Objective.J1) == "j1" and f"{Planes.ALL}" == "all"
    assert f"{HandModel.FULL:>6}" == "  full"
    assert json.dumps({"m": HandModel.SYNERGY, Planes.FINAL: Posture.MEAN}) == (
        '{"m": "synergy", "final": "mean"}'
    )
    assert {"final": 1}[Planes.FINAL] == 1  # hashes as its value: a key for string tables


def test_parse_takes_members_and_values():
    assert Objective.parse("J1 + J2") is Objective.J1_J2
    assert Objective.parse(Objective.J1) is Objective.J1
    assert Planes.parse("off") is Planes.OFF and Posture.parse("rest") is Posture.REST
    assert Objective.J1_J2.uses_j2 and not Objective.J1.uses_j2


@pytest.mark.parametrize(
    "mode, value, name, message",
    [
        (Objective, "j9", None, r"objective must be one of \['j1', 'j1\+j2'\], got 'j9'"),
        (HandModel, "half", None, "model must be 'synergy' or 'full', got 'half'"),
        (Planes, "some", None, r"non_penetration must be one of \['off', 'final', 'all'\]"),
        (Posture, "open", None, r"\[initial\] posture must be 'mean' or 'rest', got 'open'"),
        (Planes, "x", "[family] non_penetration", r"^\[family\] non_penetration must be"),
    ],
)
def test_parse_names_the_setting_and_the_value(mode, value, name, message):
    with pytest.raises(ScenarioError, match=message):
        mode.parse(value, name)


def test_planes_are_ordered():
    assert Planes.ALL.covers("final") and Planes.FINAL.covers(Planes.OFF)
    assert not Planes.FINAL.covers(Planes.ALL)
    assert list(Planes.OFF.nodes(3)) == [] and list(Planes.FINAL.nodes(3)) == [3]
    assert list(Planes.ALL.nodes(3)) == [1, 2, 3]


def test_whole_number():
    assert whole_number(3, "nodes") == 3 and type(whole_number(np.int64(2), "n")) is int
    assert whole_number(15, "n_z", 1, 15) == 15
    for bad in (0, 2.0, True, "3", None):
        with pytest.raises(ScenarioError, match="nodes must be a whole number >= 1, got"):
            whole_number(bad, "nodes")
    with pytest.raises(ScenarioError, match=r"n_z must be a whole number in 1 \.\.\. 15, got 16"):
        whole_number(16, "n_z", 1, 15)


def test_node_count_is_capped():
    assert MAX_NODES == 200 and node_count(1) == 1 and node_count(np.int64(MAX_NODES)) == 200
    with pytest.raises(ScenarioError, match=r"^nodes = 201 is more time nodes .* at most 200 \("):
        node_count(201)
    with pytest.raises(ScenarioError, match=r"^--nodes = 10000 is more"):
        node_count(10000, "--nodes")
    for bad in (0, -3, 2.0, True, "10"):
        with pytest.raises(ScenarioError, match=r"nodes must be a whole number in 1 \.\.\. 200"):
            node_count(bad)
