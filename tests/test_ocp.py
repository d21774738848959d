"""pingrasp.nlp.ocp end to end: the reach as optimal control on the real hand (small N)."""

from __future__ import annotations

import types

import numpy as np
import pinocchio as pin
import pytest

from pingrasp.exceptions import ScenarioError
from pingrasp.nlp.ocp import ReachOCP, torque_limits
from pingrasp.nlp.options import DynamicsOptions
from pingrasp.result import GraspResult
from pingrasp.study.scenario import Scenario
from pingrasp.study.solver import COAL_PENETRATION_TOL, Solver

NODES = 5


def _check_dynamics(result, hand, S=None):
    """The result's torques are the inverse dynamics of its states (pin.rnea, independent
    of the CasADi expressions), projected on the synergies for the synergy model."""
    m, d = hand.model, hand.model.createData()
    t, v = result.times, result.velocities
    dt = t[1] - t[0]
    worst = 0.0
    for n in range(1, result.nodes + 1):
        q = result.trajectory[n]
        a = (v[n] - v[n - 1]) / dt
        tau = pin.rnea(m, d, q, v[n], a)[6:] - result.torques[n - 1]
        res = tau if S is None else S.T @ tau
        worst = max(worst, np.abs(res).max())
    return worst


@pytest.fixture(scope="module")
def full_reach():
    sc = Scenario.load("tripod").replace(
        model="full", nodes=NODES, non_penetration="final", dynamics=True
    )
    solver = Solver()
    return solver, sc, solver.solve(sc)


def test_full_reach_converges_to_a_grasp_at_rest(full_reach):
    solver, sc, r = full_reach
    assert r.converged, (r.status, r.J1, r.J2, r.constraint_violation, r.info["coal_check"])
    assert r.J1 <= 1e-12 and abs(r.J2) <= 1e-10
    assert r.verification["max_penetration"] <= COAL_PENETRATION_TOL <= 1e-4
    assert r.objective == "effort" and r.info["start"] == "kinematic"
    assert r.times.shape == (NODES + 1,) and r.times[-1] == pytest.approx(sc.duration)
    assert r.velocities.shape == (NODES + 1, solver.hand(sc).model.nv)
    assert np.all(r.velocities[0] == 0) and np.abs(r.velocities[-1]).max() <= 1e-12
    assert r.torques.shape == (NODES, solver.hand(sc).n_joints)
    # the hand moved: the fingers close on the object
    assert np.abs(r.trajectory[-1][7:] - r.trajectory[0][7:]).max() > 0.1


def test_full_reach_obeys_the_dynamics_and_limits(full_reach):
    solver, sc, r = full_reach
    hand = solver.hand(sc)
    assert _check_dynamics(r, hand) <= 1e-8
    # the chain: q_n = q_(n-1) (+) dt v_n
    dt = r.times[1]
    for n in range(1, NODES + 1):
        q = pin.integrate(hand.model, r.trajectory[n - 1], dt * r.velocities[n])
        np.testing.assert_allclose(q, r.trajectory[n], atol=1e-9)
    assert np.abs(r.torques).max() <= 10.0 + 1e-9  # the URDF's effort limits
    lo, hi = hand.model.lowerPositionLimit[7:], hand.model.upperPositionLimit[7:]
    assert np.all(r.trajectory[:, 7:] >= lo - 1e-9) and np.all(r.trajectory[:, 7:] <= hi + 1e-9)


def test_result_round_trip(full_reach, tmp_path):
    _, _, r = full_reach
    r.save(tmp_path / "reach")
    back = GraspResult.load(tmp_path / "reach")
    for name in ("times", "velocities", "torques", "trajectory"):
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    assert back.info["dynamics"]["effort"] == r.info["dynamics"]["effort"]


def test_synergy_reach_obeys_the_projected_dynamics(santello_csv):
    sc = Scenario.load("tripod").replace(
        n_z=5, synergy_file=str(santello_csv), nodes=NODES, non_penetration="final",
        dynamics=True,
    )  # fmt: skip
    solver = Solver()
    r = solver.solve(sc)
    assert r.converged, (r.status, r.J1, r.J2, r.constraint_violation)
    S = solver.problem(sc).S[:, :5]
    assert _check_dynamics(r, solver.hand(sc), S) <= 1e-8
    # the joint torques are S tau_z, tau_z beyond n_z = 0: they lie in the span of S_5
    tau = r.torques.T
    proj = S @ np.linalg.lstsq(S, tau, rcond=None)[0]
    np.testing.assert_allclose(proj, tau, atol=1e-10)
    # the joints move in the synergy subspace from q_0
    dq = r.trajectory[-1][7:] - r.trajectory[0][7:]
    np.testing.assert_allclose(S @ np.linalg.lstsq(S, dq, rcond=None)[0], dq, atol=1e-9)


def test_cold_start_reaches_a_grasp_too():
    sc = Scenario.load("tripod").replace(model="full", nodes=3, non_penetration="off")
    solver = Solver()
    ocp = ReachOCP(solver.problem(sc), DynamicsOptions(start="cold"))
    q0 = sc.initial_configuration(solver.hand(sc))
    r = ocp.solve(sc.make_object(), q0)
    assert r.info["start"] == "cold" and r.info["stages"] == []
    assert r.converged, (r.status, r.J1, r.J2, r.constraint_violation)


@pytest.mark.parametrize("duration", [0.0, -0.5, float("nan"), "long"])
def test_a_bad_duration_is_refused(duration):
    with pytest.raises(ScenarioError, match="duration"):
        Scenario.load("tripod").replace(dynamics=True, duration=duration)


