"""Solver and solve(): one NLP per structure, complete results, one synergy resolution."""

import pytest

import pingrasp
from pingrasp.modes import Planes
from pingrasp.study.scenario import Scenario
from pingrasp.study.solver import COAL_GAP_TOL, COAL_PENETRATION_TOL, Solver, coal_check, solve
from pingrasp.synergies import default_synergy_path

# the built-in hand's own basis (its spec's [synergies] default)
HAND_BASIS = default_synergy_path("hand")


def test_the_package_exports_the_entry_points():
    assert pingrasp.solve is solve and pingrasp.Solver is Solver
    assert pingrasp.Scenario is Scenario


def test_one_nlp_serves_n_z_objectives_and_poses(monkeypatch):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    solver, sc = Solver(), Scenario.load("tripod")
    moved = {"type": "sphere", "radius": 0.025, "position": [0.01, 0.0, 0.0]}
    same = [sc.replace(n_z=5), sc.replace(n_z=3, objective="j1"), sc.replace(object=moved)]
    assert {id(solver.problem(s)) for s in [sc, *same]} == {id(solver.problem(sc))}
    assert solver.problem(sc.replace(nodes=3)) is not solver.problem(sc)
    assert solver.problem(sc.replace(model="full")) is not solver.problem(sc)
    assert solver.hand(sc) is solver.problem(sc).hand


def test_the_result_is_complete(monkeypatch):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    sc = Scenario.load("tripod").replace(model="full", objective="j1", nodes=2)
    r = Solver().solve(sc)
    assert r.converged, r.status
    assert r.info["scenario"] == sc.to_dict()
    assert r.info["non_penetration"] == Planes.OFF  # the tripod file's setting
    assert {"max_contact_gap", "max_penetration"} <= set(r.verification)
    assert r.verification["max_contact_gap"] <= 1e-6  # coal: every contact closed [m]


def test_the_synergies_are_the_scenarios_source(monkeypatch, tmp_path):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    solver, sc = Solver(), Scenario.load("tripod")
    assert sc.synergy_source() == HAND_BASIS  # the hand's own default basis
    hand = solver.hand(sc)
    assert solver.synergies(sc, hand).basis.source == str(sc.synergy_source(hand))
    # the environment changes what the scenario reads, and so what the solver loads
    copy = tmp_path / "copy.csv"
    copy.write_text(HAND_BASIS.read_text())
    assert HAND_BASIS.name == "hand.synergies.csv"
    monkeypatch.setenv("PINGRASP_SYNERGIES", str(copy))
    assert sc.synergy_source() == copy
    assert solver.synergies(sc).basis.source == str(copy)
    assert solver.synergies(sc.replace(model="full")) is None


def test_solve_takes_a_name_and_overrides(monkeypatch):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    r = solve("tripod", n_z=15, nodes=2)
    assert r.converged and r.model == "synergy" and r.n_z == 15, r.status
    assert r.info["scenario"]["n_z"] == 15 and r.info["scenario"]["nodes"] == 2


# -- the verdict: the NLP's, and coal's check when the constraints are on (issue 14, item 6) -----


def coal_report(penetration=0.0, gap=0.0, deepest="palm", unmeasured=()) -> dict:
    """A verification as verify_grasp makes it: the contacts at ``gap`` [m], ``deepest``
    ``penetration`` [m] inside the object."""
    gaps = {"thumb_distal": gap, "index_distal": 0.0}
    return {"contact_gaps": gaps, "max_contact_distance": max(gaps.values()),
            "max_contact_gap": max(gap, 0.0), "link_distances": {deepest: -penetration},
            "min_distance": -penetration, "min_distance_link": deepest,
            "max_penetration": penetration, "penetrating_links": [deepest] if penetration else [],
            "unmeasured_links": list(unmeasured)}  # fmt: skip


