"""Synergy matrices: reading (CSV, NPY, NPZ, SynGrasp .mat), resolution, errors, hand maps."""

from __future__ import annotations

import copy
import os
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from pingrasp.exceptions import PingraspError, SynergyError
from pingrasp.model.hand import Hand, HandSpec, SynergyLink, resolve_hand_path
from pingrasp.synergies import (
    ENV_VAR,
    SYNGRASP_JOINTS,
    MappedSynergies,
    SynergyBasis,
    find_synergies,
    load_csv,
    load_mat,
    load_npy,
    load_npz,
    load_synergies,
    map_onto_hand,
    read_synergies,
    save_synergies,
)

CSV_NAME = "santello_synergies.csv"


def _shared_csv() -> Path | None:
    default = Path(__file__).resolve().parents[1].parent / "shared" / "data" / CSV_NAME
    if default.is_file():
        return default
    env = os.environ.get("PINGRASP_SHARED")
    if env:
        for cand in (Path(env) / CSV_NAME, Path(env) / "data" / CSV_NAME):
            if cand.is_file():
                return cand
    return None


SHARED_CSV = _shared_csv()
needs_shared = pytest.mark.skipif(
    SHARED_CSV is None, reason=f"shared data ({CSV_NAME}) not found; set PINGRASP_SHARED"
)


@pytest.fixture(scope="module")
def santello() -> SynergyBasis:
    if SHARED_CSV is None:
        pytest.skip(f"shared data ({CSV_NAME}) not found; set PINGRASP_SHARED")
    return load_csv(SHARED_CSV)


@pytest.fixture
def synthetic() -> SynergyBasis:
    rng = np.random.default_rng(7)
    q, _ = np.linalg.qr(rng.standard_normal((20, 15)))
    return SynergyBasis(
        list(SYNGRASP_JOINTS),
        rng.uniform(-1, 1, 20),
        q,
        np.linspace(3.0, 0.1, 15),
        "synthetic",
    )


@pytest.fixture(scope="module")
def hands() -> dict[str, Hand]:
    return {"hand": Hand("hand"), "paradigmatic": Hand("paradigmatic")}


@pytest.fixture(autouse=True)
def _no_env(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)


def _same(a: SynergyBasis, b: SynergyBasis, variance: bool = True) -> None:
    assert a.joint_names == b.joint_names
    np.testing.assert_array_equal(a.mean, b.mean)
    np.testing.assert_array_equal(a.components, b.components)
    if variance:
        if a.variance is None:
            assert b.variance is None
        else:
            np.testing.assert_array_equal(a.variance, b.variance)


# -- the shared data ------------------------------------------------------------------------------


def test_shared_csv_shape_and_structure(santello):
    S, names = santello.components, santello.joint_names
    assert S.shape == (20, 15) and santello.mean.shape == (20,)
    assert santello.n_components == 15 and santello.variance is None
    assert names == list(SYNGRASP_JOINTS)  # the CSV rows are SynGrasp's joint order
    r = santello.row("middle_mcp_abduction")
    assert np.all(S[r] == 0) and santello.mean[r] == 0
    for f in ("index", "middle", "ring", "little"):
        pip, dip = santello.row(f"{f}_pip_flexion"), santello.row(f"{f}_dip_flexion")
        np.testing.assert_allclose(S[dip], 2 / 3 * S[pip], rtol=0, atol=1e-12)
        assert abs(santello.mean[dip] - 2 / 3 * santello.mean[pip]) < 1e-12


def test_shared_csv_orthonormality_as_measured(santello):
    S, names = santello.components, santello.joint_names
    G = S.T @ S
    # Not orthonormal on the 20 joints: the copied DIP rows, the zero row and the
    # absolute little-finger abduction stretch the columns (max |S^T S - I| = 0.62).
    assert 0.5 < np.abs(G - np.eye(15)).max() < 0.7
    sv = np.linalg.svd(S, compute_uv=False)
    phi = (1 + 5**0.5) / 2
    np.testing.assert_allclose(sv[[0, -1]], [phi, 1 / phi], atol=1e-9)
    np.testing.assert_allclose(sv[1:5], np.sqrt(13 / 9), atol=1e-9)  # 1 + (2/3)^2: DIP = 2/3 PIP
    np.testing.assert_allclose(sv[5:14], 1.0, atol=1e-9)
    # S = T V with V (15 x 15) orthogonal: the 15 independent rows (no DIP, no middle
    # abduction), little abduction taken relative to ring abduction, are orthonormal.
    keep = [i for i, n in enumerate(names) if "dip" not in n and n != "middle_mcp_abduction"]
    V = S[keep].copy()
    kept = [names[i] for i in keep]
    V[kept.index("little_mcp_abduction")] -= V[kept.index("ring_mcp_abduction")]
    np.testing.assert_allclose(V.T @ V, np.eye(15), atol=1e-12)
    np.testing.assert_allclose(V @ V.T, np.eye(15), atol=1e-12)


