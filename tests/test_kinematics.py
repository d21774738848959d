"""SymbolicKinematics against Pinocchio: FK, integrate, derivatives at v = 0, Jacobians."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from pingrasp.exceptions import UnsupportedJointError
from pingrasp.model.hand import load_hand
from pingrasp.model.kinematics import SymbolicKinematics, check_supported

HANDS = ("hand", "paradigmatic")
N_CONFIGS = 100
FK_TOL = 1e-12  # placements and integrate [m, rad]
JAC_TOL = 1e-9  # point Jacobians [m/rad, m/m]


def random_configuration(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    """q within the limits, any wrist pose: free-flyer position in [-1, 1]^3 m, uniform rotation."""
    q = pin.neutral(model)
    for j in model.joints[1:]:
        iq, lo, hi = j.idx_q, model.lowerPositionLimit, model.upperPositionLimit
        if j.shortname() == "JointModelFreeFlyer":
            quat = rng.normal(size=4)
            q[iq : iq + 7] = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat)])
        elif j.nq == 2 and j.nv == 1:  # continuous: (cos, sin)
            a = rng.uniform(-np.pi, np.pi)
            q[iq : iq + 2] = [np.cos(a), np.sin(a)]
        else:
            q[iq : iq + j.nq] = rng.uniform(lo[iq : iq + j.nq], hi[iq : iq + j.nq])
    return q


def fk_errors(model: pin.Model, kin: SymbolicKinematics, q: np.ndarray) -> tuple[float, float]:
    """Largest |CasADi - Pinocchio| over every joint placement and every frame placement."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    joints = kin.function("joints")(q)
    frames = kin.function("frames")(q)
    ej = max(
        max(
            np.abs(np.array(joints[2 * (i - 1)]) - data.oMi[i].rotation).max(),
            np.abs(np.array(joints[2 * (i - 1) + 1]).ravel() - data.oMi[i].translation).max(),
        )
        for i in range(1, model.njoints)
    )
    ef = max(
        max(
            np.abs(np.array(frames[2 * k]) - data.oMf[k].rotation).max(),
            np.abs(np.array(frames[2 * k + 1]).ravel() - data.oMf[k].translation).max(),
        )
        for k in range(len(model.frames))
    )
    return ej, ef


def random_twists(model: pin.Model, rng: np.random.Generator) -> list[np.ndarray]:
    """v = 0, tiny, small and large increments, wrist rotations around the series switch."""
    vs = [np.zeros(model.nv)]
    for scale in (1e-12, 1e-6, 1e-2, 0.3, 1.0):
        vs += [scale * rng.normal(size=model.nv) for _ in range(3)]
    for v in vs:  # wrist rotations up to 3 rad (beyond pi, see test_integrate_beyond_pi)
        v[3:6] *= min(1.0, 3.0 / max(np.linalg.norm(v[3:6]), 1e-300))
    for angle in (1e-9, 1e-4, 0.1, 0.4999, 0.5, 0.5001, 1.0, 2.0, 2.5, 3.0):
        for _ in range(2):
            v = rng.normal(size=model.nv)
            w = rng.normal(size=3)
            v[3:6] = angle * w / np.linalg.norm(w)
            vs.append(v)
    return vs


def integrate_error(model: pin.Model, kin: SymbolicKinematics, q, v) -> float:
    ours = np.array(kin.function("integrate")(q, v)).ravel()
    return float(np.abs(ours - pin.integrate(model, q, v)).max())


@pytest.fixture(scope="module", params=HANDS)
def hand_kin(request):
    hand = load_hand(request.param)
    return hand, SymbolicKinematics(hand.model)


# -- the two hands ------------------------------------------------------------------------


def test_fk_matches_pinocchio(hand_kin):
    hand, kin = hand_kin
    rng = np.random.default_rng(10)
    worst = [0.0, 0.0]
    for _ in range(N_CONFIGS):
        worst = np.maximum(worst, fk_errors(hand.model, kin, random_configuration(hand.model, rng)))
    assert worst[0] <= FK_TOL and worst[1] <= FK_TOL, worst


