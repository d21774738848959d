"""Contact points on cylinder, capsule and sphere surfaces of a link."""

import math

import numpy as np
import pytest

from pingrasp.model.contacts import facing_angle, surface_bounds, surface_point_numeric
from pingrasp.model.hand import ContactSurface, Hand


def _surface(kind, radius=0.01, half=0.02, placement=None):
    T = np.eye(4) if placement is None else placement
    return ContactSurface("r", "link", 0, kind, radius, half, T)


def _placement():
    c, s = math.cos(0.4), math.sin(0.4)
    T = np.eye(4)
    T[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
    T[:3, 3] = [0.01, 0.02, 0.03]
    return T


@pytest.mark.parametrize("a, b", [(0.0, 0.0), (1.0, -0.02), (-2.5, 0.015)])
def test_cylinder_point_lies_on_the_surface_with_outward_normal(a, b):
    T = _placement()
    s = _surface("cylinder", placement=T)
    x, n = surface_point_numeric(s, [a, b])
    local = T[:3, :3].T @ (x - T[:3, 3])
    assert math.hypot(local[0], local[1]) == pytest.approx(0.01, abs=1e-16)
    assert local[2] == pytest.approx(b, abs=1e-16)
    nl = T[:3, :3].T @ n
    assert np.linalg.norm(n) == pytest.approx(1, abs=1e-15)
    np.testing.assert_allclose(nl, [local[0] / 0.01, local[1] / 0.01, 0], atol=1e-15)


def test_sphere_point_and_normal():
    s = _surface("sphere", radius=0.02, half=0.0)
    x, n = surface_point_numeric(s, [0.3, 0.7])
    assert np.linalg.norm(x) == pytest.approx(0.02, abs=1e-16)
    np.testing.assert_allclose(n, x / 0.02, atol=1e-15)


def test_capsule_is_continuous_across_the_seam_and_covers_the_cap():
    s = _surface("capsule", radius=0.01, half=0.02)
    eps = 1e-9
    x0, n0 = surface_point_numeric(s, [0.5, 0.02 - eps])
    x1, n1 = surface_point_numeric(s, [0.5, 0.02 + eps])
    assert np.linalg.norm(x1 - x0) < 1e-8 and np.linalg.norm(n1 - n0) < 1e-6
    lo, hi = surface_bounds(s)
    tip, ntip = surface_point_numeric(s, [0.0, hi[1]])
    np.testing.assert_allclose(tip, [0, 0, 0.03], atol=1e-15)
    np.testing.assert_allclose(ntip, [0, 0, 1], atol=1e-15)
    # every point on the cap is one radius from the cap centre
    for b in np.linspace(0.02, hi[1], 7):
        x, _ = surface_point_numeric(s, [1.3, b])
        assert np.linalg.norm(x - [0, 0, 0.02]) == pytest.approx(0.01, abs=1e-15)


def test_bounds_follow_the_geometry():
    assert surface_bounds(_surface("cylinder"))[1][1] == pytest.approx(0.02)
    assert surface_bounds(_surface("sphere"))[1][1] == pytest.approx(math.pi / 2)


def test_facing_angle_turns_the_normal_towards_a_direction():
    T = _placement()
    s = _surface("cylinder", placement=T)
    target = T[:3, :3] @ np.array([math.cos(2.0), math.sin(2.0), 0.3])
    a = facing_angle(s, target)
    _, n = surface_point_numeric(s, [a, 0.0])
    assert n @ target / np.linalg.norm(target) > 0.95


def test_hand_contact_surfaces_are_read_from_collision_geometry():
    h = Hand("hand")
    s = h.surface("index")
    assert s.kind == "cylinder" and s.link == "index_distal"
    x, n = surface_point_numeric(s, [0.0, 0.0])
    # the digit's axis runs along the link's y from the DIP joint: the midpoint is at half length
    assert x[1] == pytest.approx(s.half_length, abs=1e-15)
    assert np.linalg.norm(n) == pytest.approx(1.0)
