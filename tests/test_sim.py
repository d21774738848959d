"""pingrasp.sim: the MuJoCo scene of a result and the hold test (issue 15, item 5)."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from pingrasp import solve
from pingrasp.cli.main import main
from pingrasp.result import GraspResult
from pingrasp.sim import SimulationError, build_model, check, simulate
from pingrasp.sim.check import DIRECTIONS, MAX_DISPLACEMENT, shifted_posture, squeeze_targets
from pingrasp.sim.forces import F_GRIP, internal_forces

OBJECTS = {
    "sphere": {"type": "sphere", "radius": 0.03},
    "cylinder": {"type": "cylinder", "radius": 0.02, "length": 0.1},
    "box": {"type": "box", "size_x": 0.05, "size_y": 0.04, "size_z": 0.06},
    "capsule": {"type": "capsule", "radius": 0.02, "length": 0.06},
}


# the grasps below are Santello's (the matrix named, whatever $PINGRASP_SYNERGIES says):
# with the hand's own derived basis they are other grasps


@pytest.fixture(scope="module")
def tripod(santello_csv):
    """A converged tripod grasp (3 contacts): it does not hold in the test (see below)."""
    return solve("tripod", n_z=5, non_penetration="final", synergy_file=str(santello_csv))


@pytest.fixture(scope="module")
def good(santello_csv):
    """Four digits on the sphere (thumb, index, middle, ring): in force closure, and held."""
    digits = ["thumb", "index", "middle", "ring"]
    return solve("tripod", n_z=15, non_penetration="final", contacts=digits,
                 synergy_file=str(santello_csv))  # fmt: skip


@pytest.fixture(scope="module")
def hold(santello_csv):
    """A hold grasp of the solver (pads, force closure): the tripod scenario as it is
    (synergies, n_z 15; tripod_synergy_15_hold of docs/simulation.md)."""
    return solve("tripod", grasp="hold", synergy_file=str(santello_csv))


@pytest.fixture(scope="module")
def good_report(good):
    return simulate(good)


def with_object(result, obj: dict) -> GraspResult:
    pose = {"position": result.object["position"], "rotation": result.object["rotation"]}
    return dataclasses.replace(result, object={**obj, **pose})


# -- the model ----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", sorted(OBJECTS))
def test_the_model_builds_for_every_object(tripod, kind):
    sm = build_model(with_object(tripod, OBJECTS[kind]))
    m = sm.model
    assert m.nu == sm.hand.n_joints  # one servo per hand joint
    assert m.nq == sm.hand.n_joints + 7  # hand hinges + the object's free joint
    assert m.body_subtreemass[sm.object_body] == pytest.approx(0.1)
    assert np.all(m.opt.gravity == 0)
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    geom = m.geom(sm.model.body_geomadr[sm.object_body])
    assert geom.friction[0] == pytest.approx(0.5) and geom.condim[0] == 3
    assert np.all(m.body_mass[1:] > 0)  # the massless cardan helpers got a mass


def test_joint_names_and_qpos_round_trip_q_final(tripod):
    sm = build_model(tripod)
    x = sm.hand.joint_coordinates(tripod.q_final)
    for name in sm.hand.joint_names:  # every URDF joint is a MuJoCo joint of that name
        address = sm.model.jnt_qposadr[sm.model.joint(name).id]
        assert address == sm.qpos_address[sm.hand.v_index(name)]
    assert np.array_equal(sm.joint_coordinates(sm.hand_qpos(x)), x)
    wrist = pin.XYZQUATToSE3(tripod.q_final[:7])
    q = sm.hand.configuration(sm.joint_coordinates(sm.hand_qpos(x)), wrist)
    assert np.allclose(q, tripod.q_final, atol=1e-15)


def test_every_link_is_where_pinocchio_puts_it(tripod):
    """The base fixed at q_final[:7] (quaternion x,y,z,w -> w,x,y,z), joints at q_final."""
    sm = build_model(tripod)
    data = mujoco.MjData(sm.model)
    data.qpos[:] = sm.hand_qpos(sm.hand.joint_coordinates(tripod.q_final))
    mujoco.mj_kinematics(sm.model, data)
    pd = sm.hand.model.createData()
    pin.framesForwardKinematics(sm.hand.model, pd, tripod.q_final)
    for body, link in sm.hand_bodies.items():
        oMf = pd.oMf[sm.hand.frame_id(link)]
        assert np.abs(data.xpos[body] - oMf.translation).max() < 1e-6, link
        assert np.abs(data.xmat[body].reshape(3, 3) - oMf.rotation).max() < 1e-6, link
    for link in tripod.contact_links:  # the fingertips, by name
        b = sm.model.body(link).id
        assert np.abs(data.xpos[b] - pd.oMf[sm.hand.frame_id(link)].translation).max() < 1e-6


def test_the_squeeze_moves_contact_points_into_the_object(tripod):
    """The Jacobian rule: opening moves the contact points out, squeezing in (by ~ depth)."""
    sm = build_model(tripod)
    model, wrist = sm.hand.model, pin.XYZQUATToSE3(tripod.q_final[:7])
    at_final = model.createData()
    pin.framesForwardKinematics(model, at_final, tripod.q_final)
    for depth in (-0.01, 0.002):
        q = sm.hand.configuration(shifted_posture(sm, tripod, depth), wrist)
        moved = model.createData()
        pin.framesForwardKinematics(model, moved, q)
        pts = []
        for p, link in zip(tripod.contact_points, tripod.contact_links, strict=True):
            fid = sm.hand.frame_id(link)  # the contact point, fixed to its link
            pts.append(moved.oMf[fid].act(at_final.oMf[fid].actInv(np.asarray(p))))
        dist = np.linalg.norm(np.asarray(pts) - sm.obj.position, axis=1) - sm.obj.radius
        assert np.all(np.sign(dist) == -np.sign(depth))
        assert np.allclose(np.abs(dist), abs(depth), rtol=0.5)


# -- the squeeze's internal forces ---------------------------------------------------------
def sphere_contacts(directions, radius=0.03):
    """Points on a sphere about the origin along ``directions``, finger normals inwards."""
    d = np.asarray(directions, dtype=float)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    return radius * d, -d


def test_the_internal_forces_balance_sit_in_their_cones_and_sum_to_the_grip():
    rng = np.random.default_rng(3)
    dirs = [[1, 0, 0.3], [-0.5, 0.8, -0.2], [-0.5, -0.8, 0.1], [0.1, 0.2, -1]]
    points, normals = sphere_contacts(dirs)
    normals = normals + 0.2 * rng.standard_normal(normals.shape)  # off the centre: J2 > 0
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    centre = np.array([0.001, -0.002, 0.0])
    lp = internal_forces(points, normals, centre)
    assert lp.rule == "forces" and lp.grip == F_GRIP == 10.0
    f = lp.forces
    assert np.abs(f.sum(axis=0)).max() < 1e-8  # no net force
    assert np.abs(np.cross(points - centre, f).sum(axis=0)).max() < 1e-9  # nor torque
    fn = np.sum(f * normals, axis=1)
    assert np.allclose(fn, lp.normal) and fn.sum() == pytest.approx(F_GRIP)
    ft = np.linalg.norm(f - fn[:, None] * normals, axis=1)
    assert np.all(ft <= 0.5 * fn + 1e-9)  # inside the cone of mu = 0.5 (its 8 edges)
    assert np.all(fn >= 0.05 * F_GRIP) and lp.min_normal >= 0.05 * F_GRIP


def test_an_antipodal_pinch_gets_equal_and_opposite_forces():
    points, normals = sphere_contacts([[1, 0, 0], [-1, 0, 0]])
    lp = internal_forces(points, normals, np.zeros(3), grip=4.0)
    assert lp.rule == "forces" and lp.mu_used < 1e-3  # along the normals: no friction used
    assert np.allclose(lp.forces, [[-2.0, 0, 0], [2.0, 0, 0]], atol=1e-3)


def test_a_one_sided_grasp_has_no_internal_force_and_falls_back_to_depth(tripod):
    """Every contact on the upper hemisphere, normals with a common -z component: the
    fingers can only push the object down; no internal force loads them all."""
    points, normals = sphere_contacts([[1, 0, 1], [-0.5, 0.8, 1], [-0.5, -0.8, 1]])
    assert internal_forces(points, normals, np.zeros(3)).rule == "depth"
    sm = build_model(tripod)
    one_sided = dataclasses.replace(tripod, contact_normals=np.tile([0.0, 0.0, -1.0], (3, 1)))
    tight, info = squeeze_targets(sm, one_sided)
    assert info["squeeze_rule"] == "depth_fallback" and info["commanded"] == []
    assert np.array_equal(tight, shifted_posture(sm, one_sided, check.SQUEEZE))


def test_the_force_targets_are_q_final_plus_the_compliance_times_the_torques(tripod):
    sm = build_model(tripod)
    tight, info = squeeze_targets(sm, tripod)
    lp = internal_forces(tripod.contact_points, tripod.contact_normals, sm.obj.position)
    J = check.contact_jacobian(sm, tripod.q_final, tripod.contact_points, tripod.contact_links)
    x = sm.hand.joint_coordinates(tripod.q_final)
    free = [i for i, n in enumerate(sm.joint_names) if n not in info["clamped"]]
    expected = x + J.T @ lp.forces.ravel() / 5.0
    assert np.allclose(tight[free], expected[free])
    assert np.all(tight >= sm.hand.lower) and np.all(tight <= sm.hand.upper)


# -- the protocol -------------------------------------------------------------------------
def test_a_good_grasp_holds(good_report):
    r = good_report
    assert r.success
    assert [d.direction for d in r.directions] == list(DIRECTIONS)
    assert all(d.max_displacement < MAX_DISPLACEMENT for d in r.directions)
    assert {c["body"] for c in r.contacts} >= {"thumb_distal", "index_distal"}
    assert all(c["normal_force"] > 0.1 for c in r.contacts)
    assert r.settle_displacement < 0.005
    assert r.initial_penetration == 0.0 and r.valid_start  # the pre-grasp does not touch


def test_a_hold_grasp_of_the_solver_holds_with_the_commanded_forces(hold):
    """The solver's tripod hold grasp (pads, force closure) holds in all six directions
    under the force squeeze; MuJoCo measures within 25 % of each commanded normal force."""
    r = simulate(hold)
    assert r.success and r.squeeze_rule == "forces"
    assert all(d.max_displacement < 0.005 for d in r.directions)
    by_body = {c["body"]: c for c in r.contacts}
    for c in r.squeeze["commanded"]:
        measured = by_body[c["link"]]
        assert measured["commanded_normal_force"] == c["normal_force"]
        assert measured["normal_force"] == pytest.approx(c["normal_force"], rel=0.25)
    depth = simulate(hold, squeeze="depth")  # the geometric squeeze, for comparison
    assert depth.squeeze_rule == "depth" and "commanded_force" not in depth.contacts[0]


def test_an_object_nowhere_near_the_hand_is_not_held(good):
    far = dict(good.object)
    far["position"] = (np.asarray(far["position"]) + [0.3, 0.0, 0.0]).tolist()
    r = simulate(dataclasses.replace(good, object=far), duration=0.5)
    assert not r.success
    assert r.contacts == [] and r.contact_links_touching == []
    assert not any(d.ok for d in r.directions)
    # pushed freely (away from the hand): 1 N on 0.1 kg for 0.5 s, s = a t^2 / 2 = 1.25 m
    assert r.directions[0].displacement == pytest.approx(1.25, rel=0.01)  # 1 ms Euler steps
    assert all(d.displacement > 0.5 for d in r.directions)


def test_a_hand_inside_the_object_is_no_valid_start(good):
    """A grown sphere overlaps the fingers at the pre-grasp: wedged, it may well not move,
    but the test does not count that as a hold."""
    big = dataclasses.replace(good, object={**good.object, "radius": 0.045})
    r = simulate(big, duration=0.2)
    assert r.initial_penetration > 0.003
    assert not r.valid_start and not r.success
    assert r.to_dict()["valid_start"] is False


def test_the_tripod_of_three_fingertips_slips_out(tripod):
    """Not in force closure under the squeeze: the object leaves in some direction."""
    r = simulate(tripod)
    assert not r.success
    assert any(d.contacts_at_end == 0 for d in r.directions)


def test_the_simulation_is_deterministic(good, good_report):
    again = simulate(good).to_dict()
    first = good_report.to_dict()
    first.pop("wall_time"), again.pop("wall_time")
    assert first == again


def test_restoring_the_squeezed_state_is_redoing_the_squeeze(good):
    """What simulate does per direction (restore the state saved after the squeeze) gives
    bit for bit what a fresh reset and squeeze give, even after another push ran."""
    sm = build_model(good)
    kind = mujoco.mjtState.mjSTATE_INTEGRATION

    def squeezed():
        data = mujoco.MjData(sm.model)
        check.squeeze(sm, good, data, check.Recorder(sm, 20))
        return data

    data = squeezed()
    state = np.empty(mujoco.mj_stateSize(sm.model, kind))
    mujoco.mj_getState(sm.model, data, state, kind)
    check.push(sm, data, "-z", 0.3, sm.object_pose, check.Recorder(sm, 20))
    mujoco.mj_setState(sm.model, data, state, kind)
    mujoco.mj_forward(sm.model, data)
    restored = check.push(sm, data, "+y", 0.3, sm.object_pose, check.Recorder(sm, 20))
    fresh_data = squeezed()
    mujoco.mj_forward(sm.model, fresh_data)
    fresh = check.push(sm, fresh_data, "+y", 0.3, sm.object_pose, check.Recorder(sm, 20))
    assert restored == fresh and np.array_equal(data.qpos, fresh_data.qpos)


def test_a_held_object_does_not_creep(hold):
    """MuJoCo's friction is a soft constraint: an object held well inside its friction
    cones creeps under a steady push, at a rate that impratio (sim.model.IMPRATIO) sets.
    With the protocol's 100 the hold grasp moves less than 0.1 mm in the second second
    of every push (0.02-0.05 mm measured; at impratio 10 0.13-0.50 mm, a creep that lost
    three grasps of the hold sweep after 1-2 s of a push with every contact loaded)."""
    sm = build_model(hold)
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    data = mujoco.MjData(sm.model)
    check.squeeze(sm, hold, data, check.Recorder(sm, 10**6))
    state = np.empty(mujoco.mj_stateSize(sm.model, kind))
    mujoco.mj_getState(sm.model, data, state, kind)
    drift = {}
    for direction in DIRECTIONS:
        mujoco.mj_setState(sm.model, data, state, kind)
        mujoco.mj_forward(sm.model, data)
        check.push(sm, data, direction, 1.0, sm.object_pose, check.Recorder(sm, 10**6))
        second = check.push(sm, data, direction, 1.0, sm.object_pose, check.Recorder(sm, 10**6))
        drift[direction] = second.max_displacement
    assert max(drift.values()) < 1e-4, drift


def test_the_report_is_json_with_a_trajectory(good_report):
    d = json.loads(json.dumps(good_report.to_dict()))
    traj = d["trajectory"]
    assert traj["rate_hz"] == 50 and len(traj["joint_names"]) == 20
    assert [p["name"] for p in traj["phases"]] == ["squeeze", *DIRECTIONS]
    push = traj["phases"][1]
    assert len(push["t"]) == len(push["object"]) == len(push["hand"]) >= 100
    assert len(push["object"][0]) == 7 and len(push["hand"][0]) == 20
    assert d["settings"]["timestep_s"] == 0.001 and d["wall_time"] > 0


# -- the result and the command line --------------------------------------------------------
def test_simulate_out_writes_the_result_with_its_simulation(tmp_path, good, capsys):
    good.save(tmp_path / "g")
    code = main(["simulate", str(tmp_path / "g.json"), "--out", str(tmp_path / "s.json")])
    out = capsys.readouterr().out
    assert code == 0 and "SUCCESS" in out and "+x" in out and "-z" in out
    back = GraspResult.load(tmp_path / "s")
    assert back.simulation["success"] is True and len(back.simulation["directions"]) == 6
    assert back.summary()["simulation_success"] is True
    assert np.array_equal(back.q_final, good.q_final)


def test_a_result_that_does_not_hold_exits_1(tmp_path, tripod, capsys):
    tripod.save(tmp_path / "t")
    assert main(["simulate", str(tmp_path / "t"), "--json", "--duration", "0.5"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["success"] is False and "trajectory" not in report


def test_an_old_result_without_simulation_loads(tmp_path, tripod):
    jpath, _ = tripod.save(tmp_path / "old")
    data = json.loads(jpath.read_text())
    data.pop("simulation")
    jpath.write_text(json.dumps(data))
    old = GraspResult.load(jpath)
    assert old.simulation == {} and "simulation_success" not in old.summary()


def bad_results(tmp_path, tripod):
    (tmp_path / "list.json").write_text("[]")
    (tmp_path / "list.npz").write_bytes(b"")
    cases = {
        "missing": (str(tmp_path / "nothing.json"), "result file not found"),
        "not a result": (str(tmp_path / "list.json"), "not a pingrasp result"),
    }
    broken = {
        "no contacts": (dict(contact_links=[], contacts=[]), "no contacts"),
        "unknown object": (dict(object={"type": "torus", "radius": 0.03}), "torus"),
        "no URDF": (dict(urdf=str(tmp_path / "gone.urdf")), "gone.urdf"),
    }
    for name, (change, words) in broken.items():
        stem = tmp_path / name.replace(" ", "_")
        dataclasses.replace(tripod, **change).save(stem)
        cases[name] = (str(stem) + ".json", words)
    return cases


def test_bad_input_exits_2_with_one_line(tmp_path, tripod, capsys):
    for name, (path, words) in bad_results(tmp_path, tripod).items():
        assert main(["simulate", path]) == 2, name
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("pingrasp: error:"), (name, err)
        assert words in err[0], (name, err)


def test_simulation_errors_name_the_problem(tripod):
    with pytest.raises(SimulationError, match="no contacts"):
        build_model(dataclasses.replace(tripod, contact_links=[]))
    with pytest.raises(ValueError, match="duration"):
        simulate(tripod, duration=0.0)
    assert main(["simulate", "x.json", "--duration", "-1"]) == 2
    assert main(["simulate", "--help"]) == 0


def test_the_pre_grasp_opens_less_where_the_full_opening_enters_the_object():
    """The capsule held with the full model: the linearised 10 mm opening swings a link
    2.7 mm into the capsule (measured on the committed hold sweep's grasp; the box's of
    2026-12-15 did so by 1.9 mm, its grasp of the 10 N budget keeps out); the pre-grasp
    takes the first smaller opening that keeps out of it (a valid start)."""
    import mujoco

    from pingrasp import solve
    from pingrasp.sim.check import MAX_START_PENETRATION, OPEN, pre_grasp, shifted_posture, touching
    from pingrasp.sim.model import build_model

    r = solve("capsule", grasp="hold", model="full")
    assert r.converged
    sm = build_model(r)
    data = mujoco.MjData(sm.model)
    full = shifted_posture(sm, r, -OPEN)
    data.qpos[:] = sm.hand_qpos(full)
    mujoco.mj_forward(sm.model, data)
    assert max(c["penetration"] for c in touching(sm, data)) > MAX_START_PENETRATION
    pre, pen = pre_grasp(sm, r, data)
    assert pen <= MAX_START_PENETRATION
    assert not np.allclose(pre, full)
