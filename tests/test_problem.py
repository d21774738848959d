"""End to end: the real solver on the real hand (paper Tables 1 and 2, a representative subset).

Thresholds are the acceptance criteria of the reproduction: J1 <= 1e-12 m^2
(and |J2| <= 1e-10 for J1 + J2), and coal's gap at every contact link <= 1e-6 m.
"""

import numpy as np
import pinocchio as pin
import pytest

from pingrasp.exceptions import ScenarioError
from pingrasp.model.objects import Cylinder, Sphere
from pingrasp.nlp.problem import GraspProblem
from pingrasp.study.scenario import Scenario

# the acceptance criteria of the reproduction, stated here (not read from the code under test)
J1_TOL = 1e-12  # m^2
J2_TOL = 1e-10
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


def _functions(prob):
    """f and g of the NLP as numeric functions of (x, p), from its public symbolic form."""
    import casadi as ca

    nlp = prob.symbolic
    return (ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]]),
            ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"]]))  # fmt: skip


def test_a_solve_leaves_the_built_problem_as_it_was(solver, with_santello):
    """The per-solve data (multipliers, IPOPT statistics) come with the solution."""
    sc = Scenario.load("tripod").replace(n_z=5, nodes=4)
    prob = solver.problem(sc)
    obj, q0 = sc.make_object(), sc.initial_configuration(prob.hand, prob.synergies)
    before = dict(vars(prob))
    a = prob.solution(obj, q0)
    b = prob.solution(obj, q0)
    assert vars(prob).keys() == before.keys()
    assert all(vars(prob)[k] is v for k, v in before.items())
    assert len(a.stats) == 2 and a.lam_g.shape == (prob.n_constraints,)
    np.testing.assert_array_equal(a.result.x, b.result.x)
    np.testing.assert_array_equal(a.lam_g, b.lam_g)


def test_one_built_problem_solves_from_two_threads_as_in_sequence(solver, with_santello):
    from concurrent.futures import ThreadPoolExecutor

    sc = Scenario.load("tripod").replace(n_z=5, nodes=4)
    prob = solver.problem(sc)
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    objects = [Sphere(position=[0.004 * k, -0.002 * k, 0.0], radius=0.03 - 0.001 * k)
               for k in range(4)]  # fmt: skip
    sequence = [prob.solve(o, q0) for o in objects]
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = list(pool.map(lambda o: prob.solve(o, q0), objects * 2))
    for k, r in enumerate(parallel):
        s = sequence[k % len(objects)]
        assert r.converged and r.iterations == s.iterations
        np.testing.assert_array_equal(r.x, s.x)


def test_coarse_and_cold_starts_both_grasp_and_say_which_they_were(solver, with_santello):
    import dataclasses

    sc = Scenario.load("prismatic").replace(n_z=5, objective="j1+j2")
    cold = sc.replace(solver=dataclasses.replace(sc.solver, coarse_start=False))
    r, rc = solver.solve(sc), solver.solve(cold)
    _check_converged(r)
    _check_converged(rc)
    assert r.info["start"] == "1 node" and [s["stage"] for s in r.info["stages"]] == ["1 node"]
    assert r.info["stages"][0]["nodes"] == 1 and r.info["stages"][0]["converged"]
    # the N-node stage starts at a KKT point (the 1-node grasp and its multipliers, spread)
    assert r.iterations == r.info["stages"][0]["iterations"]
    assert rc.info["start"] == "cold" and rc.info["stages"] == []
    assert solver.problem(cold).coarse is None
    prob = solver.problem(sc)
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    assert len(prob.solution(sc.make_object(), q0).stats) == 2  # one IPOPT run per stage
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    with pytest.raises(ScenarioError, match="x0 must have"):
        prob.solve(sc.make_object(), q0, np.zeros(3))
    given = prob.solve(sc.make_object(), q0, r.x)
    assert given.info["start"] == "given" and given.converged


