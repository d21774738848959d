"""coal's independent distances between the hand and the object."""

import numpy as np
import pinocchio as pin
import pytest

from pingrasp.analysis.verify import link_distances, verify_grasp
from pingrasp.model.hand import Hand
from pingrasp.model.objects import Sphere


@pytest.fixture(scope="module")
def hand():
    return Hand("hand")


def _straight_hand_surface(hand, role):
    """The straight hand's q, a contact surface, and the surface primitive's world pose."""
    q = hand.configuration(np.zeros(hand.n_joints))
    d = hand.model.createData()
    pin.framesForwardKinematics(hand.model, d, q)
    s = hand.surface(role)
    return q, s, d.oMf[s.frame_id] * pin.SE3(s.placement)


def test_distance_to_a_sphere_next_to_the_distal_phalanx(hand):
    q, s, M = _straight_hand_surface(hand, "index")
    # a sphere 5 mm from the side of the index distal cylinder, at its middle
    side = M.rotation[:, 1]  # palmar side of the digit
    obj = Sphere(position=M.translation + side * (s.radius + 0.005 + 0.01), radius=0.01)
    dist = link_distances(hand, q, obj)
    assert dist["index_distal"] == pytest.approx(0.005, abs=1e-9)
    rep = verify_grasp(hand, q, obj, ["index_distal"])
    assert rep["max_contact_gap"] == pytest.approx(0.005, abs=1e-9)
    assert rep["max_penetration"] == 0.0


def test_penetration_is_reported(hand):
    q, s, M = _straight_hand_surface(hand, "middle")
    obj = Sphere(position=M.translation + M.rotation[:, 1] * (s.radius + 0.01 - 0.002), radius=0.01)
    rep = verify_grasp(hand, q, obj, ["middle_distal"])
    assert rep["max_penetration"] == pytest.approx(0.002, abs=1e-6)
    assert "middle_distal" in rep["penetrating_links"]
    assert rep["max_contact_gap"] == 0.0