def test_dynamics_needs_two_nodes_and_no_hold():
    with pytest.raises(ScenarioError, match="nodes >= 2"):
        Scenario.load("tripod").replace(dynamics=True, nodes=1)
    with pytest.raises(ScenarioError, match="hold"):
        Scenario.load("tripod").replace(dynamics=True, grasp="hold")
    with pytest.raises(ScenarioError, match="true or false"):
        Scenario.load("tripod").replace(dynamics="yes")
    with pytest.raises(ScenarioError, match="start"):
        DynamicsOptions(start="warm")
    with pytest.raises(ScenarioError, match="terminal"):
        DynamicsOptions(terminal="soft")
    with pytest.raises(ScenarioError, match="torque_scale"):
        DynamicsOptions(torque_scale=0.0)


def test_scenario_keys_and_settings():
    sc = Scenario.from_dict(
        {
            "scenario": {"dynamics": True, "duration": 1.2, "contacts": ["thumb", "index"]},
            "object": {"type": "sphere", "radius": 0.03},
        }  # fmt: skip
    )
    assert sc.dynamics is True and sc.duration == 1.2
    assert sc.to_dict()["duration"] == 1.2
    # a kinematic scenario's settings (the sweep's hashes) do not change
    assert "dynamics" not in Scenario.load("tripod").to_dict()


def test_torque_limits_default_where_the_urdf_gives_none():
    from pingrasp.model.hand import load_hand

    model = load_hand("hand").model.copy()
    hand = types.SimpleNamespace(model=model)
    lim = np.array(model.effortLimit, dtype=float)
    lim[6] = np.finfo(float).max
    lim[7] = 0.0
    model.effortLimit = lim
    got = torque_limits(hand, 2.5)
    assert got[0] == 2.5 and got[1] == 2.5
    np.testing.assert_array_equal(got[2:], lim[8:])


def test_contact_rows_close_the_grasp_exactly():
    """terminal = "contacts": gap and facing rows, J1 and J2 at 0 to the rows' tolerance."""
    sc = Scenario.load("tripod").replace(model="full", nodes=3, non_penetration="off")
    solver = Solver()
    ocp = ReachOCP(solver.problem(sc), DynamicsOptions(terminal="contacts"))
    assert len(ocp.g_layout.select("gap")) == 3 and not ocp.g_layout.select("grasp_closed")
    r = ocp.solve(sc.make_object(), sc.initial_configuration(solver.hand(sc)))
    assert r.converged, (r.status, r.J1, r.J2, r.constraint_violation)
    assert r.J1 <= 1e-18 and abs(r.J2) <= 1e-12


def test_forward_dynamics_rows_reach_the_same_kind_of_grasp():
    """rows = "forward" (full model): the states still obey pin.rnea with the torques."""
    sc = Scenario.load("tripod").replace(model="full", nodes=3, non_penetration="off")
    solver = Solver()
    ocp = ReachOCP(solver.problem(sc), DynamicsOptions(rows="forward"))
    r = ocp.solve(sc.make_object(), sc.initial_configuration(solver.hand(sc)))
    assert r.converged, (r.status, r.J1, r.J2, r.constraint_violation)
    assert _check_dynamics(r, solver.hand(sc)) <= 1e-7


def test_forward_rows_are_refused_for_the_synergy_model(santello_csv):
    sc = Scenario.load("tripod").replace(n_z=5, synergy_file=str(santello_csv), nodes=2)
    with pytest.raises(ScenarioError, match="full model only"):
        ReachOCP(Solver().problem(sc), DynamicsOptions(rows="forward"))


def test_a_residual_off_the_synergies_is_refused(santello_csv):
    """The optimal control problem drives the joints by the synergies alone."""
    from dataclasses import replace

    sc = Scenario.load("tripod").replace(n_z=5, synergy_file=str(santello_csv), nodes=2)
    sc = sc.replace(bounds=replace(sc.bounds, residual=0.1))
    with pytest.raises(ScenarioError, match=r"not available with \[bounds\] residual > 0"):
        ReachOCP(Solver().problem(sc))


def _joint_path_deg(result) -> float:
    """How far the finger joints travel over the reach, summed over the joints [deg]."""
    return float(np.degrees(np.abs(np.diff(result.trajectory[:, 7:], axis=0)).sum()))


def test_a_joint_acceleration_cost_damps_the_finger_swings(full_reach):
    """joint_acceleration_scale: the joints' accelerations in the effort; the fingers then
    travel a fraction of the torque-only optimum's path (measured 1239 -> 290 deg, N = 5)."""
    solver, sc, plain = full_reach
    ocp = ReachOCP(solver.problem(sc), DynamicsOptions(joint_acceleration_scale=10.0))
    obj, q0 = sc.make_object(), sc.initial_configuration(solver.hand(sc))
    r = ocp.solve(obj, q0, non_penetration=sc.non_penetration)
    assert r.converged, (r.status, r.J1, r.J2, r.constraint_violation)
    assert _joint_path_deg(r) < 0.5 * _joint_path_deg(plain)
    assert _check_dynamics(r, solver.hand(sc)) <= 1e-7


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), "10", True])
def test_a_bad_joint_acceleration_scale_is_refused(scale):
    with pytest.raises(ScenarioError, match="joint_acceleration_scale"):
        DynamicsOptions(joint_acceleration_scale=scale)