def test_fk_at_neutral_and_identity_wrist(hand_kin):
    hand, kin = hand_kin
    ej, ef = fk_errors(hand.model, kin, pin.neutral(hand.model))
    assert ej <= FK_TOL and ef <= FK_TOL


def test_placements_accept_sx_mx_and_dm(hand_kin):
    hand, kin = hand_kin
    q = random_configuration(hand.model, np.random.default_rng(11))
    fid = hand.contact_surfaces["index"].frame_id
    _, p_num = kin.frame_placement(ca.DM(q), fid)
    for sym in (ca.SX.sym("q", hand.model.nq), ca.MX.sym("q", hand.model.nq)):
        _, p = kin.frame_placement(sym, fid)
        p_eval = ca.Function("p", [sym], [p])(q)
        np.testing.assert_allclose(np.array(p_eval), np.array(p_num), atol=1e-15)


def test_integrate_matches_pinocchio(hand_kin):
    hand, kin = hand_kin
    rng = np.random.default_rng(20)
    worst = 0.0
    for _ in range(5):
        q = random_configuration(hand.model, rng)
        for v in random_twists(hand.model, rng):
            worst = max(worst, integrate_error(hand.model, kin, q, v))
    assert worst <= FK_TOL, worst


def test_integrate_beyond_pi(hand_kin):
    """|omega| > pi: the same rotation, but the quaternion may have the other sign.

    Pinocchio picks the sign with q_next . q >= 0; q (x) exp(omega/2) has
    q_next . q = cos(|omega|/2) < 0 there.  Both are the same pose.
    """
    hand, kin = hand_kin
    rng = np.random.default_rng(25)
    q = random_configuration(hand.model, rng)
    v = rng.normal(size=hand.model.nv)
    v[3:6] = 3.5 * v[3:6] / np.linalg.norm(v[3:6])
    ours = np.array(kin.function("integrate")(q, v)).ravel()
    ref = pin.integrate(hand.model, q, v)
    np.testing.assert_allclose(ours[3:7], -ref[3:7], atol=FK_TOL)
    np.testing.assert_allclose(ours[:3], ref[:3], atol=FK_TOL)
    np.testing.assert_allclose(ours[7:], ref[7:], atol=FK_TOL)


def test_integrate_at_zero_is_identity(hand_kin):
    hand, kin = hand_kin
    q = random_configuration(hand.model, np.random.default_rng(21))
    out = np.array(kin.function("integrate")(q, np.zeros(hand.model.nv))).ravel()
    np.testing.assert_array_equal(out, q)


def test_integrate_derivatives_finite_at_zero(hand_kin):
    """Jacobian and Hessian at v = 0 exist (no NaN) and match differences of pin.integrate."""
    hand, kin = hand_kin
    model = hand.model
    rng = np.random.default_rng(22)
    q = random_configuration(model, rng)
    weights = rng.normal(size=model.nq)
    v = ca.SX.sym("v", model.nv)
    f = ca.dot(ca.DM(weights), kin.integrate(ca.DM(q), v))
    H, g = ca.hessian(f, v)
    jac_vec = ca.jacobian(kin.integrate(ca.DM(q), v), v)
    fn = ca.Function("d", [v], [g, H, jac_vec])
    g0, H0, J0 = (np.array(x) for x in fn(np.zeros(model.nv)))
    assert np.all(np.isfinite(g0)) and np.all(np.isfinite(H0)) and np.all(np.isfinite(J0))

    def f_pin(dv):
        return weights @ pin.integrate(model, q, dv)

    eye = np.eye(model.nv)
    h1 = 1e-6
    g_fd = np.array([(f_pin(h1 * e) - f_pin(-h1 * e)) / (2 * h1) for e in eye])
    np.testing.assert_allclose(g0.ravel(), g_fd, atol=1e-8)
    h2 = 1e-4
    H_fd = np.array(
        [
            [
                (
                    f_pin(h2 * (a + b))
                    - f_pin(h2 * (a - b))
                    - f_pin(h2 * (b - a))
                    + f_pin(-h2 * (a + b))
                )
                / (4 * h2 * h2)
                for b in eye
            ]
            for a in eye
        ]
    )
    np.testing.assert_allclose(H0, H_fd, atol=1e-6)
    # the wrist quaternion's second derivative at v = 0 is -q/4 on the diagonal (d^2/dw^2
    # of cos(|w|/2)): a non-zero Hessian proves the series branch is differentiated
    assert np.abs(H0[3:6, 3:6]).max() > 0


