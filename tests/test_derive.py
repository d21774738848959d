"""Derived synergy bases: the family, PCA, reproducibility, any hand, the shipped defaults."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from pingrasp.cli.main import main
from pingrasp.exceptions import ScenarioError, SpecError, SynergyError
from pingrasp.model.hand import Hand, HandSpec
from pingrasp.study.derive import (
    DEFAULT_FAMILY,
    Family,
    FamilyError,
    derive_synergies,
    grasp_frame,
    plan_grasps,
    principal_components,
    write_basis,
)
from pingrasp.study.scenario import Scenario
from pingrasp.study.solver import Solver
from pingrasp.synergies import (
    ENV_VAR,
    SynergyBasis,
    default_synergy_path,
    find_synergies,
    load_synergies,
    map_onto_hand,
    read_synergies,
    save_synergies,
)

REPO = Path(__file__).resolve().parents[1]
# this test's own convergence thresholds: J1 [m^2] and |J2| [-] (the paper's orders)
J1_TOL = 1e-12
J2_TOL = 1e-10
HAND_BASIS = REPO / "urdf" / "hand.synergies.csv"
PARADIGMATIC_BASIS = REPO / "urdf" / "paradigmatic.synergies.csv"

# a small family: 12 grasps of two structures, two nodes, no planes (fast)
SMALL_FAMILY = """
[family]
name = "small"
seed = 7
nodes = 2
non_penetration = "off"
standoff = [0.005, 0.015]

[[grasp]]
name = "tripod"
contacts = ["thumb", "index", "middle"]

[[grasp.object]]
type = "sphere"
count = 8
radius = [0.015, 0.035]

[[grasp]]
name = "pinch"
contacts = ["thumb", "index"]

[[grasp.object]]
type = "sphere"
count = 4
radius = [0.01, 0.02]

[[grasp]]
name = "hook"
contacts = ["hook"]

[[grasp.object]]
type = "sphere"
count = 3
radius = [0.01, 0.02]
"""

ROBOT_FAMILY = """
[family]
name = "robot"
seed = 3
nodes = 2
non_penetration = "off"
standoff = [0.0, 0.01]
lateral = 0.005

[[grasp]]
name = "tripod"
contacts = ["f1", "f2", "f3"]

[[grasp.object]]
type = "sphere"
count = 5
radius = [0.012, 0.025]

