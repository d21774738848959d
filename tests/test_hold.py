"""pingrasp.nlp.blocks.hold: pads, friction cones, the disturbance set and a hold solve."""

import math

import numpy as np
import pytest

from pingrasp.analysis.quality import analyse_grasp
from pingrasp.exceptions import ScenarioError
from pingrasp.nlp.blocks.hold import (
    DIRECTION_NAMES,
    DIRECTIONS,
    START_SQUEEZE,
    balancing_forces,
    cone_edges,
    contact_forces,
    pad_angles,
    pad_axis,
    starting_forces,
)
from pingrasp.nlp.options import HoldOptions


def _numeric_edges(normal, tangent, mu, m):
    import casadi as ca

    return np.array([np.array(e).ravel() for e in cone_edges(ca.DM(normal), ca.DM(tangent), mu, m)])


def _wrench_basis(points, normals, tangents, centre, L, mu, m):
    cols = []
    for p, n, t in zip(points, normals, tangents, strict=True):
        for e in _numeric_edges(n, t, mu, m):
            cols.append(np.r_[e, np.cross(p - centre, e) / L])
    return np.array(cols).T


def _tripod_on_a_sphere(r=0.03):
    """Three contacts 120 degrees apart on a sphere's equator, pushing at the centre."""
    angles = np.radians([90.0, 210.0, 330.0])
    points = np.array([[r * math.cos(a), r * math.sin(a), 0.0] for a in angles])
    normals = -points / r
    tangents = np.array([np.cross(n, [0.0, 0.0, 1.0]) for n in normals])
    return points, normals, tangents


def test_the_twelve_disturbances_are_plus_and_minus_each_wrench_axis():
    assert DIRECTIONS.shape == (12, 6) and len(DIRECTION_NAMES) == 12
    np.testing.assert_array_equal(np.abs(DIRECTIONS).sum(axis=1), np.ones(12))
    np.testing.assert_array_equal(DIRECTIONS.sum(axis=0), np.zeros(6))
    assert DIRECTION_NAMES[0] == "+fx" and DIRECTIONS[0, 0] == 1
    assert DIRECTION_NAMES[11] == "-tz" and DIRECTIONS[11, 5] == -1


@pytest.mark.parametrize("d", [[0, 0, -1], [1, 0, 0], [0.3, -0.4, 0.866]])
def test_pad_axis_is_a_unit_vector_perpendicular_to_the_pad(d):
    d = np.asarray(d, float) / np.linalg.norm(d)
    e = pad_axis(d)
    assert np.linalg.norm(e) == pytest.approx(1.0)
    assert abs(e @ d) < 1e-12


def test_cone_edges_have_unit_normal_component_and_the_cone_half_angle():
    n, t, mu, m = np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), 0.5, 8
    edges = _numeric_edges(n, t, mu, m)
    assert edges.shape == (m, 3)
    np.testing.assert_allclose(edges @ n, np.ones(m))
    tangential = np.linalg.norm(edges - np.outer(edges @ n, n), axis=1)
    np.testing.assert_allclose(tangential, mu)


def test_hold_options_are_checked_and_derive_the_margin_and_the_inset_cone():
    h = HoldOptions()
    assert h.weight == pytest.approx(1.0) and h.margin == pytest.approx(0.1)
    assert h.inset_mu == pytest.approx(0.5 * math.cos(math.pi / 8))
    for bad in (dict(mu=0), dict(mu=-0.1), dict(mass=0.0), dict(gravity=-1), dict(edges=2),
                dict(edges=8.0), dict(max_force=0.5), dict(mu=float("nan")),
                dict(acceptable_iter=-1), dict(acceptable_iter=1.5)):  # fmt: skip
        with pytest.raises(ScenarioError):
            HoldOptions(**bad)


def test_the_balancing_forces_of_a_tripod_on_a_sphere_balance_every_disturbance():
    o = HoldOptions()
    points, normals, tangents = _tripod_on_a_sphere()
    W = _wrench_basis(points, normals, tangents, np.zeros(3), 0.03, o.inset_mu, o.edges)
    lam = balancing_forces(W, o, floor=0.0)
    assert lam.shape == (12, 3 * o.edges) and np.all(lam >= 0)
    for j, w in enumerate(DIRECTIONS):
        np.testing.assert_allclose(W @ lam[j], -o.margin * w, atol=1e-12)
        assert lam[j].sum() <= 1.0  # within the normal-force budget


