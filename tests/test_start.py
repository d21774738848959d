"""pingrasp.nlp.start: the 1-node grasp lifted to N nodes is a grasp and, with its
multipliers carried along the chain, a KKT point of the N-node problem."""

import numpy as np
import pytest

from pingrasp.nlp import start
from pingrasp.study.scenario import Scenario


def _functions(prob):
    """f and g of the NLP as numeric functions of (x, p), from its public symbolic form."""
    import casadi as ca

    nlp = prob.symbolic
    return (ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]]),
            ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"]]))  # fmt: skip


@pytest.mark.parametrize("residual", [0.0, 0.1])
def test_the_spread_1_node_grasp_is_a_feasible_grasp_of_the_N_node_problem(
    solver, with_santello, residual
):
    """The start of an N-node solve (start.lift) solves the N-node problem already, with or
    without a residual off the synergies (each node takes 1 / N of the 1-node one's)."""
    from dataclasses import replace

    sc = Scenario.load("tripod").replace(n_z=5, objective="j1+j2")
    sc = sc.replace(bounds=replace(sc.bounds, residual=residual))
    prob = solver.problem(sc)
    obj, q0 = sc.make_object(), sc.initial_configuration(prob.hand, prob.synergies)
    coarse = prob.coarse.solve(obj, q0, n_z=5, objective="j1+j2")
    assert coarse.converged and coarse.nodes == 1
    x0 = start.lift(prob, coarse, obj, q0)
    p = prob.parameters(obj, q0, "j1+j2")
    g = np.array(_functions(prob)[1](x0, p))
    b = prob.solve_bounds(prob.selection(5, "j1+j2", "off"), x0)
    assert np.all(x0 >= b.lbx - 1e-12) and np.all(x0 <= b.ubx + 1e-12)
    assert np.all(g.ravel() >= b.lbg - 1e-12) and np.all(g.ravel() <= b.ubg + 1e-12)
    ev = prob.evaluate(x0, p)
    assert ev["J1"] == pytest.approx(coarse.J1, abs=1e-15)
    assert ev["J2"] == pytest.approx(coarse.J2, abs=1e-12)
    np.testing.assert_allclose(ev["points"], coarse.contact_points, atol=1e-12)
    lay, clay = prob.x_layout, prob.coarse.x_layout
    assert bool(lay.select("residual")) == (residual > 0)
    for b in lay.select("residual"):
        np.testing.assert_allclose(x0[b.slice], coarse.x[clay.slice("residual", 1)] / prob.nodes)


def _kkt_residual(prob, x, p, lam_g, lam_x, n_z):
    """Largest |gradient of the Lagrangian| over the unknowns a solve leaves free."""
    import casadi as ca

    nlp = prob.symbolic
    lam = ca.SX.sym("lam", nlp["g"].numel())
    grad = ca.Function(
        "grad", [nlp["x"], nlp["p"], lam], [ca.gradient(nlp["f"] + ca.dot(lam, nlp["g"]), nlp["x"])]
    )
    b = prob.solve_bounds(prob.selection(n_z, "j1+j2", "off"), x)
    return float(np.abs(np.array(grad(x, p, lam_g)).ravel() + lam_x)[b.ubx > b.lbx].max())


@pytest.mark.parametrize("n_z, residual", [(5, 0.0), (None, 0.0), (5, 0.1)])
def test_the_spread_multipliers_make_the_spread_grasp_a_KKT_point(
    solver, with_santello, n_z, residual
):
    """start.lift_multipliers: at the spread start the KKT residual is the 1-node solve's
    (with a residual off the synergies too: its bound multipliers are carried as the
    increments' are)."""
    from dataclasses import replace

    sc = Scenario.load("tripod").replace(objective="j1+j2", nodes=6)
    sc = sc.replace(model="full") if n_z is None else sc.replace(n_z=n_z)
    sc = sc.replace(bounds=replace(sc.bounds, residual=residual))
    prob, obj = solver.problem(sc), sc.make_object()
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    coarse = prob.coarse.solution(obj, q0, n_z=n_z, objective="j1+j2")
    x0 = start.lift(prob, coarse.result, obj, q0)
    lam_g, lam_x = start.lift_multipliers(prob, coarse, x0)
    p = prob.parameters(obj, q0, "j1+j2")
    residual = _kkt_residual(prob, x0, p, lam_g, lam_x, n_z)
    without = _kkt_residual(prob, x0, p, 0 * lam_g, 0 * lam_x, n_z)
    assert residual <= 1e-10 and residual < without  # 1e-10: IPOPT's tol
    c = prob.coarse
    p1 = c.parameters(obj, q0, "j1+j2")
    one_node = _kkt_residual(c, coarse.result.x, p1, coarse.lam_g, coarse.lam_x, n_z)
    assert residual == pytest.approx(one_node, rel=1e-3, abs=1e-13)
