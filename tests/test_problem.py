"""End to end: the real solver on the real hand (paper Tables 1 and 2, a representative subset).

Thresholds are the acceptance criteria of the reproduction: J1 <= 1e-12 m^2
(and |J2| <= 1e-10 for J1 + J2), and coal's gap at every contact link <= 1e-6 m.
"""

import numpy as np
import pinocchio as pin
import pytest

from pingrasp.exceptions import ScenarioError
from pingrasp.objects import Cylinder, Sphere
from pingrasp.problem import J1_TOL, J2_TOL, GraspProblem
from pingrasp.scenario import Scenario

GRASPS = ["tripod", "prismatic"]
SUBSET = [(nz, "j1") for nz in (15, 5, 1)] + [(nz, "j1+j2") for nz in (15, 5)]


def _check_converged(r):
    assert r.J1 <= J1_TOL, f"{r.status}: J1 = {r.J1:.3e}"
    if r.objective == "j1+j2":
        assert abs(r.J2) <= J2_TOL, f"{r.status}: J2 = {r.J2:.3e}"
    assert r.converged
    assert r.constraint_violation < 1e-9
    assert r.verification["max_contact_gap"] <= 1e-6


@pytest.mark.parametrize("grasp", GRASPS)
@pytest.mark.parametrize("n_z, objective", SUBSET)
def test_synergy_grasp_converges(solver, with_santello, grasp, n_z, objective):
    r = solver.solve(Scenario.load(grasp).replace(n_z=n_z, objective=objective))
    assert r.model == "synergy" and r.n_z == n_z
    _check_converged(r)


@pytest.mark.parametrize("grasp", GRASPS)
def test_full_model_converges_with_coordination(solver, grasp):
    r = solver.solve(Scenario.load(grasp).replace(model="full", objective="j1+j2"))
    _check_converged(r)
    hand = solver.hand(Scenario.load(grasp))
    # the spec's coordination holds at every node (DIP = 2/3 PIP; MCP bands)
    for q in r.trajectory[1:]:
        x = hand.joint_coordinates(q)
        for c in hand.spec.ratios:
            assert x[hand.v_index(c.joint)] == pytest.approx(
                c.ratio * x[hand.v_index(c.reference)], abs=1e-9
            )
        for b in hand.spec.bands:
            assert abs(x[hand.v_index(b.a)] - x[hand.v_index(b.b)]) <= b.max_difference + 1e-9


def test_trajectory_is_the_Fd_chain_within_limits_and_steps(solver, with_santello):
    sc = Scenario.load("tripod").replace(n_z=5, objective="j1+j2")
    r = solver.solve(sc)
    prob = solver.problem(sc)
    hand = prob.hand
    N = sc.nodes
    assert r.trajectory.shape == (N + 1, hand.model.nq)
    for n in range(N):
        v = np.concatenate([r.wrist_increments[n], r.joint_increments[n]])
        # Eq. (3): q_{n+1} = F_d(S z_{n+1}, q_n), F_d = Pinocchio's integrate
        np.testing.assert_allclose(
            pin.integrate(hand.model, r.trajectory[n], v), r.trajectory[n + 1], atol=1e-9
        )
        np.testing.assert_allclose(
            r.joint_increments[n], prob.S[:, : r.n_z] @ r.synergy_amplitudes[n], atol=1e-14
        )
        x = hand.joint_coordinates(r.trajectory[n + 1])
        assert np.all(x >= hand.lower - 1e-9) and np.all(x <= hand.upper + 1e-9)
    B = sc.bounds
    assert np.abs(r.synergy_amplitudes).max() <= B.synergy / N + 1e-9
    assert np.abs(r.wrist_increments[:, :3]).max() <= B.translation / N + 1e-9
    assert np.abs(r.wrist_increments[:, 3:]).max() <= B.rotation / N + 1e-9
    # the motion is spread over the nodes: no single node carries the whole reach
    steps = np.linalg.norm(np.diff(r.trajectory[:, :3], axis=0), axis=1)
    assert steps.max() < 0.5 * steps.sum()


def test_contact_points_are_on_the_contact_links_and_the_object(solver, with_santello):
    sc = Scenario.load("tripod").replace(n_z=15, objective="j1+j2")
    r = solver.solve(sc)
    obj = sc.make_object()
    for x, n in zip(r.contact_points, r.contact_normals, strict=True):
        assert np.linalg.norm(x - obj.position) == pytest.approx(obj.radius, abs=1e-6)
        # J2 = 0: the outward finger normal points at the sphere centre
        assert n @ (obj.position - x) / np.linalg.norm(obj.position - x) == pytest.approx(
            1, abs=1e-9
        )


def test_one_nlp_serves_every_object_pose_and_size(solver):
    sc = Scenario.load("tripod").replace(model="full", objective="j1")
    prob = solver.problem(sc)
    r1 = prob.solve(Sphere(radius=0.03), sc.initial_configuration(prob.hand))
    r2 = prob.solve(
        Sphere(position=[0.005, -0.004, 0.003], radius=0.028), sc.initial_configuration(prob.hand)
    )
    assert solver.problem(sc) is prob
    assert r1.converged and r2.converged
    assert not np.allclose(r1.q_final, r2.q_final)


def test_object_out_of_reach_is_reported_not_faked(solver):
    sc = Scenario.load("tripod").replace(model="full", objective="j1")
    prob = solver.problem(sc)
    far = Sphere(position=[3.0, 0.0, 0.0], radius=0.03)
    r = prob.solve(far, sc.initial_configuration(prob.hand))
    assert not r.converged and r.J1 > 1.0


def test_bad_input_is_a_clear_error(solver, with_santello):
    sc = Scenario.load("tripod")
    hand = solver.hand(sc)
    syn = solver.synergies(sc, hand)
    with pytest.raises(ScenarioError, match=r"n_z must be in 1 \.\.\. 15"):
        GraspProblem(hand, Sphere, ["thumb"], synergies=syn, n_z=16)
    with pytest.raises(ScenarioError, match=r"n_z must be in 1 \.\.\. 15"):
        GraspProblem(hand, Sphere, ["thumb"], synergies=syn, n_z=0)
    with pytest.raises(ScenarioError, match="nodes"):
        GraspProblem(hand, Sphere, ["thumb"], nodes=0)
    with pytest.raises(Exception, match="no_such_link"):
        GraspProblem(hand, Sphere, ["no_such_link"])
    prob = solver.problem(sc.replace(model="full", objective="j1"))
    q0 = sc.initial_configuration(hand)
    with pytest.raises(ScenarioError, match="built for a sphere"):
        prob.solve(Cylinder(), q0)
    bad = q0.copy()
    bad[10] = np.nan
    with pytest.raises(ScenarioError, match="NaN"):
        prob.solve(Sphere(), bad)
    out = hand.configuration(np.clip(hand.upper + 0.5, None, 10))
    with pytest.raises(ScenarioError, match="violates the limits of joint"):
        prob.solve(Sphere(), out)