def test_posture_and_select(santello):
    np.testing.assert_array_equal(santello.posture(np.zeros(3)), santello.mean)
    z = np.array([0.5, -0.2])
    np.testing.assert_allclose(santello.posture(z), santello.mean + santello.select(2) @ z)
    assert santello.select(15).shape == (20, 15) and santello.select(1).shape == (20, 1)
    with pytest.raises(SynergyError, match="1..15"):
        santello.posture(np.zeros(16))


@pytest.mark.parametrize("n_z", [0, 16, -1])
def test_select_bounds(santello, n_z):
    with pytest.raises(SynergyError) as e:
        santello.select(n_z)
    msg = str(e.value)
    assert f"n_z = {n_z}" in msg and "1..15" in msg and CSV_NAME in msg
    assert isinstance(e.value, PingraspError)


def test_select_rejects_non_integers(synthetic):
    for bad in (2.0, "3", True):
        with pytest.raises(SynergyError, match="integer"):
            synthetic.select(bad)
    assert synthetic.select(np.int64(4)).shape == (20, 4)


# -- round trips ----------------------------------------------------------------------------------


@needs_shared
def test_round_trip_csv_of_shared_data(santello, tmp_path):
    out = save_synergies(santello, tmp_path / "copy.csv")
    _same(santello, load_csv(out))
    # and the written file holds the same numbers as the original, cell by cell
    orig = [line.split(",") for line in SHARED_CSV.read_text().split()]
    back = [line.split(",") for line in out.read_text().split()]
    assert len(orig) == len(back)
    for a, b in zip(orig[1:], back[1:], strict=True):
        assert a[0] == b[0] and [float(x) for x in a[1:]] == [float(x) for x in b[1:]]


def test_round_trip_csv(synthetic, tmp_path):
    _same(synthetic, read_synergies(save_synergies(synthetic, tmp_path / "s.csv")), False)


def test_round_trip_npz(synthetic, tmp_path):
    back = read_synergies(save_synergies(synthetic, tmp_path / "s.npz"))
    _same(synthetic, back)
    synthetic.variance = None
    _same(synthetic, read_synergies(save_synergies(synthetic, tmp_path / "nov.npz")))


def test_round_trip_npy_sidecar_and_argument(synthetic, tmp_path):
    path = save_synergies(synthetic, tmp_path / "s.npy")
    assert (tmp_path / "s.joints.txt").is_file()
    _same(synthetic, read_synergies(path), False)
    bare = tmp_path / "bare.npy"
    np.save(bare, np.column_stack([synthetic.mean, synthetic.components]))
    with pytest.raises(SynergyError, match=r"bare\.joints\.txt.*joint_names="):
        load_npy(bare)
    _same(synthetic, load_npy(bare, joint_names=list(SYNGRASP_JOINTS)), False)
    with pytest.raises(SynergyError, match="3 joint names, but the matrix has 20 rows"):
        load_npy(bare, joint_names=["a", "b", "c"])


@pytest.mark.parametrize("qm_shape", [(20, 1), (1, 20)])
def test_round_trip_mat(synthetic, tmp_path, qm_shape):
    scipy.io.savemat(tmp_path / "S_matrix.mat", {"S": synthetic.components})
    scipy.io.savemat(tmp_path / "qm.mat", {"qm": synthetic.mean.reshape(qm_shape)})
    for given in (tmp_path, tmp_path / "S_matrix.mat", tmp_path / "qm.mat"):
        back = read_synergies(given)
        _same(synthetic, back, False)
        assert back.joint_names == list(SYNGRASP_JOINTS)
    names = [f"j{i}" for i in range(20)]
    assert load_mat(tmp_path, joint_names=names).joint_names == names


