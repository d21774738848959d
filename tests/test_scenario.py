"""Scenario files: loading, overrides, validation with clear messages."""

import json
from pathlib import Path

import numpy as np
import pytest

from pingrasp.exceptions import ScenarioError, SynergyError
from pingrasp.model.hand import resolve_hand_path
from pingrasp.model.objects import ObjectSpec
from pingrasp.modes import HandModel, Objective, Planes, Posture
from pingrasp.nlp.problem import SolverOptions
from pingrasp.study.scenario import Scenario, resolve_scenario_path, settings_from
from pingrasp.study.solver import Solver, solve
from pingrasp.synergies import default_synergy_path

SPHERE = {"type": "sphere", "radius": 0.02, "position": [0, 0, 0]}


def test_builtin_scenarios_load():
    for name in ("tripod", "prismatic"):
        sc = Scenario.load(name)
        assert sc.contacts == ["thumb", "index", "middle"]
        assert sc.objective == "j1+j2" and sc.n_z == 15 and sc.nodes >= 10
        assert resolve_scenario_path(name).is_file()
    assert Scenario.load("prismatic").make_object().kind == "cylinder"


def test_replace_switches_models():
    sc = Scenario.load("tripod")
    assert sc.replace(model="full").n_z is None
    s5 = sc.replace(model="full").replace(n_z=5)
    assert s5.model == "synergy" and s5.n_z == 5
    assert sc.replace(objective="J1").objective == "j1"


def test_solve_function_full_model_without_synergy_file(monkeypatch):
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    r = solve("tripod", model="full", objective="j1")
    assert r.converged and r.model == "full"


def test_missing_synergy_matrix_says_where_it_comes_from(monkeypatch, tmp_path):
    # a hand whose spec names no default basis (the built-in hands ship one)
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    urdf = Path(__file__).resolve().parents[1] / "urdf" / "hand.urdf"
    text = urdf.with_suffix(".toml").read_text().replace('urdf = "hand.urdf"', f'urdf = "{urdf}"')
    text = text.replace('[synergies]\ndefault = "hand.synergies.csv"\n', "")
    (tmp_path / "bare.toml").write_text(text)
    with pytest.raises(SynergyError, match="SGsantelloSynergies"):
        Solver().solve(Scenario.load("tripod").replace(hand=str(tmp_path / "bare.toml")))


def test_default_synergy_basis_of_the_hand(monkeypatch):
    # no matrix given: the hand's own default basis (its spec's [synergies] default)
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    syn = Scenario.load("tripod").load_synergies(Scenario.load("tripod").load_hand())
    assert syn.basis.source.endswith("hand.synergies.csv") and syn.unmapped == []


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


BASE = """
[scenario]
name = "t"
{extra}
[object]
type = "sphere"
radius = {radius}
"""


@pytest.mark.parametrize(
    "extra, radius, message",
    [
        ("", "-0.01", "radius must be a positive"),
        ('objective = "j9"', "0.03", "objective must be one of"),
        ('model = "half"', "0.03", "model must be"),
        ("n_z = 2.5", "0.03", "n_z must be a whole number"),
        ("nodes = 0", "0.03", r"nodes must be a whole number in 1 \.\.\. 200, got 0"),
        ("colour = 1", "0.03", "unknown key"),
    ],
)
def test_bad_scenarios(tmp_path, extra, radius, message):
    p = _write(tmp_path, BASE.format(extra=extra, radius=radius))
    with pytest.raises(ScenarioError, match=message) as exc:
        Scenario.load(p)
    assert str(p) in str(exc.value)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ScenarioError, match="scenario file not found"):
        Scenario.load(tmp_path / "none.toml")
    with pytest.raises(ScenarioError, match="malformed TOML"):
        Scenario.load(_write(tmp_path, "[scenario\nname="))
    with pytest.raises(ScenarioError, match=r"\[object\] section is required"):
        Scenario.load(_write(tmp_path, "[scenario]\nname='x'\n"))
    with pytest.raises(ScenarioError, match="wrist_position must be 3 finite"):
        Scenario.load("tripod").replace(wrist_position=np.array([0, np.nan, 0]))


def test_initial_configuration_places_the_wrist():
    sc = Scenario.load("tripod")
    solver = Solver()
    hand = solver.hand(sc)
    q0 = sc.initial_configuration(hand)
    np.testing.assert_allclose(q0[:3], sc.wrist_position)
    np.testing.assert_allclose(hand.joint_coordinates(q0), hand.rest_posture(), atol=1e-12)


@pytest.mark.parametrize(
    "setting, message",
    [
        ('coarse_start = "no"', "coarse_start must be true or false"),
        ('tol = "tight"', "tol must be a number"),
        ("max_iter = 10.5", "max_iter must be a whole number"),
        ("bound_push = 0", "bound_push must be a positive number"),
        ("closure_length = -0.06", "closure_length must be a positive number"),
        ("warm_mu = 1e-9", "unknown key"),
        ('warm_central = "yes"', "warm_central must be true or false"),
    ],
)
def test_bad_solver_settings(tmp_path, setting, message):
    text = BASE.format(extra="", radius="0.03") + f"\n[solver]\n{setting}\n"
    with pytest.raises(ScenarioError, match=message):
        Scenario.load(_write(tmp_path, text))


