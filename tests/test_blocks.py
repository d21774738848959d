"""pingrasp.nlp.blocks: each block's unknowns, rows and solve-time bounds on the real hand."""

import casadi as ca
import numpy as np
import pytest

from pingrasp.exceptions import ScenarioError
from pingrasp.model.objects import Sphere
from pingrasp.nlp.blocks.base import Block, Construction
from pingrasp.nlp.blocks.limits import configuration_bounds, increment_bounds
from pingrasp.nlp.options import ReachBounds, SolverOptions
from pingrasp.nlp.problem import GraspProblem
from pingrasp.study.scenario import Scenario


@pytest.fixture(scope="module")
def hand():
    from pingrasp.model.hand import Hand

    return Hand("hand")


def test_increment_bounds_are_the_totals_over_N():
    B = ReachBounds(translation=0.4, rotation=3.0, synergy=4.0, joint=np.pi)
    w, a = increment_bounds(B, 10, synergy=True)
    np.testing.assert_allclose(w, [0.04] * 3 + [0.3] * 3)
    assert a == pytest.approx(0.4)
    assert increment_bounds(B, 4, synergy=False)[1] == pytest.approx(np.pi / 4)


def test_configuration_bounds_are_the_urdf_limits_and_free_for_the_wrist(hand):
    lo, hi = configuration_bounds(hand)
    assert np.all(np.isinf(lo[:7])) and np.all(np.isinf(hi[:7]))
    np.testing.assert_array_equal(lo[7:], hand.lower)
    np.testing.assert_array_equal(hi[7:], hand.upper)


def test_the_full_models_blocks_and_their_rows(hand):
    prob = GraspProblem(hand, Sphere, ["thumb", "index", "middle"], nodes=3,
                        non_penetration="final")  # fmt: skip
    kinds = [type(b).__name__ for b in prob.blocks]
    assert kinds == ["ReachChain", "Coordination", "ContactPoints", "ContactRegion",
                     "TangentPlanes", "SeparatingPlanes", "Closure", "Tangency"]  # fmt: skip
    x, g = prob.x_layout, prob.g_layout
    nq, nv = hand.model.nq, hand.model.nv
    for n in (1, 2, 3):
        assert g.one("chain", n).size == nq
        assert x.one("increment", n).size == nv - 6
        rows = len(hand.spec.ratios) + len(hand.spec.bands)
        assert g.indices("coordination", n).size == rows
    assert x.one("contacts").size == 6
    assert not x.select("plane", 1) and x.select("plane", 3)  # planes at the final node only
    # the contact digits carry no separating plane at the final node (tangent planes instead)
    tags = {b.tag for b in x.select("plane", 3)}
    assert not tags & {s.geometry for s in prob.surfaces}
    assert g.indices("tangent").size > 0


def test_selection_fixes_amplitudes_beyond_n_z_and_switches_planes_off(with_santello):
    from pingrasp.study.solver import Solver

    sc = Scenario.load("tripod").replace(n_z=4, nodes=2, non_penetration="final")
    prob = Solver().problem(sc)
    x0 = np.zeros(prob.n_variables)
    b = prob.solve_bounds(prob.selection(4, "j1", "off"), x0)
    for blk in prob.x_layout.select("increment"):
        free = b.ubx[blk.slice] > b.lbx[blk.slice]
        assert free[:4].all() and not free[4:].any()
    planes = prob.x_layout.indices("plane")
    assert np.all(b.lbx[planes] == b.ubx[planes])
    assert np.all(np.isinf(b.lbg[prob.g_layout.indices("plane")]))
    on = prob.solve_bounds(prob.selection(4, "j1", "final"), x0)
    assert np.all(on.ubx[planes] > on.lbx[planes])
    assert np.isfinite(on.lbg[prob.g_layout.indices("tangent")]).all()  # J1 alone keeps them
    j12 = prob.solve_bounds(prob.selection(4, "j1+j2", "final"), x0)
    assert np.all(np.isinf(j12.lbg[prob.g_layout.indices("tangent")]))  # a sphere: tangent


class ExtraRow(Block):
    """A block that adds one unknown and one row after the others (as a new concept would)."""

    def terminal(self, c: Construction) -> None:
        s = ca.SX.sym("s")
        c.x.add("extra", s, -1.0, 1.0)
        c.g.add("extra", s - 0.5 * c.q[-1][0], -np.inf, np.inf)


class WithExtra(GraspProblem):
    def default_blocks(self) -> tuple:
        return super().default_blocks() + (ExtraRow(),)


def test_adding_a_block_touches_no_other_block(hand):
    args = (hand, Sphere, ["thumb", "index", "middle"])
    plain, extra = GraspProblem(*args, nodes=2), WithExtra(*args, nodes=2)
    assert extra.x_layout.blocks[:-1] == plain.x_layout.blocks
    assert extra.g_layout.blocks[:-1] == plain.g_layout.blocks
    assert extra.x_layout.one("extra").start == plain.n_variables
    q0 = Scenario.load("tripod").initial_configuration(hand)
    r, e = plain.solve(Sphere(radius=0.03), q0), extra.solve(Sphere(radius=0.03), q0)
    assert r.converged and e.converged
    np.testing.assert_allclose(e.x[: plain.n_variables], r.x, atol=1e-8)


class LaterRow(ExtraRow):
    """The same block, off in the stage that first closes the grasp."""

    closing = False


class WithLater(GraspProblem):
    def default_blocks(self) -> tuple:
        return super().default_blocks() + (LaterRow(),)


