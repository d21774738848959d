"""The starts of a plan: reproducible from (seed, index), inside the cap, postures in limits."""

from __future__ import annotations

import numpy as np
import pytest

from pingrasp.exceptions import ScenarioError
from pingrasp.model.hand import load_hand
from pingrasp.study.plan.sampling import StartSpace, cap_direction, draw_pose, sample_start


@pytest.fixture(scope="module")
def hand():
    return load_hand("hand")


def test_a_start_depends_on_the_seed_and_its_index_only(hand):
    space = StartSpace()
    a = sample_start(space, 7, 3, length=0.03, hand=hand)
    b = sample_start(space, 7, 3, length=0.03, hand=hand)
    c = sample_start(space, 7, 4, length=0.03, hand=hand)
    d = sample_start(space, 8, 3, length=0.03, hand=hand)
    assert np.array_equal(a.approach, b.approach) and a.roll == b.roll
    assert np.array_equal(a.posture, b.posture) and a.standoff == b.standoff
    assert not np.allclose(a.approach, c.approach) and not np.allclose(a.approach, d.approach)
    # the pose drawn alone (what a failed row records) is the start's
    _, u, roll, standoff = draw_pose(space, 7, 3, 0.03)
    assert np.array_equal(u, a.approach) and roll == a.roll and standoff == a.standoff
    # and what a result's info records of it (a plan's attempt, a sweep's restart)
    pose = a.pose()
    assert list(pose) == ["approach", "roll", "standoff"]
    assert pose["approach"] == a.approach.tolist() and pose["roll"] == a.roll
    assert pose["standoff"] == a.standoff and isinstance(pose["approach"], list)


def test_approaches_lie_in_the_cap_and_fill_it():
    rng = np.random.default_rng(0)
    axis = np.array([0.0, 1.0, 1.0]) / np.sqrt(2)
    us = np.array([cap_direction(rng, axis, 40.0) for _ in range(2000)])
    assert np.allclose(np.linalg.norm(us, axis=1), 1.0)
    angles = np.degrees(np.arccos(np.clip(us @ axis, -1, 1)))
    assert angles.max() <= 40.0 + 1e-9 and angles.max() > 38.0
    # uniform over the cap's area: half of it lies within the angle whose cap is half
    half = np.degrees(np.arccos((1 + np.cos(np.radians(40.0))) / 2))
    assert abs(np.mean(angles <= half) - 0.5) < 0.04
    whole = np.array([cap_direction(rng, axis, 180.0) for _ in range(2000)])
    assert abs(np.mean(whole @ axis > 0) - 0.5) < 0.04  # the whole sphere: both halves


def test_standoff_roll_and_posture_ranges(hand):
    space = StartSpace(standoff_range=(0.9, 1.1), posture_sigma=2.0)
    for i in range(30):
        s = sample_start(space, 1, i, length=0.05, hand=hand)
        assert 0.045 <= s.standoff <= 0.055 and -np.pi <= s.roll < np.pi
        assert np.all(s.posture >= hand.lower) and np.all(s.posture <= hand.upper)


def test_parse_names_what_is_wrong():
    assert StartSpace.parse("sphere").half_angle_deg == 180.0
    half = StartSpace.parse([0, 0, -2])
    assert half.half_angle_deg == 90.0 and half.axis == (0.0, 0.0, -1.0)
    with pytest.raises(ScenarioError, match="approach"):
        StartSpace.parse("cube")
    with pytest.raises(ScenarioError, match="approach"):
        StartSpace.parse([0, 0, 0])
    with pytest.raises(ScenarioError, match="half_angle_deg"):
        StartSpace.parse([0, 0, 1], half_angle_deg=0)
    with pytest.raises(ScenarioError, match="standoff_range"):
        StartSpace(standoff_range=(1.2, 0.8))
    with pytest.raises(ScenarioError, match="posture_sigma"):
        StartSpace(posture_sigma=-1.0)
