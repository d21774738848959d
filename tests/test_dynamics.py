"""pingrasp.model.dynamics: RNEA, CRBA, ABA against Pinocchio on both hands and a joint zoo."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from pingrasp.exceptions import MasslessLinkError
from pingrasp.model.dynamics import SymbolicDynamics
from pingrasp.model.hand import load_hand

TOL = 1e-10  # relative, as issue 18 asks
STATES = 100


def _limits(model):
    """Finite position limits for randomConfiguration (+-1 where the model has none)."""
    lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    bad = ~np.isfinite(lo) | ~np.isfinite(hi) | (np.abs(lo) > 1e10) | (np.abs(hi) > 1e10)
    lo[bad], hi[bad] = -1.0, 1.0
    return lo, hi


def _worst(model, states=STATES, seed=0):
    """Largest relative error of rnea, crba, aba, nle and the solve over random states."""
    dyn = SymbolicDynamics(model)
    f = {k: dyn.function(k) for k in ("rnea", "crba", "aba", "nle", "solve")}
    data, rng = model.createData(), np.random.default_rng(seed)
    pin.seed(seed)  # randomConfiguration draws from Pinocchio's own generator
    lo, hi = _limits(model)
    worst = dict.fromkeys(f, 0.0)

    def rel(a, b):
        return float(np.abs(np.asarray(a) - b).max() / max(np.abs(b).max(), 1e-300))

    for _ in range(states):
        q = pin.randomConfiguration(model, lo, hi)
        v, a, tau = (rng.normal(size=model.nv) for _ in range(3))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T  # pin fills the upper triangle
        ref = {"rnea": pin.rnea(model, data, q, v, a), "crba": M,
               "aba": pin.aba(model, data, q, v, tau),
               "nle": pin.nonLinearEffects(model, data, q, v)}  # fmt: skip
        ref["solve"] = ref["aba"]
        got = {"rnea": f["rnea"](q, v, a), "crba": f["crba"](q), "aba": f["aba"](q, v, tau),
               "nle": f["nle"](q, v), "solve": f["solve"](q, v, tau)}  # fmt: skip
        for k in f:
            out = np.array(got[k])
            worst[k] = max(worst[k], rel(out.reshape(ref[k].shape), ref[k]))
    return worst


@pytest.mark.parametrize("name", ["hand", "paradigmatic"])
def test_hands_match_pinocchio(name):
    worst = _worst(load_hand(name).model)
    assert max(worst.values()) <= TOL, worst


ZOO = """<robot name="dyn_zoo">
  <link name="base"><inertial><mass value="0.3"/><origin xyz="0.01 0 0.02"/>
    <inertia ixx="1e-3" iyy="2e-3" izz="1.5e-3" ixy="1e-4" ixz="0" iyz="-2e-4"/></inertial></link>
  <link name="helper"/>
  <link name="l1"><inertial><mass value="0.05"/><origin xyz="0 0.02 0" rpy="0.1 0.2 0"/>
    <inertia ixx="2e-5" iyy="1e-5" izz="3e-5" ixy="0" ixz="1e-6" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="0.02"/><origin xyz="0.01 0 0.01"/>
    <inertia ixx="4e-6" iyy="5e-6" izz="6e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><mass value="0.01"/><origin xyz="0 0 0.01"/>
    <inertia ixx="1e-6" iyy="2e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="helper_x" type="revolute">
    <parent link="base"/><child link="helper"/><origin xyz="0.02 0 0.05" rpy="0.2 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="tilted" type="revolute">
    <parent link="helper"/><child link="l1"/><origin xyz="0 0 0.01" rpy="0 0.3 0.1"/>
    <axis xyz="0.267261241912 0.534522483825 0.801783725737"/>
    <limit lower="-1.5" upper="2" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0.04 0" rpy="-0.4 0 0.7"/>
    <axis xyz="0 0.6 0.8"/><limit lower="-0.02" upper="0.03" effort="5" velocity="1"/></joint>
  <joint name="spin" type="continuous">
    <parent link="l2"/><child link="l3"/><origin xyz="0.01 0 0.02"/><axis xyz="0 0 1"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def zoo(tmp_path_factory):
    """Free-flyer, a massless helper link (cardan-like), tilted revolute, prismatic,
    continuous, and a spherical and a translation joint added to the model."""
    path = tmp_path_factory.mktemp("dyn") / "zoo.urdf"
    path.write_text(ZOO)
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    parent = model.getJointId("spin")
    Y = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.0, 0.01, 0.02]))
    body = pin.Inertia(0.01, np.array([0.005, 0.0, 0.01]), np.diag([2e-6, 3e-6, 1.5e-6]))
    j = model.addJoint(parent, pin.JointModelSpherical(), Y, "ball")
    model.appendBodyToJoint(j, body, pin.SE3.Identity())
    k = model.addJoint(j, pin.JointModelTranslation(), Y.inverse(), "shift")
    model.appendBodyToJoint(k, body, pin.SE3.Identity())
    return model


def test_zoo_joint_types_match_pinocchio(zoo):
    shorts = {zoo.names[i]: zoo.joints[i].shortname() for i in range(1, zoo.njoints)}
    assert shorts["slide"] == "JointModelPrismaticUnaligned"
    assert shorts["spin"] == "JointModelRUBZ"
    assert shorts["ball"] == "JointModelSpherical"
    worst = _worst(zoo, states=30, seed=1)
    assert max(worst.values()) <= TOL, worst


def test_gravity_from_the_model(zoo):
    """Zero gravity in the model: rnea at rest is 0; the model's own g is used."""
    dyn = SymbolicDynamics(zoo)
    q = pin.neutral(zoo)
    zero = np.zeros(zoo.nv)
    assert np.abs(np.array(dyn.gravity_torque(q))).max() > 1e-3
    other = zoo.copy()
    other.gravity = pin.Motion.Zero()
    assert np.abs(np.array(SymbolicDynamics(other).rnea(q, zero, zero))).max() == 0.0


def test_sx_mx_and_dm_agree(zoo):
    dyn = SymbolicDynamics(zoo)
    rng = np.random.default_rng(3)
    pin.seed(3)
    q = pin.randomConfiguration(zoo, *_limits(zoo))
    v, a = rng.normal(size=zoo.nv), rng.normal(size=zoo.nv)
    qm, vm, am = (ca.MX.sym(n, zoo.nq if n == "q" else zoo.nv) for n in "qva")
    f_mx = ca.Function("f", [qm, vm, am], [dyn.rnea(qm, vm, am)])
    dm = np.array(dyn.rnea(q, v, a)).ravel()
    np.testing.assert_allclose(np.array(f_mx(q, v, a)).ravel(), dm, rtol=0, atol=1e-13)
    np.testing.assert_allclose(dm, pin.rnea(zoo, zoo.createData(), q, v, a), atol=1e-12)


def test_a_massless_leaf_link_is_refused(tmp_path):
    text = ZOO.replace(
        '<link name="l3"><inertial><mass value="0.01"/><origin xyz="0 0 0.01"/>\n'
        '    <inertia ixx="1e-6" iyy="2e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>',
        '<link name="l3"/>',
    )
    assert text != ZOO
    path = tmp_path / "massless.urdf"
    path.write_text(text)
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    with pytest.raises(MasslessLinkError, match="'l3'.*'spin'"):
        SymbolicDynamics(model)


def test_unknown_function_name(zoo):
    with pytest.raises(KeyError, match="rnea"):
        SymbolicDynamics(zoo).function("mass")