def test_planes_at_every_node_keep_the_whole_reach_out_of_the_object(solver):
    from pingrasp.analysis.verify import link_distances

    sc = Scenario.load("tripod").replace(model="full", objective="j1+j2", non_penetration="all")
    r = solver.solve(sc)
    _check_converged(r)
    hand, obj = solver.hand(sc), sc.make_object()
    for q in r.trajectory[1:]:
        assert min(link_distances(hand, q, obj).values()) >= -1e-4


def test_public_layout_of_the_unknowns(solver, with_santello):
    sc = Scenario.load("tripod").replace(n_z=5)
    prob = solver.problem(sc)
    r = solver.solve(sc)
    np.testing.assert_array_equal(r.x[prob.contact_slice], r.contact_coordinates.ravel())
    lbx, ubx = prob.variable_bounds
    assert lbx.shape == ubx.shape == (prob.n_variables,)
    assert np.all(r.x[prob.contact_slice] >= lbx[prob.contact_slice])
    q_lo, q_hi = prob.configuration_bounds
    assert np.all(r.q_final >= q_lo - 1e-9) and np.all(r.q_final <= q_hi + 1e-9)
    lbx[:] = 0  # copies: the problem's own bounds are untouched
    assert not np.all(prob.variable_bounds[0] == 0)


def test_ipopt_options_without_a_hessian_still_build_and_solve(solver, with_santello):
    """The solvers of a structure share derivative functions; a quasi-Newton IPOPT makes none."""
    import dataclasses

    sc = Scenario.load("tripod").replace(model="full", objective="j1")
    opts = dataclasses.replace(
        sc.solver, max_iter=3, extra={"hessian_approximation": "limited-memory"}
    )
    r = solver.solve(sc.replace(solver=opts))
    assert r.status == "Maximum_Iterations_Exceeded" and not r.converged
    assert r.info["solver"]["hessian_approximation"] == "limited-memory"


def test_the_nlp_objective_measures_J1_in_units_of_the_closure_length(solver):
    """f = J1 / l^2 + J2 under J1 + J2 and f = J1 under J1 alone; results keep J1 in m^2."""
    import dataclasses

    sc = Scenario.load("tripod").replace(model="full", nodes=1)
    prob = solver.problem(sc)
    obj, q0 = sc.make_object(), sc.initial_configuration(prob.hand, None)
    x0 = prob.initial_guess(obj, q0)
    f = _functions(prob)[0]
    ell = prob.options.closure_length
    for objective in ("j1", "j1+j2"):
        p = prob.parameters(obj, q0, objective)
        ev = prob.evaluate(x0, p)
        J1, J2 = ev["J1"], ev["J2"]
        assert J1 > 1e-4 and J2 > 0.1  # the cold start is far from a grasp
        expected = J1 if objective == "j1" else J1 / ell**2 + J2
        assert float(f(x0, p)) == pytest.approx(expected, rel=1e-12)
    with pytest.raises(ScenarioError, match="objective must be one of"):
        prob.parameters(obj, q0, "j2")
    # another unit changes the path, not what a grasp is: both converge, J1 reported in m^2
    other = sc.replace(solver=dataclasses.replace(sc.solver, closure_length=1.0))
    for s in (sc, other):
        r = solver.solve(s)
        _check_converged(r)
        assert r.J == pytest.approx(r.J1 + r.J2)
    assert solver.problem(other).options.closure_length == 1.0


def test_a_problem_built_directly_checks_its_contacts_and_nodes(solver):
    """The checks of a scenario hold for a GraspProblem built by hand too."""
    hand = solver.hand(Scenario.load("tripod"))
    with pytest.raises(ScenarioError, match="'index' is named twice"):
        GraspProblem(hand, Sphere, ["thumb", "index", "index"])
    with pytest.raises(ScenarioError, match="'index' and 'index_distal' are the same link"):
        GraspProblem(hand, Sphere, ["thumb", "index", "index_distal"])
    with pytest.raises(ScenarioError, match="at most 200"):
        GraspProblem(hand, Sphere, ["thumb", "index"], nodes=10000)


