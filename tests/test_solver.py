"""Solver and solve(): one NLP per structure, complete results, one synergy resolution."""

import pingrasp
from pingrasp.modes import Planes
from pingrasp.study.scenario import Scenario
from pingrasp.study.solver import Solver, solve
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