def test_mat_other_layouts_and_errors(synthetic, tmp_path):
    one = tmp_path / "both.mat"  # a single file holding S and qm
    scipy.io.savemat(one, {"S": synthetic.components, "qm": synthetic.mean})
    _same(synthetic, read_synergies(one), False)
    sub = tmp_path / "pair"
    sub.mkdir()
    scipy.io.savemat(sub / "S.mat", {"S": synthetic.components})
    scipy.io.savemat(sub / "mean.mat", {"qm": synthetic.mean})
    _same(synthetic, load_mat(sub / "S.mat", sub / "mean.mat"), False)
    with pytest.raises(SynergyError, match=r"qm\.mat.*not found"):
        read_synergies(sub / "S.mat")
    with pytest.raises(SynergyError, match=r"no S_matrix\.mat in this folder"):
        read_synergies(sub)
    scipy.io.savemat(sub / "S_matrix.mat", {"X": synthetic.components})
    scipy.io.savemat(sub / "qm.mat", {"qm": synthetic.mean})
    with pytest.raises(SynergyError, match=r"no variable 'S'.*\['X'\]"):
        read_synergies(sub)
    scipy.io.savemat(sub / "S_matrix.mat", {"S": synthetic.components[:12]})
    with pytest.raises(SynergyError, match="qm has shape"):
        read_synergies(sub)
    scipy.io.savemat(sub / "qm.mat", {"qm": synthetic.mean[:12]})
    with pytest.raises(SynergyError, match="12 rows.*joint_names="):
        read_synergies(sub)
    assert read_synergies(sub, joint_names=[f"j{i}" for i in range(12)]).n_joints == 12


def test_npz_missing_arrays(tmp_path):
    p = tmp_path / "bad.npz"
    np.savez(p, mean=np.zeros(3))
    with pytest.raises(SynergyError, match=r"bad\.npz.*missing array.*components"):
        load_npz(p)


def test_unknown_suffix(tmp_path):
    p = tmp_path / "s.txt"
    p.write_text("x")
    with pytest.raises(SynergyError, match=r"s\.txt.*unknown synergy file format.*\.csv"):
        read_synergies(p)


# -- resolution -----------------------------------------------------------------------------------


def test_missing_matrix_message():
    assert find_synergies() is None
    with pytest.raises(SynergyError) as e:
        load_synergies()
    msg = str(e.value)
    for needle in (
        "does not ship",
        "SynGrasp",
        "SGsantelloSynergies",
        "Santello",
        "Flanders",
        "Soechting",
        "1998",
        "[qm, S] = SGsantelloSynergies",
        "save('S_matrix.mat', 'S')",
        "save('qm.mat', 'qm')",
        "scenario",
        ENV_VAR,
        "load_synergies(path)",
    ):
        assert needle in msg, needle


def test_resolution_order(synthetic, tmp_path, monkeypatch):
    a = save_synergies(synthetic, tmp_path / "a.csv")
    b = save_synergies(synthetic, tmp_path / "b.npz")
    c = save_synergies(synthetic, tmp_path / "c.npy")
    monkeypatch.setenv(ENV_VAR, str(c))
    assert find_synergies() == c
    assert load_synergies().source == str(c)
    assert find_synergies(scenario_value=b) == b
    assert find_synergies(scenario_value="") == c  # an empty scenario value is not given
    assert load_synergies(scenario_value=str(b)).source == str(b)
    assert find_synergies(a, scenario_value=b) == a
    assert load_synergies(a, scenario_value=b).source == str(a)
    monkeypatch.setenv(ENV_VAR, "")
    assert find_synergies() is None


def test_nonexistent_paths(tmp_path, monkeypatch):
    gone = tmp_path / "nowhere" / "S.csv"
    with pytest.raises(SynergyError, match=r"nowhere/S\.csv.*path given"):
        load_synergies(gone)
    with pytest.raises(SynergyError, match=r"nowhere/S\.csv.*scenario"):
        find_synergies(scenario_value=gone)
    monkeypatch.setenv(ENV_VAR, str(gone))
    with pytest.raises(SynergyError, match=rf"nowhere/S\.csv.*{ENV_VAR}"):
        find_synergies()
    with pytest.raises(SynergyError, match="empty path"):
        load_synergies("")
    with pytest.raises(SynergyError, match="not found"):
        read_synergies(gone)


# -- malformed CSVs -------------------------------------------------------------------------------

GOOD = "joint,mean_rad,pc1,pc2\na,0.1,1.0,0.0\nb,0.2,0.0,1.0\n"


def test_csv_tolerates_whitespace_comments_and_no_header(tmp_path):
    p = tmp_path / "ws.csv"
    p.write_text("# a comment\n  joint , mean_rad , pc1 , pc2 \n\n  a , 0.1 ,1.0, 0.0\nb,0.2,0,1\n")
    basis = load_csv(p)
    assert basis.joint_names == ["a", "b"]
    np.testing.assert_array_equal(basis.components, np.eye(2))
    p.write_text("a,0.1,1.0,0.0\nb,0.2,0.0,1.0\n")
    assert load_csv(p).joint_names == ["a", "b"]


