"""Contact points on cylinder, capsule, sphere and box-face surfaces of a link; pads."""

import math

import casadi as ca
import numpy as np
import pytest

from pingrasp.model.contacts import (
    facing_angle,
    pad_cosine,
    pad_start,
    surface_bounds,
    surface_point,
    surface_point_numeric,
)
from pingrasp.model.hand import ContactSurface, Hand, Pad, box_face


def _surface(kind, radius=0.01, half=0.02, placement=None, pad=None, extents=None):
    T = np.eye(4) if placement is None else placement
    return ContactSurface("r", "link", 0, kind, radius, half, T, "", pad, extents)


def _pad(direction, degrees):
    d = np.asarray(direction, dtype=float)
    return Pad(d / np.linalg.norm(d), math.radians(degrees))


def _box_face(direction, degrees=30.0):
    """The face of a 20 x 30 x 40 mm box (turned and moved by _placement) its pad faces."""
    pad = _pad(direction, degrees)
    T, half = box_face(_placement(), np.array([0.01, 0.015, 0.02]), pad.direction)
    return _surface("box_face", 0.0, 0.0, T, pad, half)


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


@pytest.mark.parametrize(
    "direction, half", [([0, 0, 1], (0.01, 0.015)), ([-1, 0.2, 0], (0.015, 0.02)),
                        ([0, -0.6, 0.3], (0.02, 0.01))],
)  # fmt: skip
def test_box_face_point_normal_and_bounds(direction, half):
    s = _box_face(_placement()[:3, :3] @ np.array(direction, dtype=float))
    np.testing.assert_allclose(s.half_extents, half)
    lo, hi = surface_bounds(s)
    np.testing.assert_allclose(hi, 0.9 * np.array(half), atol=1e-16)  # 10 % off each edge
    np.testing.assert_allclose(lo, -hi)
    T = _placement()
    for a, b in [(0.0, 0.0), (lo[0], hi[1]), (0.3 * hi[0], -0.7 * hi[1])]:
        x, n = surface_point_numeric(s, [a, b])
        local = T[:3, :3].T @ (x - T[:3, 3])  # in the box's frame
        nl = T[:3, :3].T @ n
        # on the face: |coordinate along the normal| = its half side; inside the other two
        i = int(np.argmax(np.abs(nl)))
        assert abs(nl[i]) == pytest.approx(1.0, abs=1e-15)
        sides = np.array([0.01, 0.015, 0.02])
        assert local[i] * np.sign(nl[i]) == pytest.approx(sides[i], abs=1e-15)
        assert all(abs(local[k]) < sides[k] for k in range(3) if k != i)
        # the outward normal is that of the face nearest the pad's direction
        assert n @ s.pad.direction == pytest.approx(
            np.max(np.abs(T[:3, :3].T @ s.pad.direction)), abs=1e-15
        )
    # the centre, and a move along the face's x and y
    x0, _ = surface_point_numeric(s, [0.0, 0.0])
    x1, _ = surface_point_numeric(s, [0.001, 0.002])
    np.testing.assert_allclose(x1 - x0, s.placement[:3, :2] @ [0.001, 0.002], atol=1e-16)


def test_box_face_numeric_agrees_with_casadi_and_starts_at_its_centre():
    s = _box_face([0.1, -1.0, 0.2])
    xi = ca.SX.sym("xi", 2)
    x, n = surface_point(s, xi)
    f = ca.Function("f", [xi], [x, n, ca.jacobian(x, xi)])
    for v in ([0.0, 0.0], [0.004, -0.011]):
        xs, ns, J = (np.array(o) for o in f(v))
        xn, nn = surface_point_numeric(s, v)
        np.testing.assert_allclose(xs.ravel(), xn, atol=1e-16)
        np.testing.assert_allclose(ns.ravel(), nn, atol=1e-16)
        np.testing.assert_allclose(J, s.placement[:3, :2], atol=1e-16)  # a, b [m] along x, y
    np.testing.assert_array_equal(pad_start(s), [0.0, 0.0])
    assert facing_angle(s, np.array([1.0, 2.0, 3.0])) == 0.0