def test_ipopt_solvers_are_made_without_casadis_evaluation_warnings(monkeypatch):
    """A trial point IPOPT rejects may evaluate to NaN; CasADi's warning about it is off
    (the solve's status records what IPOPT made of it)."""
    import casadi as ca

    from pingrasp.nlp import problem as module

    made, original = [], ca.nlpsol

    def nlpsol(name, plugin, nlp, opts):
        made.append(opts)
        return original(name, plugin, nlp, opts)

    monkeypatch.setattr(module.ca, "nlpsol", nlpsol)
    sc = Scenario.load("tripod").replace(model="full", objective="j1", nodes=1)
    from pingrasp.study.solver import Solver

    r = Solver().solve(sc)
    assert r.converged and made
    assert all(opts["show_eval_warnings"] is False for opts in made)


def test_only_a_solve_near_the_verdict_is_restarted():
    """near_verdict: within NEAR (1e3) times every threshold of the verdict."""
    from types import SimpleNamespace

    from pingrasp.nlp.problem import near_verdict

    def r(J1, J2=0.0, objective="j1+j2", violation=0.0):
        return SimpleNamespace(J1=J1, J2=J2, objective=objective, constraint_violation=violation)

    assert near_verdict(r(4.6e-13, 5.3e-9))  # the Dex3 cylinder that stopped short
    assert not near_verdict(r(2e-9)) and not near_verdict(r(1e-13, 2e-7))
    assert near_verdict(r(1e-13, 2e-7, objective="j1"))  # J2 is not asked for under J1
    assert not near_verdict(r(1e-13, violation=2e-5))


def test_a_solve_that_stops_short_runs_once_more_from_where_it_stopped():
    """GraspProblem._restarted on IPOPT stopped by its iteration limit: far from the verdict
    (2 iterations) no restart; near it, one more run from where it stopped, which either
    converges (the result says "restart" and lists the stopped run as a stage) or leaves
    the first result with the restart's summary and both runs' iterations counted."""
    from pingrasp.model.hand import Hand
    from pingrasp.nlp.options import SolverOptions

    hand = Hand("hand")
    q0 = Scenario.load("tripod").initial_configuration(hand)

    def solve(max_iter):
        prob = GraspProblem(hand, Sphere, ["thumb", "index", "middle"], nodes=1,
                            options=SolverOptions(max_iter=max_iter))  # fmt: skip
        return prob.solve(Sphere(radius=0.03), q0)

    far = solve(2)
    assert not far.converged and far.info["start"] == "cold" and "restart" not in far.info
    restarted = []
    for max_iter in range(3, 40):
        r = solve(max_iter)
        if r.info["start"] == "restart":
            last = r.info["stages"][-1]
            assert last["stage"] == "before the restart (start: cold)"
            assert not last["converged"] and last["iterations"] == max_iter
            assert max_iter < r.iterations <= 2 * max_iter
            restarted.append(max_iter)
        elif "restart" in r.info:
            assert not r.converged and r.iterations == 2 * max_iter  # both runs counted
            restarted.append(max_iter)
        if r.converged and r.info["start"] == "cold":
            break  # enough iterations: no restart needed from here on
    assert restarted  # some limit stops IPOPT near the grasp


@pytest.mark.parametrize("grasp", ["touch", "hold"])
def test_the_reported_iterations_and_time_count_each_ipopt_run_once(solver, grasp):
    """A solve over N > 1 nodes with the planes on runs IPOPT four times (the 1-node
    grasp without and with the planes, then the N-node problem); its iterations are
    the sum of the runs' own, and its stages list each run once (the 1-node stage
    without what its own stage before it took: until 2026-12-23 that was counted twice)."""
    sc = Scenario.load("tripod").replace(model="full", nodes=2, non_penetration="final",
                                         grasp=grasp)  # fmt: skip
    prob = solver.problem(sc)
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    sol = prob.solution(sc.make_object(), q0)
    r = sol.result
    assert r.converged, r.status
    runs = [int(s["iter_count"]) for s in sol.stats]
    assert [st["stage"] for st in r.info["stages"]] == ["without planes", "1 node"]
    assert len(runs) == 3
    assert r.iterations == sum(runs)
    assert [st["iterations"] for st in r.info["stages"]] == runs[:2]
    assert r.solve_time > sum(st["solve_time_s"] for st in r.info["stages"]) > 0