@pytest.mark.parametrize(
    "text, pattern",
    [
        (GOOD + "c,0.3,1.0\n", r"line 4: 3 columns, but line 1 has 4 \(ragged"),
        (GOOD + "c,0.3,1.0,0.0,9\n", r"line 4: 5 columns"),
        (GOOD + "a,0.3,1.0,0.0\n", r"line 4, column 1: duplicate joint name 'a' \(first on line 2"),
        (GOOD + "c,0.3,x1,0.0\n", r"line 4, column 3 \('pc1'\): 'x1' is not a number"),
        (GOOD + "c,nan,1.0,0.0\n", r"line 4, column 2 \('mean_rad'\): 'nan' is not finite"),
        (GOOD + "c,0.3,1.0,inf\n", r"line 4, column 4 \('pc2'\): 'inf' is not finite"),
        (GOOD + "c,0.3,,0.0\n", r"line 4, column 3 \('pc1'\): empty cell"),
        (GOOD + ",0.3,1.0,0.0\n", r"line 4, column 1: empty joint name"),
        ("a,0.1,1.0,0.0\nb,0.2,oops,1\n", r"line 2, column 3: 'oops' is not a number"),
        ("0.1,1.0,0.0\n0.2,0.0,1.0\n", r"line 1, column 1: '0.1' is a number"),
        ("joint,mean_rad,pc1\n", r"no data rows"),
        ("a,0.1\n", r"line 1: 2 column\(s\)"),
    ],
    ids=[
        "short-row",
        "long-row",
        "duplicate",
        "non-numeric",
        "nan",
        "inf",
        "empty-cell",
        "empty-name",
        "non-numeric-no-header",
        "no-joint-column",
        "header-only",
        "too-few-columns",
    ],
)
def test_malformed_csv(tmp_path, text, pattern):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(SynergyError, match=pattern) as e:
        load_csv(p)
    assert str(p) in str(e.value)


def test_csv_not_text(tmp_path):
    p = tmp_path / "bin.csv"
    p.write_bytes(b"\xff\xfe\x00\x81\x00")
    with pytest.raises(SynergyError, match=r"bin\.csv.*not a text"):
        load_csv(p)


def test_basis_validation():
    with pytest.raises(SynergyError, match=r"src: duplicate joint name 'a'"):
        SynergyBasis(["a", "a"], np.zeros(2), np.eye(2), None, "src")
    with pytest.raises(SynergyError, match=r"src: mean of joint 'b' is not finite"):
        SynergyBasis(["a", "b"], [0.0, np.nan], np.eye(2), None, "src")
    with pytest.raises(SynergyError, match="src: components have shape"):
        SynergyBasis(["a", "b"], np.zeros(2), np.eye(3), None, "src")
    with pytest.raises(SynergyError, match="not ordered by decreasing variance"):
        SynergyBasis(["a", "b"], np.zeros(2), np.eye(2), [1.0, 2.0], "src")


# -- onto hands -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["hand", "paradigmatic"])
def test_identity_map_reorders_rows(santello, hands, name):
    hand = hands[name]
    m = map_onto_hand(santello, hand)
    assert isinstance(m, MappedSynergies) and m.basis is santello
    assert m.S.shape == (hand.n_joints, 15) and m.mean.shape == (hand.n_joints,)
    assert m.dropped == [] and m.unmapped == []
    expected_S = np.zeros_like(m.S)
    expected_mean = np.zeros(hand.n_joints)
    for joint, link in hand.spec.synergy_map.items():
        row = santello.row(link.synergy)
        expected_S[hand.v_index(joint)] = link.sign * santello.components[row]
        expected_mean[hand.v_index(joint)] = link.sign * santello.mean[row] + link.offset
    np.testing.assert_array_equal(m.S, expected_S)
    np.testing.assert_array_equal(m.mean, expected_mean)
    # the map's only offset: the human hand's thumb MCP (docs/model.md)
    offsets = {j: k.offset for j, k in hand.spec.synergy_map.items() if k.offset}
    assert offsets == ({"thumb_mcp": 0.35} if name == "hand" else {})
    # the hand's joint order is not the matrix's: the mapping really permutes rows
    order = [santello.row(hand.spec.synergy_map[j].synergy) for j in hand.joint_names]
    assert order != list(range(20))
    assert [hand.v_index(j) for j in hand.joint_names] == list(range(20))
    np.testing.assert_array_equal(m.S, santello.components[order])
    np.testing.assert_array_equal(m.select(5), santello.components[order, :5])
    z = np.array([0.3, -0.1, 0.2])
    shift = np.array([hand.spec.synergy_map[j].offset for j in hand.joint_names])
    np.testing.assert_allclose(m.posture(z), santello.posture(z)[order] + shift)
    with pytest.raises(SynergyError, match="1..15"):
        m.select(16)


