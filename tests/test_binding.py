"""What stops a hold grasp: its stages solved one by one (pingrasp.analysis.binding)."""

from __future__ import annotations

import math

import pytest

from pingrasp.analysis.binding import AT_LIMIT, INSIDE, KINDS, Binding, what_binds
from pingrasp.study.scenario import Scenario


def _binding(solver, grasp, n_z):
    sc = Scenario.load(grasp, grasp="hold", n_z=n_z, nodes=1)
    prob = solver.problem(sc)
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    return what_binds(prob, sc.make_object(), q0, n_z=sc.n_z, objective=sc.objective)


def test_few_synergies_cannot_turn_the_pads_onto_the_sphere(solver, with_santello):
    b = _binding(solver, "tripod", 3)
    assert b.kind == "pads" and not b.closing_converged and b.closing_J1_m2 > 1e-6
    assert b.unforced_converged is False and b.force_closure is None
    assert b.depths == {} and b.inside == {}
    assert "do not close on their pads" in b.sentence()
    # the subspace carries the little finger's MCP to its flexion limit (90 deg)
    assert b.at_limits == {"little_mcp_flex": pytest.approx(math.pi / 2, abs=AT_LIMIT)}
    assert b.sentence().endswith("; at a joint limit there: little_mcp_flex 90 deg")


def test_the_pads_close_with_the_little_finger_inside_the_sphere(solver, with_santello):
    # docs/results/hold/probe.md: tripod n_z = 5, the little finger ~18 mm in the sphere
    b = _binding(solver, "tripod", 5)
    assert b.kind == "non-interpenetration"
    assert b.closing_converged and b.unforced_converged is False
    assert list(b.inside)[0] == "little_distal" and b.inside["little_distal"] > 0.01
    assert all(d > INSIDE for d in b.inside.values()) and set(b.inside) <= set(b.depths)
    assert all(d > 0 for d in b.depths.values())
    assert list(b.depths.values()) == sorted(b.depths.values(), reverse=True)
    assert "little_distal 1" in b.sentence() and "mm" in b.sentence()
    # where the planes' stage stopped, the index is spread to its MCP adduction limit
    assert "index_mcp_abd" in b.at_limits and "index_mcp_abd -20 deg" in b.sentence()


def test_pads_and_planes_close_the_capsule_out_of_force_closure(solver, with_santello):
    b = _binding(solver, "capsule", 5)
    assert b.kind == "force closure"
    assert b.closing_converged and b.unforced_converged and b.force_closure is False
    assert b.epsilon_l1 == 0.0 and b.epsilon_bound == pytest.approx(0.1 / 6**0.5)


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_has_its_sentence(kind):
    b = Binding(kind, True, 1e-20, {"ring_distal": 0.004}, True, 1e-20, True, 0.01, 0.0408)
    text = b.sentence()
    assert text and text == b.sentence()
    assert ("0.01" in text) == (kind == "margin")
    assert "joint limit" not in text
    b.at_limits = {"thumb_mcp": -0.5236}
    assert b.sentence() == text + "; at a joint limit there: thumb_mcp -30 deg"
    assert b.to_dict()["kind"] == kind


def test_a_touch_problem_is_refused_in_one_line(solver):
    from pingrasp.exceptions import ScenarioError

    sc = Scenario.load("tripod", model="full", nodes=1)
    prob = solver.problem(sc)
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    with pytest.raises(ScenarioError, match="takes a hold problem"):
        what_binds(prob, sc.make_object(), q0)
