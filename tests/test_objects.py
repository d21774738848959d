"""Objects: closest-point residuals (Eq. 4), centre directions (Eq. 5), coal shapes, bad input."""

import casadi as ca
import coal
import numpy as np
import pytest

from pingrasp.exceptions import ScenarioError
from pingrasp.model.objects import (
    Box,
    Capsule,
    Cylinder,
    ObjectSpec,
    Sphere,
    make_object,
    rotation_from_rpy,
)

RNG = np.random.default_rng(7)


def _residual(obj, x):
    return np.array(obj.residual(ca.DM(x), ca.DM(obj.params()))).ravel()


def _coal_point_distance(obj, x):
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    tiny = coal.Sphere(1e-9)
    d = coal.distance(
        obj.coal_shape(),
        coal.Transform3s(obj.rotation, obj.position),
        tiny,
        coal.Transform3s(np.eye(3), np.asarray(x, float)),
        req,
        coal.DistanceResult(),
    )
    return d + 1e-9


def test_sphere_residual_points_to_the_surface():
    s = Sphere(position=[0.1, -0.2, 0.3], radius=0.04)
    for _ in range(50):
        x = s.position + RNG.normal(size=3) * 0.05
        g = _residual(s, x)
        assert np.linalg.norm(x + g - s.position) == pytest.approx(0.04, abs=1e-15)
        assert abs(np.linalg.norm(g) - abs(np.linalg.norm(x - s.position) - 0.04)) < 1e-15


@pytest.mark.parametrize("rpy", [(0, 0, 0), (0.3, -1.1, 2.0)])
def test_cylinder_residual_is_the_closest_surface_point(rpy):
    c = Cylinder(
        position=[0.01, 0.02, -0.03], rotation=rotation_from_rpy(rpy), radius=0.02, length=0.1
    )
    for _ in range(300):
        x = c.position + RNG.uniform(-1, 1, size=3) * np.array([0.05, 0.05, 0.09])
        g = _residual(c, x)
        d = x - c.position
        a = d @ c.rotation[:, 2]
        rho = np.linalg.norm(d - a * c.rotation[:, 2])
        if c.contains(x):
            # inside: the nearer of the lateral surface and a cap (coal's EPA is not
            # exact for deep points inside curved shapes, so compare with the formula)
            assert np.linalg.norm(g) == pytest.approx(min(0.02 - rho, 0.05 - abs(a)), abs=1e-15)
            assert c.signed_distance(x) < 0
        else:
            assert abs(np.linalg.norm(g) - _coal_point_distance(c, x)) < 1e-7
            assert c.signed_distance(x) == pytest.approx(_coal_point_distance(c, x), abs=1e-7)
        # x + g is on the surface
        y = x + g - c.position
        ay = y @ c.rotation[:, 2]
        ry = np.linalg.norm(y - ay * c.rotation[:, 2])
        assert min(abs(ry - 0.02), abs(abs(ay) - 0.05)) < 1e-15
        assert ry <= 0.02 + 1e-15 and abs(ay) <= 0.05 + 1e-15


def test_cylinder_centre_direction_is_radial():
    c = Cylinder(rotation=rotation_from_rpy((0, np.pi / 2, 0)), radius=0.02, length=0.1)
    x = np.array([0.03, 0.01, -0.04])
    d = np.array(c.centre_direction(ca.DM(x), ca.DM(c.params()))).ravel()
    assert d @ c.rotation[:, 2] == pytest.approx(0, abs=1e-15)
    np.testing.assert_allclose(d, [0.0, 0.01, -0.04], atol=1e-15)


def test_coal_shapes_have_the_object_dimensions():
    c = Cylinder(radius=0.02, length=0.1)
    assert c.coal_shape().halfLength == pytest.approx(0.05)
    assert Sphere(radius=0.03).coal_shape().radius == pytest.approx(0.03)


def test_params_round_trip():
    c = Cylinder(
        position=[1, 2, 3], rotation=rotation_from_rpy((0.1, 0.2, 0.3)), radius=0.02, length=0.1
    )
    p, R, dims = Cylinder.unpack(ca.DM(c.params()))
    np.testing.assert_allclose(np.array(R), c.rotation, atol=0)
    np.testing.assert_allclose(np.array(p).ravel(), c.position)
    np.testing.assert_allclose(np.array(dims).ravel(), [0.02, 0.1])


