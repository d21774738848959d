"""J2, paper Eq. (5) (pingrasp.nlp.blocks.tangency), on hand-made contacts with known values."""

import casadi as ca
import numpy as np
import pytest

from pingrasp.model.objects import Cylinder, Sphere, rotation_from_rpy
from pingrasp.nlp.blocks.tangency import tangential_contact


def _dm(v):
    return ca.DM(np.asarray(v, float))


def test_j2_is_zero_for_normals_pointing_at_the_centre_and_two_when_away():
    s = Sphere(position=[0.1, 0.2, 0.3], radius=0.03)
    P = _dm(s.params())
    d = np.array([0.3, -0.4, 0.5])
    x = s.position + 0.03 * d / np.linalg.norm(d)
    assert float(tangential_contact(Sphere, [_dm(x)], [_dm(-2.0 * d)], P)) == pytest.approx(
        0, abs=1e-15
    )
    assert float(tangential_contact(Sphere, [_dm(x)], [_dm(d)], P)) == pytest.approx(2, abs=1e-15)
    perp = np.cross(d, [1, 0, 0])
    assert float(tangential_contact(Sphere, [_dm(x)], [_dm(perp)], P)) == pytest.approx(
        1, abs=1e-15
    )


def test_j2_of_a_cylinder_uses_the_direction_from_its_axis():
    c = Cylinder(rotation=rotation_from_rpy((0, np.pi / 2, 0)), radius=0.02, length=0.1)
    P = _dm(c.params())
    x = _dm([0.04, 0.0, 0.02])  # 4 cm along the axis (world x), 2 cm above it
    # a normal pointing straight down at the axis: tangential, although not at the centre
    assert float(tangential_contact(Cylinder, [x], [_dm([0, 0, -1])], P)) == pytest.approx(
        0, abs=1e-15
    )