def test_the_starting_forces_are_inside_the_bounds_and_mix_the_squeeze_with_the_balance():
    o = HoldOptions()
    points, normals, tangents = _tripod_on_a_sphere()
    W = _wrench_basis(points, normals, tangents, np.zeros(3), 0.03, o.inset_mu, o.edges)
    lam0 = starting_forces(W, o)
    n = 3 * o.edges
    assert lam0.shape == (12, n)
    # every edge off its bound lambda >= 0 by the even squeeze, each disturbance's total
    # within the budget
    assert np.all(lam0 >= START_SQUEEZE / n - 1e-15)
    assert np.all(lam0.sum(axis=1) <= 1.0)
    balance = balancing_forces(W, o, floor=0.0)
    np.testing.assert_allclose(lam0, (1 - START_SQUEEZE) * balance + START_SQUEEZE / n)
    # an even squeeze is an internal force of these symmetric contacts: the start still
    # balances each disturbance to (1 - squeeze) of it
    for j, w in enumerate(DIRECTIONS):
        np.testing.assert_allclose(W @ lam0[j], -(1 - START_SQUEEZE) * o.margin * w, atol=1e-12)


def test_a_grasp_that_balances_the_twelve_disturbances_has_epsilon_above_the_bound():
    # the construction's promise, checked by the independent analysis (its own tangent
    # basis, the full friction coefficient): epsilon L1 >= margin / sqrt(6)
    o = HoldOptions()
    points, normals, _ = _tripod_on_a_sphere()
    q = analyse_grasp(points, normals, np.zeros(3), 0.03, mu=o.mu, m=o.edges, compute_linf=False)
    assert q.force_closure
    assert q.epsilon_l1 >= o.margin / math.sqrt(6)


def test_one_sided_contacts_cannot_balance_the_disturbances():
    o = HoldOptions()
    points, normals, tangents = _tripod_on_a_sphere()
    points[:, 2] = 0.02  # all three above the equator, pushing partly downwards
    normals = -points / np.linalg.norm(points, axis=1, keepdims=True)
    W = _wrench_basis(points, normals, tangents, np.zeros(3), 0.03, o.inset_mu, o.edges)
    lam = balancing_forces(W, o, floor=0.0)
    residual = max(np.linalg.norm(W @ lam[j] + o.margin * w) for j, w in enumerate(DIRECTIONS))
    assert residual > 1e-3  # the upward push (+fz's opposite) is beyond the contacts


def test_contact_forces_are_in_newtons_and_the_pad_angles_in_degrees():
    o = HoldOptions()
    edges = np.tile(np.array([[0.0], [0.0], [1.0]]), (1, 2 * o.edges))  # 2 contacts
    lam = np.full((12, 2 * o.edges), 0.01)
    f = contact_forces(lam, edges, o)
    assert np.array(f["forces_N"]).shape == (12, 2, 3)
    np.testing.assert_allclose(f["normal_N"], o.max_force * 0.01 * o.edges)
    assert f["directions"] == list(DIRECTION_NAMES) and f["weight_N"] == pytest.approx(1.0)

    class Pad:
        half_angle = math.radians(60)

    a = pad_angles([1.0, 0.5], [Pad(), Pad()])
    np.testing.assert_allclose(a["pad_angle_deg"], [0.0, 60.0], atol=1e-9)
    assert a["pad_half_angle_deg"] == pytest.approx([60.0, 60.0])


# -- a hold solve on the real hand ------------------------------------------------------------


@pytest.fixture(scope="module")
def held():
    """The tripod held with the full model (no synergy matrix needed), N = 10."""
    from pingrasp import solve

    return solve("tripod", grasp="hold", model="full")


def test_a_hold_grasp_converges_on_the_pads_in_force_closure_without_penetration(held):
    from pingrasp.study.solver import COAL_PENETRATION_TOL

    assert held.converged, held.status
    assert held.info["grasp"] == "hold" and held.info["non_penetration"] == "final"
    hold, check = held.info["hold"], held.info["hold_check"]
    # every contact normal within its pad (the spec's [pads]: fingertips 60 deg)
    for angle, half in zip(hold["pad_angle_deg"], hold["pad_half_angle_deg"], strict=True):
        assert angle <= half + 1e-6
    # force closure by construction, confirmed by the independent analysis
    assert check["passed"] and check["force_closure"]
    assert check["epsilon_l1"] >= HoldOptions().margin / math.sqrt(6) >= 0.02
    assert held.verification["max_penetration"] <= COAL_PENETRATION_TOL
    # the forces resist every disturbance within the normal-force budget
    normal = np.array(hold["normal_N"])
    assert normal.shape == (12, 3) and np.all(normal >= -1e-9)
    assert np.all(normal.sum(axis=1) <= hold["max_force_N"] * (1 + 1e-8))