def test_solver_settings_are_read():
    opts = settings_from(SolverOptions, {"tol": 1, "coarse_start": False}, "[solver]")
    assert opts.tol == 1.0 and isinstance(opts.tol, float) and opts.coarse_start is False


def test_settings_are_typed_values():
    sc = Scenario.load("tripod").replace(objective="J1 + J2")
    assert sc.objective is Objective.J1_J2 and sc.model is HandModel.SYNERGY
    assert sc.posture is Posture.MEAN and sc.non_penetration is Planes.OFF
    assert sc.replace(model="full").model is HandModel.FULL
    # a scenario made in code is checked as one read from a file
    made = Scenario(name="x", hand="hand", contacts=["thumb"], object=SPHERE, objective="j1")
    assert made.objective is Objective.J1 and isinstance(made.object, ObjectSpec)
    with pytest.raises(ScenarioError, match="non_penetration must be one of"):
        Scenario(name="x", hand="hand", contacts=["thumb"], object=SPHERE, non_penetration="on")
    with pytest.raises(ScenarioError, match="n_z must be a whole number >= 1, got 0"):
        Scenario.load("tripod").replace(n_z=0)


def test_the_object_is_made_once():
    sc = Scenario.load("tripod")
    assert sc.make_object() is sc.make_object() is sc.object.shape
    assert sc.replace(nodes=2).object.to_dict() == sc.object.to_dict()
    moved = sc.replace(object=SPHERE)
    assert moved.make_object().radius == 0.02 and sc.make_object().radius == 0.03
    assert moved.to_dict()["object"] == {"type": "sphere", "radius": 0.02, "position": [0, 0, 0]}


def test_to_dict_is_json_data_as_before():
    d = Scenario.load("tripod").to_dict()
    assert json.loads(json.dumps(d)) == d
    assert all(type(d[k]) is str for k in ("objective", "model", "posture", "non_penetration"))
    assert (
        list(d)
        == (
            "name hand contacts object objective model n_z nodes wrist_position wrist_rpy "
            "posture non_penetration"
        ).split()
    )


def test_a_hand_given_by_its_spec_names_its_default_basis(monkeypatch):
    # the scenario's spec belongs to the URDF; a hand given as a spec file is its own spec
    monkeypatch.delenv("PINGRASP_SYNERGIES", raising=False)
    spec = resolve_hand_path("hand").with_suffix(".toml")
    sc = Scenario.load("tripod").replace(hand=str(spec), spec=str(spec))
    assert sc.hand_source() == str(spec)
    assert sc.synergy_source() == default_synergy_path("hand")


# -- input a solve must not take silently (issue 14) ---------------------------------------------


@pytest.mark.parametrize(
    "contacts, message",
    [
        (["thumb", "index", "index"], r"contacts: 'index' is named twice \(contacts = \["),
        (
            ["thumb", "index", "index_distal"],
            r"contacts: 'index' and 'index_distal' are the same link 'index_distal'",
        ),
        ("thumb", r"contacts must be a list of contact roles .* got 'thumb'"),
        (["thumb", 3], r"contacts must be a list .* got \['thumb', 3\]"),
        ([], r"contacts: at least one contact is needed"),
    ],
    ids=["same-name", "role-and-its-link", "a-string", "a-number", "none"],
)
def test_contacts_are_distinct_links(contacts, message):
    with pytest.raises(ScenarioError, match=message):
        Scenario.load("tripod").replace(contacts=contacts)


def test_duplicate_contacts_in_a_file_name_the_file(tmp_path):
    p = _write(tmp_path, BASE.format(extra='contacts = ["thumb", "index", "index"]', radius=0.03))
    with pytest.raises(ScenarioError) as e:
        Scenario.load(p)
    assert str(e.value).startswith(f"{p}: contacts: 'index' is named twice")


def test_the_number_of_nodes_is_capped(tmp_path):
    from pingrasp.modes import MAX_NODES

    assert Scenario.load("tripod").replace(nodes=MAX_NODES).nodes == MAX_NODES
    p = _write(tmp_path, BASE.format(extra="nodes = 10000", radius=0.03))
    with pytest.raises(ScenarioError) as e:
        Scenario.load(p)
    msg = str(e.value)
    assert msg.startswith(f"{p}: nodes = 10000 is more time nodes than pingrasp accepts: at most")
    assert f"at most {MAX_NODES}" in msg and "\n" not in msg