def test_integrate_derivatives_finite_near_switch(hand_kin):
    hand, kin = hand_kin
    model = hand.model
    q = random_configuration(model, np.random.default_rng(23))
    v = ca.SX.sym("v", model.nv)
    out = kin.integrate(ca.DM(q), v)
    H, _ = ca.hessian(ca.sumsqr(out), v)
    fn = ca.Function("h", [v], [H, ca.jacobian(out, v)])
    rng = np.random.default_rng(24)
    for angle in (0.0, 0.4999, 0.5, 0.5001):
        v0 = np.zeros(model.nv)
        w = rng.normal(size=3)
        v0[3:6] = angle * w / np.linalg.norm(w)
        for x in fn(v0):
            assert np.all(np.isfinite(np.array(x))), angle


def contact_points(surface) -> list[np.ndarray]:
    """Points on the cylinder's surface (radius r, along its local z), in the link frame."""
    r, h = surface.radius, surface.half_length
    pts = []
    for phi, z in [(0.0, 0.0), (0.7, 0.8 * h), (2.5, -h), (-1.9, h)]:
        local = np.array([r * np.cos(phi), r * np.sin(phi), z, 1.0])
        pts.append((surface.placement @ local)[:3])
    return pts


def test_point_jacobian_matches_pinocchio(hand_kin):
    hand, kin = hand_kin
    model = hand.model
    data = model.createData()
    rng = np.random.default_rng(30)
    qs = [random_configuration(model, rng) for _ in range(10)]
    worst_x = worst_j = 0.0
    for s in hand.contact_surfaces.values():
        for pt in contact_points(s):
            fn = kin.point_function(s.frame_id, pt)
            for q in qs:
                x, J = (np.array(a) for a in fn(q))
                pin.computeJointJacobians(model, data, q)
                pin.updateFramePlacements(model, data)
                J6 = pin.getFrameJacobian(model, data, s.frame_id, pin.LOCAL_WORLD_ALIGNED)
                oMf = data.oMf[s.frame_id]
                p = oMf.act(pt)
                J_ref = J6[:3] - pin.skew(p - oMf.translation) @ J6[3:]
                worst_x = max(worst_x, np.abs(x.ravel() - p).max())
                worst_j = max(worst_j, np.abs(J - J_ref).max())
                # the other route to the same Jacobian
                J6b = pin.computeFrameJacobian(model, data, q, s.frame_id, pin.LOCAL_WORLD_ALIGNED)
                np.testing.assert_allclose(J6b, J6, atol=1e-15)
    assert worst_x <= FK_TOL, worst_x
    assert worst_j <= JAC_TOL, worst_j


# -- other joint types --------------------------------------------------------------------

