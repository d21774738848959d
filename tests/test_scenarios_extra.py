"""The box and capsule scenarios (issue 4, item 4): they load, and their J1 + J2 grasps converge.

Both ship with non_penetration = "final" (the default for new scenarios), so coal must
find no hand link deeper than 1e-4 m inside the object, and every contact closed.

The box keeps its contact digits' tangent-plane rows under J1 + J2 (Box.tangent_at_closure
is False: Box.centre_direction turns the "normal" round edges within a band where the
face is flat, so J1 = J2 = 0 there alone would admit a digit tilted into the face).  With
them both the synergy (n_z = 15) and the full model's grasps converge without
penetration.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pingrasp.model.objects import Box, Capsule
from pingrasp.study.scenario import Scenario
from pingrasp.study.sweep import analyse_result

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = {"box": Box, "capsule": Capsule}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_scenario_loads(name):
    sc = Scenario.load(REPO / "scenarios" / f"{name}.toml")
    assert sc.name == name
    assert isinstance(sc.make_object(), SCENARIOS[name])
    assert sc.non_penetration == "final"
    assert sc.objective == "j1+j2" and sc.model == "synergy" and sc.n_z == 15
    assert sc.contacts == ["thumb", "index", "middle"]
    # the built-in name resolves to the same file (scenarios/ is the package's folder)
    assert Scenario.load(name).to_dict() == sc.to_dict()


def _check(r):
    assert r.J1 <= 1e-12, f"{r.status}: J1 = {r.J1:.3e} m^2"
    assert abs(r.J2) <= 1e-10, f"{r.status}: J2 = {r.J2:.3e}"
    assert r.converged, r.status
    v = r.verification
    assert v["max_penetration"] <= 1e-4, (v["max_penetration"], v["penetrating_links"])
    assert v["max_contact_gap"] <= 1e-6, v["contact_gaps"]
    q = analyse_result(r)
    assert q["n_contacts"] == 3 and q["normal_angle_max_deg"] < 1.0  # J2 = 0: normals agree


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_synergy_grasp_converges(solver, with_santello, name):
    r = solver.solve(Scenario.load(name).replace(n_z=15, objective="j1+j2"))
    assert r.model == "synergy" and r.n_z == 15
    _check(r)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_full_model_grasp_converges(solver, name):
    r = solver.solve(Scenario.load(name).replace(model="full", objective="j1+j2"))
    assert r.model == "full"
    _check(r)


def test_solve_non_penetration_option(tmp_path):
    """``pingrasp solve --non-penetration`` overrides the scenario's setting (full model: fast)."""
    from pingrasp.cli.main import main
    from pingrasp.result import GraspResult

    for mode, expected in ((None, "final"), ("off", "off")):
        out = tmp_path / str(mode)
        argv = ["solve", "capsule", "--full", "--out", str(out)]
        argv += [] if mode is None else ["--non-penetration", mode]
        assert main(argv) == 0
        (saved,) = out.glob("*.json")
        r = GraspResult.load(saved)
        assert r.info["non_penetration"] == expected
        assert r.info["scenario"]["non_penetration"] == expected
    assert main(["solve", "capsule", "--non-penetration", "sometimes"]) == 2