def _hand_with(hands, synergy_map: dict[str, SynergyLink]) -> Hand:
    base = hands["hand"].spec
    spec = copy.deepcopy(base)
    spec.synergy_map = synergy_map
    assert isinstance(spec, HandSpec)
    return Hand(resolve_hand_path("hand"), spec)


def test_sign_and_offset(santello, hands):
    base = hands["hand"].spec.synergy_map
    joint = "thumb_mcp"
    changed = dict(base)
    changed[joint] = SynergyLink(base[joint].synergy, -1.0, 0.3)
    hand = _hand_with(hands, changed)
    m0 = map_onto_hand(santello, hands["hand"])
    m = map_onto_hand(santello, hand)
    j, r = hand.v_index(joint), santello.row(base[joint].synergy)
    np.testing.assert_array_equal(m.S[j], -santello.components[r])
    assert m.mean[j] == -santello.mean[r] + 0.3
    others = [i for i in range(hand.n_joints) if i != j]
    np.testing.assert_array_equal(m.S[others], m0.S[others])
    np.testing.assert_array_equal(m.mean[others], m0.mean[others])


def _frame_axis(hand: Hand, joints: np.ndarray, link: str, axis: int) -> np.ndarray:
    """Column ``axis`` of ``link``'s rotation in the palm frame at the joint coordinates."""
    import pinocchio as pin

    data = hand.model.createData()
    pin.framesForwardKinematics(hand.model, data, hand.configuration(joints))
    return data.oMf[hand.model.getFrameId(link)].rotation[:, axis]


def _degrees(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))


def test_the_thumb_cmc_map_reads_syngrasps_metacarpal(santello, hands):
    # At the mapped Santello mean, the human hand's thumb metacarpal (its bone, +y, and
    # its MCP axis, -x) lies where the paradigmatic hand's does (thumb_link2: bone +x,
    # joint 3 about +z), the nino's 10 deg tilt apart; flipping the sign of either CMC
    # angle turns one of them round (docs/model.md, "The thumb CMC map").
    para, human = hands["paradigmatic"], hands["hand"]
    q_para = map_onto_hand(santello, para).mean
    bone_ref = _frame_axis(para, q_para, "thumb_link2", 0)
    mcp_ref = _frame_axis(para, q_para, "thumb_link2", 2)
    mean = map_onto_hand(santello, human).mean
    cmc = [human.v_index("thumb_cmc_abd"), human.v_index("thumb_cmc_flex")]
    for signs in [(1, 1), (1, -1), (-1, 1), (-1, -1)]:
        q = mean.copy()
        q[cmc] *= signs
        bone = _degrees(_frame_axis(human, q, "thumb_metacarpal", 1), bone_ref)
        mcp = _degrees(-_frame_axis(human, q, "thumb_metacarpal", 0), mcp_ref)
        if signs == (1, 1):
            assert bone < 20.0 and mcp < 20.0, (bone, mcp)
        else:
            assert max(bone, mcp) > 90.0, (signs, bone, mcp)


def test_dropped_unmapped_and_copies(santello, hands):
    base = hands["hand"].spec.synergy_map
    smap = {j: link for j, link in base.items() if not j.startswith("ring_")}
    smap["little_mcp_abd"] = SynergyLink("wrist_flexion", 1.0, 0.0)  # not in the matrix
    smap["index_dip"] = SynergyLink("index_pip_flexion", 1.0, 0.0)  # a copy of the PIP row
    hand = _hand_with(hands, smap)
    m = map_onto_hand(santello, hand, allow_missing=True)
    ring = ["ring_mcp_abd", "ring_mcp_flex", "ring_pip", "ring_dip"]
    assert sorted(m.unmapped) == sorted(ring + ["little_mcp_abd"])
    assert m.dropped == [
        "index_dip_flexion",
        "ring_mcp_abduction",
        "ring_mcp_flexion",
        "ring_pip_flexion",
        "ring_dip_flexion",
        "little_mcp_abduction",
    ]
    rest = hand.rest_posture()
    for joint in m.unmapped:
        i = hand.v_index(joint)
        assert np.all(m.S[i] == 0) and m.mean[i] == rest[i]
    pip = santello.components[santello.row("index_pip_flexion")]
    np.testing.assert_array_equal(m.S[hand.v_index("index_dip")], pip)
    np.testing.assert_array_equal(m.S[hand.v_index("index_pip")], pip)