def test_the_hold_forces_balance_each_disturbance(held):
    hold = held.info["hold"]
    forces = np.array(hold["forces_N"])  # (12, contacts, 3)
    points = np.asarray(held.contact_points)
    centre = np.asarray(held.object["position"])
    L = 0.03  # the sphere's radius: the torques' length
    for j, w in enumerate(DIRECTIONS):
        f = forces[j].sum(axis=0)
        t = np.cross(points - centre, forces[j]).sum(axis=0) / L
        disturbance = hold["weight_N"] * w  # [N]; torques [N m] / L
        np.testing.assert_allclose(np.r_[f, t] + disturbance, 0.0, atol=1e-6)


def test_pads_of_the_hold_grasp_agree_with_the_analysis_of_pads(held):
    from pingrasp.analysis.pads import pad_angles as measured
    from pingrasp.model.hand import Hand

    m = measured(Hand("hand"), held.contact_links, held.contact_coordinates)
    assert m["inside"] is True
    np.testing.assert_allclose(
        [m["angles_deg"][k] for k in held.contact_links],
        held.info["hold"]["pad_angle_deg"],
        atol=1e-6,
    )


def test_the_papers_problem_keeps_contacts_off_the_pads():
    """The baseline the hold mode exists for: the paper's tripod touches outside the pads
    (here at 83 deg from a fingertip's pad centre, beyond its 60)."""
    from pingrasp import solve
    from pingrasp.analysis.pads import pad_angles as measured
    from pingrasp.model.hand import Hand

    r = solve("tripod", model="full", nodes=1)
    assert r.converged
    m = measured(Hand("hand"), r.contact_links, r.contact_coordinates)
    assert m["inside"] is False and m["max_deg"] > 60


def test_hold_needs_pads_and_non_interpenetration(tmp_path):
    from pingrasp import solve
    from pingrasp.model.hand import Hand
    from pingrasp.model.objects import Sphere
    from pingrasp.nlp.problem import GraspProblem

    with pytest.raises(ScenarioError, match="non_penetration must be 'final' or 'all'"):
        solve("tripod", grasp="hold", model="full", non_penetration="off")
    hand = Hand("hand")
    with pytest.raises(ScenarioError, match="needs a pad for every contact link: thumb_metacarpal"):
        GraspProblem(hand, Sphere, ["thumb", "index", "thumb_metacarpal"], nodes=1,
                     non_penetration="final", grasp="hold")  # fmt: skip


def test_the_hold_check_measures_the_pads_itself(held):
    """hold_check reads the contacts' surface coordinates on the hand, not the NLP's own
    pad angles: a result whose thumb contact is turned to the back of the digit fails."""
    import dataclasses

    from pingrasp.model.hand import Hand
    from pingrasp.study.solver import hold_check

    hand = Hand("hand")
    assert hold_check(held, HoldOptions(), hand)["passed"]
    xi = np.array(held.contact_coordinates, dtype=float)
    xi[0, 0] += math.pi  # the thumb's contact: half a turn round the phalanx
    moved = dataclasses.replace(held, contact_coordinates=xi)
    check = hold_check(moved, HoldOptions(), hand)
    assert not check["passed"]
    assert any(f.startswith("thumb_distal's contact is") for f in check["failures"])


def test_a_hold_problem_stops_after_its_acceptable_iterations_unless_the_solver_says_otherwise():
    from pingrasp.nlp.options import SolverOptions
    from pingrasp.study.scenario import Scenario
    from pingrasp.study.solver import Solver

    sc = Scenario.load("tripod", grasp="hold", model="full", nodes=1)
    prob = Solver().problem(sc)
    for planes in (False, True):
        opts = prob.ipopt_options(planes, False)
        assert opts["acceptable_iter"] == HoldOptions().acceptable_iter == 2
        assert opts["max_iter"] == HoldOptions().max_iter
    own = Solver().problem(sc.replace(solver=SolverOptions(extra={"acceptable_iter": 7})))
    assert own.ipopt_options(True, False)["acceptable_iter"] == 7
    # the touch problem keeps IPOPT's default
    touch = Solver().problem(Scenario.load("tripod", model="full", nodes=1))
    assert "acceptable_iter" not in touch.ipopt_options(True, False)