@pytest.mark.parametrize("kind", ["cylinder", "sphere", "capsule", "box_face"])
def test_numeric_point_is_the_dm_arithmetic_for_each_shape(kind):
    """surface_point_numeric's cached function gives surface_point's DM numbers bit for
    bit, and a surface of another size or placement gets its own function."""
    if kind == "box_face":
        s, other = _box_face([0.1, -1.0, 0.2]), _box_face([1.0, 0.0, 0.0])
    else:
        s, other = _surface(kind, placement=_placement()), _surface(kind, radius=0.02, half=0.03)
    rng = np.random.default_rng(3)
    for xi in rng.uniform(-0.05, 0.05, (20, 2)):
        for surf in (s, other):
            x, n = surface_point(surf, ca.DM(xi))
            xn, nn = surface_point_numeric(surf, xi)
            np.testing.assert_array_equal(xn, np.array(x).ravel())
            np.testing.assert_array_equal(nn, np.array(n).ravel())
    assert not np.allclose(surface_point_numeric(s, [0.01, 0.0])[0],
                           surface_point_numeric(other, [0.01, 0.0])[0])  # fmt: skip


PAD_CASES = [
    ("cylinder", [0.0, -1.0, 0.3], 60.0),
    ("cylinder", [1.0, 0.0, 0.0], 5.0),
    ("capsule", [0.3, 0.2, 0.0], 10.0),
    ("capsule", [0.1, 0.0, 1.0], 10.0),  # along the axis: the cap's point
    ("capsule", [0.0, 0.0, -1.0], 1.0),  # the tip
    ("sphere", [0.3, -0.4, 0.8], 2.0),
    ("box_face", [0.2, 0.1, -1.0], 30.0),
]


@pytest.mark.parametrize("kind, direction, degrees", PAD_CASES)
def test_pad_start_lies_in_the_pad(kind, direction, degrees):
    T = _placement()
    d = T[:3, :3] @ np.array(direction)
    if kind == "box_face":
        s = _box_face(d, degrees)
    else:
        half = 0.0 if kind == "sphere" else 0.02
        s = _surface(kind, placement=T, pad=_pad(d, degrees), half=half)
    xi = pad_start(s)
    lo, hi = surface_bounds(s)
    assert np.all(lo <= xi) and np.all(xi <= hi)
    c = float(pad_cosine(s, ca.DM(xi)))
    assert c >= math.cos(s.pad.half_angle) - 1e-12
    _, n = surface_point_numeric(s, xi)
    assert c == pytest.approx(n @ s.pad.direction, abs=1e-15)
    if kind in ("sphere", "capsule") or abs(direction[2]) < 1e-12:
        assert c == pytest.approx(1.0, abs=1e-12)  # the point whose normal is the direction


def test_pad_cosine_is_a_casadi_expression_and_needs_a_pad():
    s = _surface("cylinder", pad=_pad([0, 1, 0], 45))
    xi = ca.MX.sym("xi", 2)
    c = pad_cosine(s, xi)
    assert isinstance(c, ca.MX) and c.shape == (1, 1)
    f = ca.Function("c", [xi], [c])
    assert float(f([math.pi / 2, 0.0])) == pytest.approx(1.0)
    assert float(f([0.0, 0.0])) == pytest.approx(0.0, abs=1e-16)
    with pytest.raises(ValueError, match="has no pad"):
        pad_cosine(_surface("cylinder"), xi)
    with pytest.raises(ValueError, match="has no pad"):
        pad_start(_surface("cylinder"))


def test_the_hand_pads_start_on_the_palmar_side():
    h = Hand("hand")
    for role, s in h.contact_surfaces.items():
        xi = pad_start(s)
        _, n = surface_point_numeric(s, xi)
        np.testing.assert_allclose(n, [0, 0, -1], atol=1e-15, err_msg=role)
    palm = h.surface("palm")
    assert palm.kind == "box_face"
    x, n = surface_point_numeric(palm, [0.0, 0.0])
    np.testing.assert_allclose(x, [-0.0005, 0.046, -0.015], atol=1e-15)