def test_no_matching_rows(santello, hands):
    hand = _hand_with(hands, {"thumb_mcp": SynergyLink("nonsense", 1.0, 0.0)})
    with pytest.raises(SynergyError) as e:
        map_onto_hand(santello, hand)
    msg = str(e.value)
    assert "hand.toml" in msg and "no [synergy_map] entries matching" in msg
    assert "nonsense" in msg and "thumb_cmc_abduction" in msg
    with pytest.raises(SynergyError, match=r"the spec maps to: none"):
        map_onto_hand(santello, _hand_with(hands, {}))


# -- files that are not what their name says (issue 14): one SynergyError naming the file --------


def _one_line_synergy_error(read, path: Path, *fragments: str) -> str:
    with pytest.raises(SynergyError) as e:
        read(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg, msg
    for f in fragments:
        assert f in msg, msg
    return msg


@pytest.mark.parametrize(
    "name, content, fragments",
    [
        ("fake.mat", b"this is not a MATLAB file\n" * 8, ["not a readable MATLAB .mat file"]),
        ("empty.mat", b"", ["not a readable MATLAB .mat file"]),
        ("zip.npz", b"PK\x03\x04 not really a zip archive", ["not an .npz archive"]),
        ("text.npz", b"joint,mean_rad,pc1\n", ["not an .npz archive", "first bytes"]),
        ("empty.npz", b"", ["the file is empty"]),
        ("empty.npy", b"", ["the file is empty"]),
        ("text.npy", b"1 2 3\n4 5 6\n", ["not an .npy array", "first bytes"]),
        ("cut.npy", b"\x93NUMPY\x01\x00", ["not an .npy array"]),
        ("empty.csv", b"", ["the file is empty"]),
        ("comments.csv", b"# only a comment\n\n", ["the file is empty"]),
        ("utf16.csv", GOOD.encode("utf-16-le"), ["NUL byte", "not a CSV"]),
        ("random.csv", bytes(range(256)) * 4, ["not a text (UTF-8) CSV file"]),
    ],
)
def test_garbage_files_are_one_line_errors(tmp_path, name, content, fragments):
    p = tmp_path / name
    p.write_bytes(content)
    _one_line_synergy_error(read_synergies, p, *fragments)


def test_a_folder_of_garbage_mat_files(tmp_path):
    (tmp_path / "S_matrix.mat").write_bytes(b"MATLAB 5.0 MAT-file, garbage" + bytes(200))
    (tmp_path / "qm.mat").write_bytes(b"garbage")
    msg = _one_line_synergy_error(read_synergies, tmp_path, "not a readable MATLAB .mat file")
    assert "S_matrix.mat" in msg
    scipy.io.savemat(tmp_path / "S_matrix.mat", {"S": np.eye(20, 3)})
    _one_line_synergy_error(read_synergies, tmp_path, "qm.mat", "not a readable MATLAB")


def test_numpy_files_of_the_wrong_kind(tmp_path, synthetic):
    objects = tmp_path / "objects.npy"
    np.save(objects, np.array([[0.1, "a"], [0.2, "b"]], dtype=object), allow_pickle=True)
    (tmp_path / "objects.joints.txt").write_text("a\nb\n")
    _one_line_synergy_error(read_synergies, objects, "Python objects", "dtype object")
    # an .npz named .npy and an .npy named .npz
    npz = save_synergies(synthetic, tmp_path / "s.npz")
    as_npy = tmp_path / "zip.npy"
    as_npy.write_bytes(npz.read_bytes())
    _one_line_synergy_error(read_synergies, as_npy, "an .npz archive (zip), not an .npy array")
    npy = save_synergies(synthetic, tmp_path / "s.npy")
    as_npz = tmp_path / "array.npz"
    as_npz.write_bytes(npy.read_bytes())
    _one_line_synergy_error(read_synergies, as_npz, "an .npy array, not an .npz archive")
    # members of the wrong type or shape
    names = np.array(SYNGRASP_JOINTS)
    bad = tmp_path / "bad.npz"
    np.savez(bad, joint_names=names, mean=synthetic.mean, components=synthetic.components,
             variance=np.array(["big"] * 15))  # fmt: skip
    _one_line_synergy_error(read_synergies, bad, "array 'variance' of dtype <U3")
    np.savez(bad, joint_names=names, mean=synthetic.mean, components=synthetic.components,
             variance=np.ones(4))  # fmt: skip
    _one_line_synergy_error(read_synergies, bad, "variance has 4 entries, expected 15")
    np.savez(bad, joint_names=names, mean=synthetic.mean[:5], components=synthetic.components)
    _one_line_synergy_error(read_synergies, bad, "mean has shape (5,), expected (20,)")
    np.savez(bad, joint_names=names, mean=synthetic.mean, components=synthetic.components + 1j)
    _one_line_synergy_error(read_synergies, bad, "array 'components' of dtype complex128")
    np.savez(bad, joint_names=np.array([{"a": 1}], dtype=object), mean=[0.0], components=[[1.0]])
    _one_line_synergy_error(read_synergies, bad, "array 'joint_names' holds Python objects")


def test_mat_of_the_wrong_kind(tmp_path):
    p = tmp_path / "S_matrix.mat"
    scipy.io.savemat(p, {"S": np.zeros((20, 2, 2))})
    scipy.io.savemat(tmp_path / "qm.mat", {"qm": np.zeros(20)})
    _one_line_synergy_error(read_synergies, tmp_path, "S has shape (20, 2, 2)")
    scipy.io.savemat(p, {"S": np.array(["text"])})
    _one_line_synergy_error(read_synergies, tmp_path, "variable 'S' of type <U4")
    scipy.io.savemat(p, {"S": np.eye(20, 15).T})
    _one_line_synergy_error(read_synergies, tmp_path, "S has shape (15, 20)", "looks transposed")


def test_transposed_components(synthetic):
    with pytest.raises(SynergyError, match=r"expected \(20, k\) \(transposed\? the rows are"):
        SynergyBasis(synthetic.joint_names, synthetic.mean, synthetic.components.T)


# -- the CSV header ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "header, fragments",
    [
        ("joint,pc1,pc2", ["column 2: header label 'pc1' where 'mean_rad' (the mean posture)"]),
        ("joint,mean_rad,pc1,banana", ["column 4: header label 'banana' where 'pc2'"]),
        ("name,mean_rad,pc1,pc2", ["column 1: header label 'name' where 'joint'"]),
        ("joint,mean_rad,pc2,pc1", ["column 3: header label 'pc2' where 'pc1'"]),
        ("joint,mean,pc1,pc2", ["column 2: header label 'mean'", "joint, mean_rad, pc1, ..."]),
        ("joint,mean_rad,1,2", ["column 3: header label '1' where 'pc1'"]),
    ],
    ids=["no-mean", "bogus-label", "no-joint", "order", "mean-not-mean_rad", "numbers"],
)
def test_csv_header_must_name_the_columns(tmp_path, header, fragments):
    width = header.count(",") + 1
    rows = [f"{j},{', '.join(str(float(i == r)) for i in range(width - 1))}" for r, j in
            enumerate("ab")]  # fmt: skip
    p = tmp_path / "h.csv"
    p.write_text("\n".join([header, *rows]) + "\n")
    msg = _one_line_synergy_error(load_csv, p, "line 1", *fragments)
    assert header.replace(",", ", ") in msg  # the header as read


