"""J1, paper Eq. (4) (pingrasp.nlp.blocks.closure), on hand-made points with known values."""

import casadi as ca
import numpy as np
import pytest

from pingrasp.model.objects import Sphere
from pingrasp.nlp.blocks.closure import contact_closure


def _dm(v):
    return ca.DM(np.asarray(v, float))


def test_j1_is_the_sum_of_squared_gaps():
    s = Sphere(radius=0.03)
    pts = [_dm([0.04, 0, 0]), _dm([0, -0.025, 0]), _dm([0, 0, 0.03])]
    J1 = float(contact_closure(Sphere, pts, _dm(s.params())))
    assert J1 == pytest.approx(0.01**2 + 0.005**2, rel=1e-14)