[[grasp.object]]
type = "cylinder"
count = 4
radius = [0.01, 0.02]
length = [0.06, 0.1]
spin = [-1.5, 1.5]
"""


@pytest.fixture(autouse=True)
def _no_env(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)


@pytest.fixture(scope="module")
def hand() -> Hand:
    return Hand("hand")


@pytest.fixture(scope="module")
def own_solver() -> Solver:
    """A Solver of this module's own: the session's may hold Santello's matrix for the hand
    (its cache is keyed by the scenario's synergy_file, not by $PINGRASP_SYNERGIES)."""
    return Solver()


@pytest.fixture(scope="module")
def small_family(tmp_path_factory) -> Family:
    p = tmp_path_factory.mktemp("family") / "small.toml"
    p.write_text(SMALL_FAMILY)
    return Family.load(p)


# -- a robot hand that has nothing to do with Santello's ----------------------------------------


def robot_hand(folder: Path) -> Path:
    """A three-finger gripper: 3 x 3 revolute joints, cylinder phalanges, roles f1, f2, f3.

    The fingers stand on a disc at 120 degrees and flex towards its axis; the spec
    has contact roles and a rest posture, no [synergy_map] and no coordination.
    """
    lengths, radii = (0.045, 0.035, 0.03), (0.01, 0.009, 0.008)
    links = [
        '<link name="palm"><collision><origin xyz="0 0 -0.01"/><geometry>'
        '<cylinder radius="0.06" length="0.02"/></geometry></collision></link>'
    ]
    joints = []
    for f in range(3):
        th = 2 * math.pi * f / 3
        parent = "palm"
        for k in range(3):
            name = f"f{f + 1}_link{k + 1}"
            links.append(
                f'<link name="{name}"><collision><origin xyz="0 0 {lengths[k] / 2}"/><geometry>'
                f'<cylinder radius="{radii[k]}" length="{lengths[k]}"/></geometry></collision>'
                "</link>"
            )
            if k == 0:
                c, s = 0.045 * math.cos(th), 0.045 * math.sin(th)
                origin = f'xyz="{c:.6f} {s:.6f} 0" rpy="0 0 {th:.6f}"'
            else:
                origin = f'xyz="0 0 {lengths[k - 1]}"'
            joints.append(
                f'<joint name="f{f + 1}_j{k + 1}" type="revolute"><parent link="{parent}"/>'
                f'<child link="{name}"/><origin {origin}/><axis xyz="0 -1 0"/>'
                '<limit lower="-0.3" upper="1.6" effort="1" velocity="1"/></joint>'
            )
            parent = name
    urdf = folder / "robot3.urdf"
    body = "\n".join(links + joints)
    urdf.write_text(f'<?xml version="1.0"?>\n<robot name="robot3">\n{body}\n</robot>\n')
    spec = ["[hand]", 'name = "three-finger gripper"', 'urdf = "robot3.urdf"', "", "[contacts]"]
    spec += [f'f{f + 1} = "f{f + 1}_link3"' for f in range(3)]
    spec += ["", "[posture]"] + [f"f{f + 1}_j{k + 1} = 0.15" for f in range(3) for k in range(3)]
    (folder / "robot3.toml").write_text("\n".join(spec) + "\n")
    return urdf


# -- the family -----------------------------------------------------------------------------------


def test_builtin_family_has_enough_grasps_of_every_kind():
    fam = Family.load()
    assert fam.path == DEFAULT_FAMILY and fam.sha256
    assert fam.n_grasps >= 50
    kinds = {o.type for g in fam.grasps for o in g.objects}
    assert kinds == {"sphere", "cylinder", "box", "capsule"}
    assert [g.contacts for g in fam.grasps][:2] == [
        ("thumb", "index"),
        ("thumb", "index", "middle"),
    ]


@pytest.mark.parametrize(
    "text, pattern",
    [
        ("[family]\nname='x'\n", "no \\[\\[grasp\\]\\]"),
        ("[family]\nbogus=1\n[[grasp]]\ncontacts=['a']\n", "unknown key.*bogus"),
        ("[[grasp]]\ncontacts=['a']\n[[grasp.object]]\ntype='cone'\n", "type must be one of"),
        ("[[grasp]]\ncontacts=['a']\n[[grasp.object]]\ntype='sphere'\n", "needs radius"),
        ("[[grasp]]\ncontacts=['a']\n[[grasp.object]]\ntype='sphere'\nradius=[2,1]\n", "low <="),
        ("[[grasp]]\ncontacts=[]\n", "contacts must be a list"),
        (
            "[family]\nnon_penetration='some'\n[[grasp]]\ncontacts=['a']\n"
            "[[grasp.object]]\ntype='sphere'\nradius=0.01\n",
            "non_penetration must be one of",
        ),
    ],
)
def test_family_errors(tmp_path, text, pattern):
    p = tmp_path / "f.toml"
    p.write_text(text)
    with pytest.raises(FamilyError, match=pattern):
        Family.load(p)


def test_plan_is_seeded_and_skips_missing_roles(hand, small_family):
    a, skipped = plan_grasps(hand, small_family)
    b, _ = plan_grasps(hand, small_family)
    c, _ = plan_grasps(hand, small_family, seed=8)
    assert [g.object for g in a] == [g.object for g in b]
    assert [g.object for g in a] != [g.object for g in c]
    assert len(a) == 12 and skipped == [{"grasp": "hook", "missing_roles": ["hook"]}]
    for g in a:
        lo, hi = (0.015, 0.035) if g.grasp == "tripod" else (0.01, 0.02)
        assert lo <= g.object["radius"] <= hi


def test_grasp_frame_faces_the_palm(hand, tmp_path):
    # the human hand's palm faces -z of its wrist frame and its fingers point along +y
    fr = grasp_frame(hand, ["thumb", "index", "middle"])
    assert fr.approach[2] < -0.5 and abs(np.linalg.norm(fr.approach) - 1) < 1e-12
    np.testing.assert_allclose(np.cross(fr.approach, fr.across), fr.normal, atol=1e-12)
    assert abs(fr.across[0]) > 0.9  # across the palm
    # the gripper closes towards its disc (-z), whatever its joint names
    robot = Hand(robot_hand(tmp_path))
    fr = grasp_frame(robot, ["f1", "f2", "f3"])
    np.testing.assert_allclose(fr.approach, [0, 0, -1], atol=1e-6)


# -- principal components -------------------------------------------------------------------------


def test_pca_of_synthetic_postures():
    rng = np.random.default_rng(1)
    n, m = 6, 400
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    sd = np.array([0.8, 0.4, 0.2, 0.1, 0.0, 0.0])  # rank 4
    mean = rng.uniform(-1, 1, n)
    Z = rng.standard_normal((m, n)) * sd
    X = mean + Z @ V.T
    names = [f"j{i}" for i in range(n)]
    basis, info = principal_components(X, names)
    assert basis.n_components == info["rank"] == 4
    np.testing.assert_allclose(basis.mean, X.mean(axis=0), atol=1e-14)
    np.testing.assert_allclose(basis.components.T @ basis.components, np.eye(4), atol=1e-12)
    # the variances are the eigenvalues of the sample covariance
    evals = np.sort(np.linalg.eigvalsh(np.cov(X.T)))[::-1]
    np.testing.assert_allclose(basis.variance, evals[:4], rtol=1e-10)
    assert np.all(np.diff(basis.variance) < 0)
    assert abs(sum(info["explained"]) - 1) < 1e-12
    # the components span the generating directions, ordered by variance
    for j in range(4):
        assert abs(abs(basis.components[:, j] @ V[:, j]) - 1) < 0.05
        k = np.argmax(np.abs(basis.components[:, j]))
        assert basis.components[k, j] > 0  # sign convention
    # a coupled joint (j5 = 2/3 j4) takes no component of its own
    X2 = X.copy()
    X2[:, 5] = 2 / 3 * X2[:, 4]
    b2, _ = principal_components(X2, names)
    assert b2.n_components == 4
    np.testing.assert_allclose(b2.components[5], 2 / 3 * b2.components[4], atol=1e-12)
    with pytest.raises(SynergyError, match=">= 2 postures"):
        principal_components(X[:1], names)


# -- derivation: reproducible, any hand ------------------------------------------------------


def _files(folder: Path) -> tuple[bytes, bytes]:
    return (folder / "b.csv").read_bytes(), (folder / "b.json").read_bytes()


def test_derivation_is_reproducible_and_independent_of_jobs(hand, small_family, tmp_path):
    seen = []
    b1, r1 = derive_synergies(hand, small_family, progress=lambda d, t, o: seen.append((d, t)))
    b2, r2 = derive_synergies(hand, small_family, jobs=2)
    assert seen[-1] == (12, 12) and len(seen) == 12
    assert r1.converged >= 10, [o["status"] for o in r1.outcomes]
    assert b1.joint_names == hand.joint_names
    for k, (b, r) in enumerate([(b1, r1), (b2, r2)]):
        write_basis(hand, b, r, tmp_path / str(k) / "b.csv", "pingrasp synergies derive (test)")
    assert _files(tmp_path / "0") == _files(tmp_path / "1")
    # the file is a basis the loader reads, on the hand's own joints (identity map)
    basis = read_synergies(tmp_path / "0" / "b.csv")
    np.testing.assert_array_equal(basis.components, b1.components)
    mapped = map_onto_hand(basis, hand)
    assert mapped.unmapped == [] and mapped.dropped == []
    np.testing.assert_array_equal(mapped.S, b1.components)
    side = json.loads((tmp_path / "0" / "b.json").read_text())
    assert side["seed"] == 7 and side["family_sha256"] == small_family.sha256
    assert side["grasps_converged"] == r1.converged and side["skipped_grasp_types"]
    assert len(side["variance_rad2"]) == b1.n_components
    # DIP = 2/3 PIP holds in every component, so the basis has at most 16 of 20
    assert b1.n_components <= min(r1.converged - 1, 16)


def test_any_hand_robot_gripper(tmp_path):
    urdf = robot_hand(tmp_path)
    (tmp_path / "family.toml").write_text(ROBOT_FAMILY)
    robot = Hand(urdf)
    basis, report = derive_synergies(robot, tmp_path / "family.toml")
    assert report.converged >= 7, [o["status"] for o in report.outcomes]
    assert basis.joint_names == robot.joint_names and basis.n_joints == 9
    out, _ = write_basis(robot, basis, report, tmp_path / "robot3.synergies.csv", "test")
    # a tripod-like grasp of a sphere with the derived basis, 3 synergies
    g = next(p for p in report.planned if p.object["type"] == "sphere")
    sc = Scenario(
        name="robot-tripod", hand=str(urdf), contacts=["f1", "f2", "f3"], object=g.object,
        n_z=3, nodes=3, synergy_file=str(out), non_penetration="off", posture="mean",
    )  # fmt: skip
    sc.validate()
    r = Solver().solve(sc)
    assert r.converged, (r.status, r.J1, r.J2)
    assert r.J1 <= J1_TOL and abs(r.J2) <= J2_TOL


def test_cli_derive(tmp_path, capsys):
    urdf = robot_hand(tmp_path)
    (tmp_path / "family.toml").write_text(ROBOT_FAMILY.replace("count = 4", "count = 0"))
    out = tmp_path / "b.csv"
    argv = ["synergies", "derive", "--hand", str(urdf), "--out", str(out)]
    assert main([*argv, "--family", str(tmp_path / "family.toml"), "--seed", "5"]) == 0
    text = capsys.readouterr().out
    assert "tripod" in text and "of   5 grasps converged" in text and f"wrote {out}" in text
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["seed"] == 5 and "--seed 5" in side["command"] and "--jobs" not in side["command"]
    assert main(["synergies", "derive", "--hand", str(urdf), "--out", str(tmp_path / "b.txt")]) == 2
    assert ".csv" in capsys.readouterr().err


# -- the default basis: resolution order -------------------------------------------------------


def _spec_with_default(tmp_path: Path, default: str | None) -> Path:
    text = (REPO / "urdf" / "hand.toml").read_text()
    text = text.replace('urdf = "hand.urdf"', f'urdf = "{REPO / "urdf" / "hand.urdf"}"')
    text = re.sub(r"\[synergies\]\s*\ndefault\s*=.*\n", "", text)
    if default is not None:
        text += f'\n[synergies]\ndefault = "{default}"\n'
    p = tmp_path / "h.toml"
    p.write_text(text)
    return p


def test_resolution_order(tmp_path, monkeypatch):
    basis = SynergyBasis(["a", "b"], [0, 0], [[1], [0]], None, "x")
    files = {k: save_synergies(basis, tmp_path / f"{k}.csv") for k in ("path", "sc", "env", "dflt")}
    spec = _spec_with_default(tmp_path, "dflt.csv")
    monkeypatch.setenv(ENV_VAR, str(files["env"]))
    assert find_synergies(files["path"], files["sc"], hand=spec) == files["path"]
    assert find_synergies(None, files["sc"], hand=spec) == files["sc"]
    assert find_synergies(None, None, hand=spec) == files["env"]
    monkeypatch.delenv(ENV_VAR)
    assert find_synergies(None, None, hand=spec) == files["dflt"]
    assert find_synergies(None, None, hand=HandSpec.load(spec)) == files["dflt"]
    assert find_synergies() is None  # the old call: no hand, no default
    # a hand whose spec names no default: nothing found, the clear error as before
    bare = _spec_with_default(tmp_path, None)
    assert default_synergy_path(bare) is None and find_synergies(hand=bare) is None
    with pytest.raises(SynergyError, match="no synergy matrix given.*SGsantelloSynergies"):
        load_synergies(hand=bare)
    # a default that is not there says so, naming the spec
    gone = _spec_with_default(tmp_path, "gone.csv")
    with pytest.raises(SynergyError, match=r"gone\.csv.*default synergy basis.*h\.toml"):
        find_synergies(hand=gone)
    with pytest.raises(SpecError, match=r"\[synergies\] unknown key"):
        HandSpec.from_dict({"synergies": {"defaults": "x"}})


def test_shipped_defaults(hand):
    for name, path in (("hand", HAND_BASIS), ("paradigmatic", PARADIGMATIC_BASIS)):
        h = hand if name == "hand" else Hand(name)
        assert default_synergy_path(h).resolve() == path
        assert find_synergies(hand=name).resolve() == path
        basis = load_synergies(hand=h)
        assert basis.joint_names == h.joint_names
        side = json.loads(path.with_suffix(".json").read_text())
        assert side["grasps_converged"] >= 50 and side["components"] == basis.n_components
        assert basis.n_components <= 16  # four DIP = 2/3 PIP couplings on 20 joints
        assert side["cumulative"][-1] > 0.999999
        assert "pingrasp synergies derive" in side["command"]
        mapped = map_onto_hand(basis, h)
        assert np.all(mapped.mean >= h.lower - 1e-9) and np.all(mapped.mean <= h.upper + 1e-9)


@pytest.mark.parametrize("n_z", [15, 5, 3])
def test_tripod_on_the_default_basis(own_solver, n_z):
    sc = Scenario.load("tripod").replace(n_z=n_z)  # names no synergy file
    r = own_solver.solve(sc)
    assert own_solver.synergies(sc, own_solver.hand(sc)).basis.source.endswith(HAND_BASIS.name)
    assert r.model == "synergy" and r.n_z == n_z
    assert r.converged and r.J1 <= J1_TOL and abs(r.J2) <= J2_TOL, (r.status, r.J1, r.J2)


def test_n_z_beyond_the_rank_is_a_clear_error(own_solver):
    k = read_synergies(HAND_BASIS).n_components
    with pytest.raises(ScenarioError, match=f"n_z must be in 1 ... {k}"):
        own_solver.solve(Scenario.load("tripod").replace(n_z=k + 1))


def test_cli_solve_and_sweep_use_the_default_basis(capsys, tmp_path):
    assert main(["solve", "tripod", "--synergies", "3", "--out", str(tmp_path / "s")]) == 0
    assert "converged        yes" in capsys.readouterr().out
    argv = ["sweep", "--grasps", "tripod", "--n-z", "3", "--objectives", "j1", "--no-full"]
    assert main([*argv, "--out", str(tmp_path / "w")]) == 0
    assert "1 converged" in capsys.readouterr().out
    row = json.loads((tmp_path / "w" / "rows" / "tripod__synergy__nz3__j1.json").read_text())
    assert row["settings"]["synergy_file"].endswith(HAND_BASIS.name)