OTHER_JOINTS = """<robot name="joint_zoo">
  <link name="base"/>
  <link name="l1"/> <link name="l2"/> <link name="l3"/> <link name="l4"/>
  <link name="l5"/> <link name="l6"/> <link name="tool"/> <link name="side"/>
  <joint name="tilted_revolute" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.01 0.02 0.03" rpy="0.3 -0.2 0.1"/>
    <axis xyz="0.267261241912 0.534522483825 0.801783725737"/>
    <limit lower="-1.5" upper="2.0" effort="1" velocity="1"/>
  </joint>
  <joint name="continuous_z" type="continuous">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.05 0" rpy="0 0.4 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="prismatic_x" type="prismatic">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.05" upper="0.08" effort="1" velocity="1"/>
  </joint>
  <joint name="continuous_tilted" type="continuous">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.02 0 0" rpy="-0.5 0 0.9"/>
    <axis xyz="0.6 0 -0.8"/>
  </joint>
  <joint name="prismatic_tilted" type="prismatic">
    <parent link="l4"/><child link="l5"/>
    <origin xyz="0 0.03 0" rpy="0 0 0"/>
    <axis xyz="0 0.707106781187 0.707106781187"/>
    <limit lower="-0.02" upper="0.02" effort="1" velocity="1"/>
  </joint>
  <joint name="revolute_minus_y" type="revolute">
    <parent link="l5"/><child link="l6"/>
    <origin xyz="0 0 0.02" rpy="1.0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.5" upper="1.2" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_fixed" type="fixed">
    <parent link="l6"/><child link="tool"/>
    <origin xyz="0.01 0.02 0.015" rpy="0.2 0.3 -0.4"/>
  </joint>
  <joint name="side_revolute" type="revolute">
    <parent link="l1"/><child link="side"/>
    <origin xyz="-0.02 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


@pytest.fixture(scope="module")
def zoo(tmp_path_factory):
    path = tmp_path_factory.mktemp("zoo") / "zoo.urdf"
    path.write_text(OTHER_JOINTS)
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    return model, SymbolicKinematics(model)


def test_zoo_has_the_joint_types(zoo):
    model, kin = zoo
    kinds = {model.names[i]: kin.kinds[i][0] for i in range(1, model.njoints)}
    assert kinds == {
        "root_joint": "freeflyer",
        "tilted_revolute": "revolute",
        "continuous_z": "continuous",
        "prismatic_x": "prismatic",
        "continuous_tilted": "continuous",
        "prismatic_tilted": "prismatic",
        "revolute_minus_y": "revolute",
        "side_revolute": "revolute",
    }
    shorts = {model.names[i]: model.joints[i].shortname() for i in range(1, model.njoints)}
    assert shorts["tilted_revolute"] == "JointModelRevoluteUnaligned"
    assert shorts["continuous_z"] == "JointModelRUBZ"
    assert shorts["continuous_tilted"] == "JointModelRevoluteUnboundedUnaligned"
    assert shorts["prismatic_x"] == "JointModelPX"
    assert shorts["prismatic_tilted"] == "JointModelPrismaticUnaligned"
    assert model.getFrameId("tool") < len(model.frames)


def test_zoo_fk_matches_pinocchio(zoo):
    model, kin = zoo
    rng = np.random.default_rng(40)
    worst = [0.0, 0.0]
    for _ in range(N_CONFIGS):
        worst = np.maximum(worst, fk_errors(model, kin, random_configuration(model, rng)))
    assert worst[0] <= FK_TOL and worst[1] <= FK_TOL, worst


def test_zoo_integrate_matches_pinocchio(zoo):
    model, kin = zoo
    rng = np.random.default_rng(41)
    worst = 0.0
    for _ in range(5):
        q = random_configuration(model, rng)
        for v in random_twists(model, rng):
            worst = max(worst, integrate_error(model, kin, q, v))
    assert worst <= FK_TOL, worst


def test_zoo_tool_point_jacobian(zoo):
    model, kin = zoo
    data = model.createData()
    fid = model.getFrameId("tool")
    pt = np.array([0.003, -0.002, 0.01])
    fn = kin.point_function(fid, pt)
    rng = np.random.default_rng(42)
    for _ in range(10):
        q = random_configuration(model, rng)
        x, J = (np.array(a) for a in fn(q))
        J6 = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        o = data.oMf[fid].translation
        p = data.oMf[fid].act(pt)
        np.testing.assert_allclose(x.ravel(), p, atol=FK_TOL)
        np.testing.assert_allclose(J, J6[:3] - pin.skew(p - o) @ J6[3:], atol=JAC_TOL)


def test_unsupported_joint_type(tmp_path):
    path = tmp_path / "planar.urdf"
    path.write_text(
        '<robot name="p"><link name="a"/><link name="b"/>'
        '<joint name="glide" type="planar"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    with pytest.raises(UnsupportedJointError, match="joint 'glide' has unsupported type Planar"):
        check_supported(model)
    with pytest.raises(UnsupportedJointError, match="'glide'"):
        SymbolicKinematics(model)


def test_unknown_function_name(zoo):
    _, kin = zoo
    with pytest.raises(KeyError, match="unknown function 'fk'"):
        kin.function("fk")