def test_the_closing_nlp_is_the_whole_one_without_the_blocks_off_there(hand):
    """Construction.opening and GraspProblem.closing: what a block with closing = False
    adds is left out of the closing NLP, which is the rest in order, and a stage without
    planes solves it with that block's unknown kept at its start."""
    args = (hand, Sphere, ["thumb", "index", "middle"])
    closing = SolverOptions(closing_nlp=True)
    plain, later = (
        GraspProblem(*args, nodes=1, options=closing),
        WithLater(*args, nodes=1, options=closing),
    )
    assert plain.closing is None  # nothing is off in the paper's problem
    c = later.closing
    assert c.x_layout.names == plain.x_layout.names and c.g_layout.names == plain.g_layout.names
    np.testing.assert_array_equal(c.x_index, np.arange(plain.n_variables))
    assert c.nlp["x"].numel() == plain.n_variables == later.n_variables - 1
    assert c.nlp["g"].numel() == plain.n_constraints == later.n_constraints - 1
    q0 = Scenario.load("tripod").initial_configuration(hand)
    x0 = later.initial_guess(Sphere(radius=0.03), q0)
    x0[later.x_layout.slice("extra")] = 0.25
    r = later.solution(Sphere(radius=0.03), q0, x0)
    assert r.result.converged
    assert r.result.x[later.x_layout.slice("extra")] == 0.25  # not in the NLP solved
    assert r.lam_g.shape == (later.n_constraints,) and r.lam_x.shape == (later.n_variables,)
    assert r.lam_g[later.g_layout.slice("extra")] == 0.0
    assert WithLater(*args, nodes=1).closing is None  # only with SolverOptions.closing_nlp


def test_a_closing_stage_that_fails_is_solved_again_on_the_whole_nlp(hand):
    """GraspProblem._run's fallback: the closing run is recorded as a stage and the
    grasp comes from the whole NLP, from the same start."""
    args = (hand, Sphere, ["thumb", "index", "middle"])
    later = WithLater(*args, nodes=1, options=SolverOptions(max_iter=3, closing_nlp=True))
    q0 = Scenario.load("tripod").initial_configuration(hand)
    r = later.solve(Sphere(radius=0.03), q0)
    assert not r.converged
    assert [st["stage"] for st in r.info["stages"]][-1] == "closing NLP (start: cold)"
    assert r.iterations == 6  # 3 on the closing NLP, 3 on the whole one
    assert r.info["stages"][-1]["iterations"] == 3


def test_planes_and_forces_are_off_in_the_closing_nlp(with_santello):
    from pingrasp.study.solver import Solver

    sc = Scenario.load("tripod").replace(grasp="hold", nodes=1, non_penetration="final",
                                         solver=SolverOptions(closing_nlp=True))  # fmt: skip
    assert Solver().problem(sc.replace(solver=SolverOptions())).closing is None
    prob = Solver().problem(sc)
    c = prob.closing
    assert set(prob.x_layout.names) - set(c.x_layout.names) == {"plane", "forces"}
    assert set(prob.g_layout.names) - set(c.g_layout.names) == {
        "tangent", "plane", "balance", "force_budget"}  # fmt: skip
    assert "pad" in c.g_layout.names  # the pads hold in the closing stage too
    assert prob.formulation(planes=False) is c and prob.formulation(planes=True) is prob.whole


def test_a_residual_adds_one_bounded_unknown_per_joint_and_node_to_the_synergy_chain(
    hand, with_santello
):
    from pingrasp.nlp.blocks.limits import residual_bound

    syn = Scenario.load("tripod").load_synergies(hand)
    names = hand.joint_names
    np.testing.assert_allclose(residual_bound(ReachBounds(residual=0.1), 4, True, names), 0.025)
    np.testing.assert_array_equal(residual_bound(ReachBounds(residual=0.1), 4, False, names), 0)
    prob = GraspProblem(hand, Sphere, ["thumb", "index", "middle"], synergies=syn, n_z=5,
                        nodes=4, bounds=ReachBounds(residual=0.1))  # fmt: skip
    x = prob.x_layout
    lo, hi = prob.variable_bounds
    for n in range(1, 5):
        b = x.one("residual", n)
        assert b.size == hand.n_joints
        np.testing.assert_allclose(hi[b.slice], 0.025)
        np.testing.assert_allclose(lo[b.slice], -0.025)
    # on the thumb only: the other joints' residuals are fixed at 0
    thumb = ReachBounds(residual=0.1, residual_joints=("thumb_*",))
    step = residual_bound(thumb, 4, True, names)
    assert [n for n, s in zip(names, step, strict=True) if s > 0] == [
        n for n in names if n.startswith("thumb_")
    ] and len([s for s in step if s > 0]) == 4
    prob = GraspProblem(hand, Sphere, ["thumb", "index", "middle"], synergies=syn, n_z=5,
                        nodes=4, bounds=thumb)  # fmt: skip
    lo, hi = prob.variable_bounds
    b = prob.x_layout.one("residual", 2)
    np.testing.assert_array_equal(hi[b.slice], step)
    np.testing.assert_array_equal(lo[b.slice], -step)
    with pytest.raises(
        ScenarioError, match=r"residual_joints: 'wrist_\*' matches no joint .*thumb_"
    ):
        residual_bound(ReachBounds(residual=0.1, residual_joints=("wrist_*",)), 4, True, names)
    # without a residual (the default) and for the full model: no such unknown
    for kw in ({"synergies": syn, "n_z": 5}, {"bounds": ReachBounds(residual=0.1)}):
        other = GraspProblem(hand, Sphere, ["thumb", "index", "middle"], nodes=4, **kw)
        assert not other.x_layout.select("residual")