@pytest.mark.parametrize(
    "text, message",
    [
        ('[initial]\nwrist_position = "x"\n', r"\[initial\] wrist_position must be 3 finite .*'x'"),
        (
            "[initial]\nwrist_rpy = [1, 2]\n",
            r"\[initial\] wrist_rpy must be 3 finite .*\[1\.0, 2\.0\]",
        ),
        ('[initial]\nwrist_rpy = ["a", 0, 0]\n', r"wrist_rpy must be 3 finite numbers"),
        ("initial = 3\n", r"\[initial\] must be a table"),
    ],
)
def test_malformed_values_are_scenario_errors(tmp_path, text, message):
    obj = '[object]\ntype = "sphere"\nradius = 0.03\n'
    p = _write(tmp_path, text + obj if text.startswith("initial") else obj + text)
    with pytest.raises(ScenarioError, match=message):
        Scenario.load(p)


def _without_ring_dip(tmp_path, zeros: bool = False) -> Path:
    """The hand's own basis without its ring_dip row (or with a row of zeros for it)."""
    own = resolve_hand_path("hand").with_suffix(".synergies.csv").read_text().splitlines()
    p = tmp_path / ("zero.csv" if zeros else "nineteen.csv")
    lines = []
    for line in own:
        if line.startswith("ring_dip,"):
            if not zeros:
                continue
            line = ",".join(["ring_dip"] + ["0"] * (line.count(",")))
        lines.append(line)
    p.write_text("\n".join(lines) + "\n")
    return p


def test_a_matrix_missing_a_hand_joint_is_an_error(tmp_path):
    sc = Scenario.load("tripod").replace(synergy_file=str(_without_ring_dip(tmp_path)))
    hand = sc.load_hand()
    with pytest.raises(SynergyError) as e:
        sc.load_synergies(hand)
    msg = str(e.value)
    assert msg.startswith(f"{tmp_path / 'nineteen.csv'}: the synergy matrix has no row for hand")
    assert "joint(s) ring_dip; a basis of the hand's own joints needs a row for each" in msg
    # a row of zeros says so on purpose: the joint is held still
    zero = sc.replace(synergy_file=str(_without_ring_dip(tmp_path, zeros=True)))
    syn = zero.load_synergies(hand)
    assert syn.missing == [] and np.all(syn.S[hand.v_index("ring_dip")] == 0)


def test_santello_with_nineteen_rows_is_an_error(tmp_path, santello_csv):
    rows = santello_csv.read_text().splitlines()
    p = tmp_path / "santello19.csv"
    p.write_text("\n".join(r for r in rows if not r.startswith("ring_dip_flexion,")) + "\n")
    sc = Scenario.load("tripod").replace(synergy_file=str(p))
    with pytest.raises(SynergyError) as e:
        Solver().solve(sc)  # refused before the NLP is built
    msg = str(e.value)
    assert "no row for hand joint(s) ring_dip (reads 'ring_dip_flexion')" in msg
    assert "[synergy_map]" in msg and "hand.toml" in msg and "\n" not in msg


@pytest.mark.parametrize(
    "setting, message",
    [
        ("residual = -0.1", r"\[bounds\] residual must be a number >= 0, got -0.1"),
        ('residual = "some"', r"\[bounds\] residual must be a number"),
        ("synergy = 0", r"\[bounds\] synergy must be a positive number"),
    ],
)
def test_bad_bounds(tmp_path, setting, message):
    text = BASE.format(extra="", radius="0.03") + f"\n[bounds]\n{setting}\n"
    with pytest.raises(ScenarioError, match=message):
        Scenario.load(_write(tmp_path, text))


def test_a_residual_is_read_may_be_zero_and_is_not_for_the_optimal_control_problem(tmp_path):
    text = BASE.format(extra="nodes = 4", radius="0.03")
    assert Scenario.load(_write(tmp_path, text + "\n[bounds]\nresidual = 0\n")).bounds.residual == 0
    sc = Scenario.load(_write(tmp_path, text + "\n[bounds]\nresidual = 0.1\n"))
    assert sc.bounds.residual == 0.1
    assert sc.bounds.residual_joints == ()  # every joint
    on = 'residual = 0.1\nresidual_joints = ["thumb_*", "index_mcp_flex"]\n'
    joints = Scenario.load(_write(tmp_path, text + "\n[bounds]\n" + on)).bounds.residual_joints
    assert joints == ("thumb_*", "index_mcp_flex")
    for bad, message in (
        ('residual = 0.1\nresidual_joints = "thumb_*"\n', "must be a list of joint names"),
        ('residual_joints = ["thumb_*"]\n', "names .* but residual is 0.0: give residual > 0"),
        ('residual = "x"\nresidual_joints = ["thumb_*"]\n', "names .* but residual is 'x'"),
    ):
        with pytest.raises(ScenarioError, match=r"\[bounds\] residual_joints " + message):
            Scenario.load(_write(tmp_path, text + "\n[bounds]\n" + bad))
    with pytest.raises(ScenarioError, match=r"dynamics = true is not available with \[bounds\]"):
        sc.replace(dynamics=True)