def test_a_cold_hold_solve_has_one_stage_before_the_forces(held):
    # the N-node hold solve starts from the 1-node one, whose cold start closes the grasp
    # without the planes and the forces, then solves with both (forces at starting_forces)
    names = [st["stage"] for st in held.info["stages"]]
    assert names == ["without planes", "1 node"], names


def test_the_stages_before_the_forces_are_those_of_a_cold_hold_solve():
    # GraspProblem.closing_solution: the pads and the closure without planes and forces,
    # the grasp a cold hold solve starts its planes from (and what the probe measures)
    from pingrasp.analysis.verify import link_distances
    from pingrasp.model.objects import Cylinder
    from pingrasp.study.scenario import Scenario
    from pingrasp.study.solver import Solver

    sc = Scenario.load("tripod", grasp="hold", model="full", nodes=1)
    prob, obj = Solver().problem(sc), sc.make_object()
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    alone = prob.closing_solution(obj, q0).result
    assert alone.converged and alone.info["non_penetration"] == "off"
    assert np.all(alone.x[prob.x_layout.indices("forces")] == 0.0)  # forces off
    hold = alone.info["hold"]
    for angle, half in zip(hold["pad_angle_deg"], hold["pad_half_angle_deg"], strict=True):
        assert angle <= half + 1e-6  # the pads stay on
    whole = prob.solution(obj, q0).result
    first = whole.info["stages"][0]
    assert first["stage"] == "without planes"
    assert first["J1_m2"] == alone.J1 and first["iterations"] == alone.iterations
    # nothing keeps the hand out of the object there; the whole solve does
    assert min(link_distances(prob.hand, whole.q_final, obj).values()) >= -1e-5
    with pytest.raises(ScenarioError, match="built for a sphere"):
        prob.closing_solution(Cylinder(radius=0.02, length=0.1), q0)
    # then the planes from that grasp, the forces still off: the start of the forces' stage
    unforced = prob.unforced_solution(obj, q0).result
    assert unforced.converged and unforced.info["non_penetration"] == "final"
    assert np.all(unforced.x[prob.x_layout.indices("forces")] == 0.0)
    assert [st["stage"] for st in unforced.info["stages"]] == ["without planes"]
    assert unforced.info["stages"][0]["J1_m2"] == alone.J1
    # from the closing stage already solved: the same stage, not solved again
    again = prob.unforced_solution(obj, q0, closing=prob.closing_solution(obj, q0)).result
    assert np.array_equal(again.x, unforced.x) and again.iterations == unforced.iterations
    assert min(link_distances(prob.hand, unforced.q_final, obj).values()) >= -1e-5
    touch = Solver().problem(Scenario.load("tripod", model="full", nodes=1))
    with pytest.raises(ScenarioError, match="stage of a hold problem"):
        touch.unforced_solution(obj, q0)


def test_the_force_budget_is_the_grip_the_physics_check_applies():
    # the synthesis counts on at most the total normal force the simulated hand squeezes
    # with (docs/formulation.md, "Hold"): the two constants must not drift apart
    from pingrasp.sim.forces import F_GRIP

    assert HoldOptions().max_force == F_GRIP


def test_a_residual_off_the_synergies_closes_a_hold_row_the_synergies_alone_do_not(solver):
    """Tripod hold n_z = 5 (N = 1) does not converge on the synergies; with each joint
    allowed 0.1 rad off them it does, the posture within the bound, q_N = q_0 + S z + r."""
    from dataclasses import replace

    from pingrasp.study.scenario import Scenario

    sc = Scenario.load("tripod").replace(grasp="hold", n_z=5, nodes=1)
    if sc.synergy_source() is None:
        pytest.skip("the Santello matrix is not here")
    assert not solver.solve(sc).converged
    r = solver.solve(sc.replace(bounds=replace(sc.bounds, residual=0.1)))
    assert r.converged and r.info["hold_check"]["passed"]
    res = r.info["residual"]
    assert res["bound_rad"] == 0.1 and len(res["rad"]) == 20
    assert res["max_rad"] <= 0.1 + 1e-8 and res["max_rad"] == max(abs(v) for v in res["rad"])
    prob = solver.problem(sc.replace(bounds=replace(sc.bounds, residual=0.1)))
    z = r.synergy_amplitudes[0]
    joints = prob.S[:, :5] @ z + np.asarray(res["rad"])
    np.testing.assert_allclose(r.joint_increments[0], joints, atol=1e-12)
    q0 = r.trajectory[0]
    np.testing.assert_allclose(r.q_final[7:], q0[7:] + joints, atol=1e-8)