@pytest.mark.parametrize(
    "spec, message",
    [
        ({"type": "sphere", "radius": 0.0}, "radius must be a positive"),
        ({"type": "sphere", "radius": -0.01}, "radius must be a positive"),
        ({"type": "cylinder", "radius": 0.02, "length": float("nan")}, "length must be a positive"),
        ({"type": "sphere", "position": [0, float("nan"), 0]}, "position must be finite"),
        ({"type": "sphere", "position": [0, 0]}, "position must be 3 numbers"),
        ({"type": "torus"}, "type must be one of"),
        ({"type": "sphere", "height": 1.0}, "unknown key"),
        ({"type": "sphere", "radius": "big"}, "radius must be a number"),
    ],
)
def test_bad_objects_are_clear_errors(spec, message):
    with pytest.raises(ScenarioError, match=message):
        make_object(spec)


def test_rotation_must_be_a_rotation():
    with pytest.raises(ScenarioError, match="not a rotation"):
        Sphere(rotation=np.diag([1.0, 1.0, -1.0]))


@pytest.mark.parametrize(
    "obj",
    [
        Box(
            position=[0.01, 0.0, 0.02],
            rotation=rotation_from_rpy((0.4, 0.1, -0.7)),
            size_x=0.04,
            size_y=0.06,
            size_z=0.02,
        ),
        Capsule(
            position=[0.0, 0.01, 0.0],
            rotation=rotation_from_rpy((0.2, 1.1, 0.3)),
            radius=0.015,
            length=0.06,
        ),
    ],
    ids=["box", "capsule"],
)
def test_box_and_capsule_residuals_match_coal(obj):
    for _ in range(300):
        x = obj.position + RNG.uniform(-0.06, 0.06, size=3)
        g = _residual(obj, x)
        if not obj.contains(x):
            assert abs(np.linalg.norm(g) - _coal_point_distance(obj, x)) < 1e-7
        else:
            assert obj.signed_distance(x) < 0
        # x + g is on the surface: coal says it is at distance ~0
        assert abs(_coal_point_distance(obj, x + g)) < 1e-7


def test_box_centre_direction_is_the_face_normal_on_a_face():
    b = Box(size_x=0.06, size_y=0.04, size_z=0.02)
    x = np.array([0.005, 0.02, 0.003])  # on the +y face, away from its edges
    d = np.array(b.centre_direction(ca.DM(x), ca.DM(b.params()))).ravel()
    np.testing.assert_allclose(d / np.linalg.norm(d), [0, 1, 0], atol=1e-15)


def test_capsule_centre_direction_is_from_its_segment():
    c = Capsule(radius=0.01, length=0.04)
    x = np.array([0.0, 0.01, 0.03])  # beyond the segment's end (z = 0.02)
    d = np.array(c.centre_direction(ca.DM(x), ca.DM(c.params()))).ravel()
    np.testing.assert_allclose(d, [0.0, 0.01, 0.01], atol=1e-15)


def test_make_object_builds_boxes_and_capsules():
    assert make_object({"type": "box", "size_x": 0.1, "size_y": 0.05, "size_z": 0.02}).kind == "box"
    assert make_object(
        {"type": "capsule", "radius": 0.01, "length": 0.05}
    ).coal_shape().halfLength == pytest.approx(0.025)
    with pytest.raises(ScenarioError, match="size_y must be a positive"):
        make_object({"type": "box", "size_y": -1.0})


def test_object_spec_is_made_once_and_written_as_given():
    table = {"type": "cylinder", "radius": 2e-2, "length": 0.1, "rpy": (0, 1.5707963, 0)}
    spec = ObjectSpec.parse(table)
    assert isinstance(spec.shape, Cylinder) and spec.shape_type is Cylinder
    assert spec.shape.radius == 0.02 and spec.shape.rotation[0, 2] == pytest.approx(1.0)
    # the table as written: key order, rpy (not the rotation made from it), tuples as lists
    assert list(spec.to_dict()) == ["type", "radius", "length", "rpy"]
    assert spec.to_dict()["rpy"] == [0, 1.5707963, 0]
    table["radius"] = 1.0  # the caller's table is copied
    assert spec.to_dict()["radius"] == 2e-2 and ObjectSpec.parse(spec) is spec


def test_object_spec_of_a_shape():
    sphere = Sphere(position=[0.0, 0.01, 0.0], radius=0.04)
    spec = ObjectSpec.parse(sphere)
    assert spec.shape is not sphere and spec.shape.radius == 0.04
    again = ObjectSpec.parse(spec.to_dict())
    np.testing.assert_array_equal(again.shape.params(), sphere.params())


@pytest.mark.parametrize(
    "value, message",
    [
        ({"type": "cone"}, r"\[object\] type must be one of"),
        ({"type": "sphere", "radius": 0}, "radius must be a positive number of metres, got 0"),
        ("sphere", r"\[object\] must be a table"),
    ],
)
def test_bad_object_specs(value, message):
    with pytest.raises(ScenarioError, match=message):
        ObjectSpec.parse(value)