def test_coal_check_of_a_constrained_grasp():
    ok = coal_check(coal_report(penetration=2.5e-7, gap=2e-7), applied=True)
    assert ok["passed"] is True and ok["failures"] == []
    assert (ok["penetration_tol_m"], ok["gap_tol_m"]) == (COAL_PENETRATION_TOL, COAL_GAP_TOL)
    deep = coal_check(coal_report(penetration=1.6e-3), applied=True)
    assert deep["passed"] is False
    assert deep["failures"] == ["penetration 1.600e-03 m > 1e-05 m (deepest: palm)"]
    gap = coal_check(coal_report(gap=3e-4), applied=True)
    assert gap["failures"] == ["contact gap 3.000e-04 m > 1e-05 m (thumb_distal)"]
    lost = coal_check(coal_report(unmeasured=["ring_distal"]), applied=True)
    assert lost["failures"] == ["coal could not measure ring_distal"]
    # a digit inside the object is a penetration, not a gap
    inside = coal_check(coal_report(penetration=0.012, gap=-0.012, deepest="thumb_distal"), True)
    assert len(inside["failures"]) == 1 and inside["failures"][0].startswith("penetration")


def test_coal_check_is_not_applied_to_the_papers_problem():
    off = coal_check(coal_report(penetration=0.02), applied=False)
    assert off["applied"] is False and off["passed"] is None and off["failures"] == []


def fake_coal(monkeypatch, report: dict) -> None:
    import pingrasp.study.solver as solver_module

    monkeypatch.setattr(solver_module, "verify_grasp", lambda *args: report)


# N = 3: at N = 2 the constrained tripod ends in IPOPT's Restoration_Failed (J1 ~ 1e-13, no
# joint at a limit) with the anatomical limits of the hand; N = 3 converges
CONSTRAINED = dict(model="full", nodes=3, non_penetration="final")


def test_a_constrained_grasp_that_penetrates_is_not_converged(monkeypatch, solver):
    """With the planes on, the NLP's "converged" and 1.6 mm of coal penetration read
    converged: no (the NLP's verdict stays in info)."""
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    fake_coal(monkeypatch, coal_report(penetration=1.6e-3))
    r = solver.solve(Scenario.load("tripod").replace(**CONSTRAINED))
    assert r.info["nlp_converged"] is True, r.status
    assert r.converged is False and r.summary()["converged"] is False
    check = r.info["coal_check"]
    assert check["applied"] and check["passed"] is False
    assert "penetration 1.600e-03 m" in check["failures"][0]
    assert r.info["unconstrained_links"] == []  # every shape of the hand has its plane


def test_the_papers_problem_keeps_the_nlps_verdict(monkeypatch, solver):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    fake_coal(monkeypatch, coal_report(penetration=1.6e-3))
    r = solver.solve(Scenario.load("tripod").replace(model="full", nodes=2))
    assert r.info["non_penetration"] == Planes.OFF
    assert r.converged is True and r.info["nlp_converged"] is True
    assert r.info["coal_check"]["applied"] is False
    assert "unconstrained_links" not in r.info


@pytest.mark.parametrize(
    "report",
    [coal_report(gap=3e-4), coal_report(unmeasured=["middle_distal"])],
    ids=["open contact", "unmeasured link"],
)
def test_a_constrained_grasp_coal_cannot_vouch_for_is_not_converged(monkeypatch, solver, report):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    fake_coal(monkeypatch, report)
    r = solver.solve(Scenario.load("tripod").replace(**CONSTRAINED))
    assert r.info["nlp_converged"] and not r.converged
    assert r.info["coal_check"]["failures"]


def test_a_constrained_grasp_coal_agrees_with_converges(solver):
    """The real check of a real constrained grasp: it passes, and converged is the NLP's."""
    r = solver.solve(Scenario.load("tripod").replace(**CONSTRAINED))
    assert r.info["coal_check"]["passed"] is True, r.info["coal_check"]
    assert r.converged is r.info["nlp_converged"] is True


def test_a_sampled_start_places_the_wrist_along_its_approach_with_its_posture():
    import numpy as np

    from pingrasp.study.approach import approach_wrist
    from pingrasp.study.plan.sampling import StartSpace, sample_start

    sc = Scenario.load("tripod", model="full", nodes=1, grasp="hold")
    solver = Solver()
    hand, obj = solver.problem(sc).hand, sc.make_object()
    start = sample_start(StartSpace(), 0, 2, length=obj.characteristic_length, hand=hand)
    q0 = solver.start_configuration(sc, start)
    wrist = approach_wrist(hand, start.posture, sc.contacts, obj, start.approach,
                           start.roll, start.standoff)  # fmt: skip
    assert np.array_equal(q0, hand.configuration(start.posture, wrist))
    # and the solve from it starts there, its info recorded
    result = solver.solve_from(sc, start, restart={"index": 2})
    assert np.array_equal(result.trajectory[0], q0) and result.info["restart"] == {"index": 2}
