"""The grasp analysis of a result (pingrasp.analysis.grasp): the sweep's and `analyse`'s."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pingrasp.analysis.grasp import (
    QUALITY,
    analyse_result,
    characteristic_length_name,
    object_normals,
    quality_columns,
)
from pingrasp.analysis.quality import analyse_grasp
from pingrasp.model.objects import make_object

SPHERE = {"type": "sphere", "radius": 0.03, "position": [0.01, -0.02, 0.1]}


@dataclasses.dataclass
class Contacts:
    """What the analysis reads of a GraspResult."""

    object: dict
    contact_points: np.ndarray | None
    contact_normals: np.ndarray | None
    quality: dict = dataclasses.field(default_factory=dict)


def tripod_on_sphere() -> Contacts:
    """Three contacts 120 degrees apart on the sphere's equator, finger normals inward."""
    c, r = np.array(SPHERE["position"]), SPHERE["radius"]
    ang = np.radians([90.0, 210.0, 330.0])
    out = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(3)])
    return Contacts(SPHERE, c + r * out, -out)


def test_object_normals_of_a_sphere_point_to_its_centre():
    res = tripod_on_sphere()
    n = object_normals(make_object(SPHERE), res.contact_points)
    assert n == pytest.approx(res.contact_normals, abs=1e-12)
    assert np.linalg.norm(n, axis=1) == pytest.approx(np.ones(3))


def test_analysis_is_quality_of_the_results_contacts():
    res = tripod_on_sphere()
    a = analyse_result(res)
    q = analyse_grasp(res.contact_points, res.contact_normals, np.array(SPHERE["position"]),
                      0.03, mu=0.5, m=8)  # fmt: skip
    assert a["force_closure"] == q.force_closure
    assert a["epsilon_l1"] == pytest.approx(q.epsilon_l1, abs=1e-12)
    assert a["epsilon_linf"] == pytest.approx(q.epsilon_linf, abs=1e-12)
    assert a["gws_volume_l1"] == pytest.approx(q.gws_volume_l1, rel=1e-9)
    assert (a["mu"], a["n_edges"], a["normals"]) == (0.5, 8, "finger")
    assert a["normal_angle_max_deg"] == pytest.approx(0.0, abs=1e-6)
    assert a["linf_computed"] and a["linf_skipped"] is None
    assert a["char_length_name"] == "the sphere's radius"
    same = analyse_result(res, normals="object")
    assert same["epsilon_l1"] == pytest.approx(a["epsilon_l1"], abs=1e-12)


def test_linf_is_skipped_when_not_asked():
    a = analyse_result(tripod_on_sphere(), compute_linf=False)
    assert not a["linf_computed"] and a["linf_skipped"] == "not asked"


def test_bad_settings_and_missing_contacts_raise():
    with pytest.raises(ValueError, match="normals"):
        analyse_result(tripod_on_sphere(), normals="outward")
    with pytest.raises(ValueError, match="no contact points"):
        analyse_result(Contacts(SPHERE, None, None))


def test_quality_columns_leave_the_result_as_it_was():
    res = tripod_on_sphere()
    columns, analysed = quality_columns(res)
    assert res.quality == {}, "the result given is not changed"
    assert analysed is not res and analysed.quality is columns["quality"]
    assert columns["quality"]["mu"] == QUALITY["mu"]
    for f in ("force_closure", "epsilon_l1", "epsilon_linf", "gws_volume_l1"):
        assert columns[f] == columns["quality"][f]
    empty = Contacts(SPHERE, None, None)
    columns, same = quality_columns(empty)
    assert same is empty and "no contact points" in columns["quality"]["error"]
    assert columns["force_closure"] is None


def test_characteristic_length_names():
    box = make_object({"type": "box", "size_x": 0.02, "size_y": 0.03, "size_z": 0.04})
    assert characteristic_length_name(box) == "half the box's diagonal"
