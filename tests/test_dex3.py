"""The Dex3-1 hand of the G1 URDF (example-robot-data) read as it comes (urdf/dex3.toml)."""

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pingrasp.model.diagnose import check_hand
from pingrasp.model.hand import Hand, installed_shares

REPO = Path(__file__).resolve().parents[1]
G1 = "example-robot-data/robots/g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf"


@pytest.fixture(scope="module")
def dex3():
    if not any((s / G1).is_file() for s in installed_shares()):
        pytest.skip("the G1 URDF is not in an installed share folder")
    return Hand("dex3")


def test_the_sub_tree_of_the_palm_is_the_seven_joint_hand(dex3):
    assert dex3.urdf_path.name == "g1_29dof_with_hand_rev_1_0.urdf"
    assert sorted(dex3.joint_names) == sorted(
        f"right_hand_{d}_joint"
        for d in ("thumb_0", "thumb_1", "thumb_2", "index_0", "index_1", "middle_0", "middle_1")
    )
    assert dex3.model.nv == 6 + 7 and dex3.link_names[0] == "right_hand_palm_link"


def test_the_pads_face_where_the_digits_flex(dex3):
    """Flexing a digit a little moves its distal link towards its pad: the pads are the
    flexion side turned 30 deg towards the tip (cos 30 deg = 0.866 of the motion)."""
    model, data = dex3.model, dex3.model.createData()
    for role, joint, step in (("index", "right_hand_index_1_joint", 1e-4),
                              ("thumb", "right_hand_thumb_2_joint", -1e-4)):  # fmt: skip
        s = dex3.surface(role)
        x = np.zeros(dex3.n_joints)
        pin.framesForwardKinematics(model, data, dex3.configuration(x))
        before = data.oMf[s.frame_id].copy()
        x[dex3.v_index(joint)] = step
        pin.framesForwardKinematics(model, data, dex3.configuration(x))
        tip = np.array([0.04, 0.0, 0.0] if role == "index" else [0.0, 0.04, 0.0])
        moved = before.actInv(data.oMf[s.frame_id].act(tip)) - tip  # in the link frame
        assert moved @ s.pad.direction == pytest.approx(0.866 * np.linalg.norm(moved), rel=1e-3)


def test_check_hand_is_clean_and_reports_the_fits(dex3):
    report = check_hand("dex3")
    assert report.problems == [] and report.notes == []
    assert report.synergies.own and report.synergies.from_default  # its derived basis
    assert report.synergies.n_rows == 7 and report.synergies.n_components == 7
    for s in report.contact_surfaces:
        assert s.kind == "sphere" and s.fit is not None
        assert s.fit.rms < 5e-4 and s.fit.max_error < 2e-3 and s.fit.cap_gap < 1e-3
        assert 0 < s.pad_half_angle <= math.radians(15) + 1e-12


def test_every_mesh_link_has_a_separating_plane(dex3):
    from pingrasp.nlp.blocks.planes import hand_primitives, skipped_shapes

    assert skipped_shapes(dex3) == []
    prims = hand_primitives(dex3)
    assert len(prims) == len(dex3.collision_model.geometryObjects) == 8
    assert all(len(p.points) <= 60 for p in prims)


@pytest.mark.parametrize("name", ["dex3_sphere", "dex3_cylinder"])
@pytest.mark.parametrize(("model", "nodes"), [("full", 1), ("full", 3), ("synergy", 3)])
def test_the_three_finger_grasps_converge_without_penetrating_the_true_meshes(
    dex3, name, nodes, model
):
    """Full model, and the hand's own derived basis (urdf/dex3.synergies.csv) at n_z = 5."""
    from pingrasp.study.solver import COAL_GAP_TOL, solve

    more = {"model": "synergy", "n_z": 5} if model == "synergy" else {}
    r = solve(REPO / "scenarios" / f"{name}.toml", nodes=nodes, **more)
    assert r.model == model and (model == "full" or r.n_z == 5)
    assert r.converged, (r.status, r.J1, r.info["coal_check"])
    assert r.J1 <= 1e-12 and abs(r.J2) <= 1e-10
    v = r.verification
    assert v["max_penetration"] <= 1e-4  # on the true meshes, every link
    assert r.info["coal_check"]["passed"] and r.info["unconstrained_links"] == []
    for link, gap in v["contact_gaps"].items():  # the true mesh under the fitted surface
        assert gap <= COAL_GAP_TOL + v["gap_allowance"][link]


@pytest.mark.parametrize("name", ["dex3_bottle", "dex3_jar"])
@pytest.mark.parametrize("model", ["full", "synergy"])
def test_a_mesh_object_is_grasped_by_both_models_on_the_true_meshes(dex3, name, model):
    """The bottle mesh (scenarios/dex3_bottle.toml) and the grooved jar (dex3_jar.toml),
    each from the start its plan search chose (docs/hands.md): the full model and the
    derived basis at n_z = 5 both converge from the same start, the hand's meshes and the
    object's true mesh both checked by the verdict."""
    from pingrasp.study.solver import solve

    more = {"model": "synergy", "n_z": 5} if model == "synergy" else {}
    r = solve(REPO / "scenarios" / f"{name}.toml", **more)
    assert r.model == model and (model == "full" or r.n_z == 5)
    assert r.J1 <= 1e-12 and abs(r.J2) <= 1e-10
    _check_mesh_grasp(r)


def _check_mesh_grasp(r) -> None:
    assert r.converged, (r.info.get("scenario"), r.status, r.J1, r.info["coal_check"])
    v = r.verification
    assert v["max_penetration"] <= 1e-4 and v["surface_tolerance_m"] > 0
    assert r.info["coal_check"]["passed"] and r.info["unconstrained_links"] == []