def test_csv_header_case_and_spaces_are_accepted(tmp_path):
    p = tmp_path / "h.csv"
    p.write_text(" Joint , MEAN_RAD ,PC1, pc 2\na,0.1,1,0\nb,0.2,0,1\n")
    basis = load_csv(p)
    assert basis.joint_names == ["a", "b"] and basis.mean.tolist() == [0.1, 0.2]


# -- linearly dependent components ---------------------------------------------------------------


@pytest.mark.parametrize(
    "columns, fragments",
    [
        ([[1, 0, 1], [0, 1, 0], [0, 0, 0]], ["components pc1, pc3", "linearly dependent"]),
        ([[1, 0, 0], [0, 1, 0], [0, 0, 0]], ["component pc3 (column 3 of S) is a zero column"]),
        ([[1, 0, 1], [0, 1, 2], [0, 0, 0]], ["components pc1, pc2, pc3", "rank 2 of 3"]),
        ([[1, 0, 0], [0, 1, 0]], ["3 components on 2 joints cannot be independent"]),
    ],
    ids=["duplicated", "zero", "combination", "more-than-joints"],
)
def test_dependent_components_are_named(columns, fragments):
    S = np.array(columns, dtype=float)
    names = [f"j{i}" for i in range(S.shape[0])]
    basis = SynergyBasis(names, np.zeros(len(names)), S, None, "src")  # read as given
    with pytest.raises(SynergyError) as e:
        basis.check_independent()
    msg = str(e.value)
    assert msg.startswith("src: ") and "amplitudes z are not unique" in msg
    for f in fragments:
        assert f in msg, msg


def test_a_csv_with_a_duplicated_column(tmp_path):
    p = tmp_path / "dup.csv"
    rows = ["joint,mean_rad,pc1,pc2,pc3", "a,0,1,0,0", "b,0,0,1,1", "c,0,0,0,0", "d,0,1,1,1"]
    p.write_text("\n".join(rows) + "\n")
    _one_line_synergy_error(
        lambda q: load_csv(q).check_independent(), p, "components pc2, pc3 (columns of S)"
    )


def test_a_solve_refuses_dependent_components(synthetic, hands):
    S = synthetic.components.copy()
    S[:, 6] = 0.0
    basis = SynergyBasis(synthetic.joint_names, synthetic.mean, S, None, "zero7")
    assert map_onto_hand(basis, hands["hand"], allow_missing=True).n_components == 15  # a report
    with pytest.raises(SynergyError, match=r"^zero7: component pc7 \(column 7 of S\) is a zero"):
        map_onto_hand(basis, hands["hand"], allow_missing=False)


@needs_shared
def test_the_paper_matrices_are_independent(santello):
    for name in ("hand", "paradigmatic"):
        derived = read_synergies(resolve_hand_path(name).with_suffix(".synergies.csv"))
        assert derived.n_components >= 15
        assert derived.check_independent() is derived
    assert santello.check_independent() is santello


# -- a matrix that does not cover the hand ------------------------------------------------------


def _without_rows(basis: SynergyBasis, *names: str) -> SynergyBasis:
    keep = [i for i, n in enumerate(basis.joint_names) if n not in names]
    return SynergyBasis(
        [basis.joint_names[i] for i in keep], basis.mean[keep], basis.components[keep], None, "19"
    )


def test_a_missing_row_is_an_error_unless_allowed(synthetic, hands):
    hand = hands["hand"]
    basis = _without_rows(synthetic, "ring_dip_flexion")
    with pytest.raises(SynergyError) as e:
        map_onto_hand(basis, hand, allow_missing=False)
    msg = str(e.value)
    assert msg.startswith("19: the synergy matrix has no row for hand joint(s) ring_dip "), msg
    assert "(reads 'ring_dip_flexion')" in msg and "[synergy_map]" in msg and "\n" not in msg
    assert "a row of zeros holds a joint still" in msg and "leave the joint(s) out" in msg
    m = map_onto_hand(basis, hand, allow_missing=["ring_dip"])
    assert m.missing == ["ring_dip"] and m.unmapped == ["ring_dip"]
    j = hand.v_index("ring_dip")
    assert np.all(m.S[j] == 0) and m.mean[j] == hand.rest_posture()[j]
    # the default (reports such as check-hand) lists it
    assert map_onto_hand(basis, hand, allow_missing=True).missing == ["ring_dip"]
    with pytest.raises(PingraspError, match="no joint named 'ring_dop'.*did you mean 'ring_dip'"):
        map_onto_hand(basis, hand, allow_missing=["ring_dop"])


def test_joints_outside_the_synergy_map_stay_unmapped(santello, hands):
    base = hands["hand"].spec.synergy_map
    smap = {j: link for j, link in base.items() if not j.startswith("ring_")}
    smap["little_mcp_abd"] = SynergyLink("wrist_flexion", 1.0, 0.0)  # not in the matrix
    hand = _hand_with(hands, smap)
    with pytest.raises(SynergyError, match=r"hand joint\(s\) little_mcp_abd \(reads 'wrist_"):
        map_onto_hand(santello, hand, allow_missing=False)
    m = map_onto_hand(santello, hand, allow_missing=["little_mcp_abd"])  # the ring: the spec's
    assert m.missing == ["little_mcp_abd"] and len(m.unmapped) == 5


def test_the_hands_own_basis_needs_every_joint(hands):
    hand = hands["hand"]
    own = read_synergies(resolve_hand_path("hand").with_suffix(".synergies.csv"))
    assert map_onto_hand(own, hand, allow_missing=False).missing == []
    short = _without_rows(own, "thumb_ip", "index_dip")
    with pytest.raises(SynergyError) as e:
        map_onto_hand(short, hand, allow_missing=False)
    msg = str(e.value)
    assert "hand joint(s) index_dip, thumb_ip; a basis of the hand's own joints" in msg
    # allowed, the 16 components on the 18 rows left are dependent (thumb_ip was one of the
    # 16 independent rows; the DIP rows are 2/3 of the PIP rows): named as such
    with pytest.raises(SynergyError, match="linearly dependent .rank 15 of 16 components"):
        map_onto_hand(short, hand, allow_missing=["thumb_ip", "index_dip"])
    dips = _without_rows(own, "index_dip", "ring_dip")
    assert map_onto_hand(dips, hand, allow_missing=["index_dip", "ring_dip"]).missing == [
        "index_dip",
        "ring_dip",
    ]
