"""Hand and HandSpec: loading the two hands, parsing specs, postures, and bad input."""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pingrasp.exceptions import (
    ContactGeometryError,
    HandFileError,
    JointNotFound,
    LinkNotFound,
    PingraspError,
    SpecError,
    UnsupportedJointError,
)
from pingrasp.model.hand import Hand, HandSpec, Pad, RatioCoupling, SynergyLink, load_hand

REPO = Path(__file__).resolve().parents[1]
URDF_DIR = REPO / "urdf"
HANDS = ("hand", "paradigmatic")
FINGERS = ("thumb", "index", "middle", "ring", "little")
# the anatomical joint names of the synergy matrix (shared/data/santello_synergies.csv)
SYNERGY_JOINTS = [
    f"{f}_{j}"
    for f, joints in [
        ("thumb", ("cmc_abduction", "cmc_flexion", "mcp_flexion", "ip_flexion")),
        *[(f, ("mcp_abduction", "mcp_flexion", "pip_flexion", "dip_flexion")) for f in FINGERS[1:]],
    ]
    for j in joints
]


@pytest.fixture(scope="module", params=HANDS)
def hand(request) -> Hand:
    return load_hand(request.param)


def _rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def _random_joints(h: Hand, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(h.lower, h.upper)


def _random_wrist(rng: np.random.Generator) -> pin.SE3:
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    return pin.XYZQUATToSE3(np.concatenate([rng.uniform(-0.5, 0.5, 3), quat]))


# -- loading the two hands ----------------------------------------------------------------


def test_dimensions(hand):
    assert hand.model.nq == 27
    assert hand.model.nv == 26
    assert hand.n_joints == 20
    assert len(hand.joint_names) == 20
    assert hand.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert hand.lower.shape == hand.upper.shape == (20,)
    assert np.all(hand.lower < hand.upper)


def _urdf_collision(urdf: Path, link: str) -> tuple[float, float, pin.SE3]:
    """(radius, half length, pose in the link) of a link's cylinder, read from the XML itself."""
    el = ET.parse(urdf).getroot().find(f"link[@name='{link}']/collision")
    cyl = el.find("geometry/cylinder")
    origin = el.find("origin")
    xyz = np.array([float(x) for x in origin.get("xyz").split()])
    rpy = [float(x) for x in origin.get("rpy").split()]
    pose = pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)
    return float(cyl.get("radius")), float(cyl.get("length")) / 2, pose


@pytest.mark.parametrize("role", ["thumb", "index", "middle"])
def test_contact_surfaces_are_the_urdf_cylinders(hand, role):
    s = hand.contact_surfaces[role]
    assert s.role == role
    assert s.link == hand.spec.contacts[role]
    assert s.kind == "cylinder"
    assert hand.model.frames[s.frame_id].name == s.link
    radius, half, pose = _urdf_collision(hand.urdf_path, s.link)
    assert s.radius == radius
    assert s.half_length == pytest.approx(half, abs=1e-15)
    np.testing.assert_allclose(s.placement, pose.homogeneous, atol=1e-15)
    assert hand.surface(role) is s
    assert hand.surface(s.link) is s


def test_contact_roles_and_link_names(hand):
    links = hand.contact_links(["thumb", "index", hand.link_names[0]])
    assert links == [hand.spec.contacts["thumb"], hand.spec.contacts["index"], hand.link_names[0]]
    with pytest.raises(LinkNotFound, match="'pinky'"):
        hand.contact_links(["pinky"])


def test_human_hand_contact_links():
    h = load_hand("hand")
    links = {r: s.link for r, s in h.contact_surfaces.items()}
    assert {r: links[r] for r in FINGERS} == {f: f"{f}_distal" for f in FINGERS}
    # and the palm and the other phalanges, each role its link
    assert links["palm"] == "palm" and h.contact_surfaces["palm"].kind == "box_face"
    segments = ("thumb_proximal", "index_proximal", "index_middle", "middle_proximal",
                "middle_middle", "ring_proximal", "ring_middle", "little_proximal",
                "little_middle")  # fmt: skip
    assert all(links[r] == r for r in segments) and len(links) == 15
    # index distal: 0.097 hand lengths (Buchholz et al.) of a 0.19 m hand, radius 7 mm
    s = h.contact_surfaces["index"]
    assert s.radius == 0.007
    assert s.half_length == pytest.approx(0.097 * 0.19 / 2, abs=1e-15)


# -- the spec -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", HANDS)
def test_spec_parsing(name):
    spec = HandSpec.load(URDF_DIR / f"{name}.toml")
    assert spec.path == URDF_DIR / f"{name}.toml"
    assert spec.urdf == URDF_DIR / f"{name}.urdf"
    assert spec.name
    assert list(spec.contacts)[:5] == list(FINGERS)
    assert len(spec.synergy_map) == 20
    # the hand's joints read the synergy joints one to one, in the matrix's order
    assert [s.synergy for s in spec.synergy_map.values()] == SYNERGY_JOINTS
    # identity but for the human hand's thumb MCP offset (the glove's zero; docs/model.md)
    offset = {"thumb_mcp": 0.35} if name == "hand" else {}
    assert all(s == SynergyLink(s.synergy, 1.0, offset.get(j, 0.0))
               for j, s in spec.synergy_map.items())  # fmt: skip
    assert len(spec.ratios) == 4
    for r in spec.ratios:
        assert r.ratio == pytest.approx(2 / 3, abs=1e-15)
        assert spec.synergy_map[r.joint].synergy.endswith("_dip_flexion")
        assert spec.synergy_map[r.reference].synergy.endswith("_pip_flexion")
    assert [(spec.synergy_map[b.a].synergy, spec.synergy_map[b.b].synergy) for b in spec.bands] == [
        ("index_mcp_flexion", "middle_mcp_flexion"),
        ("middle_mcp_flexion", "ring_mcp_flexion"),
        ("ring_mcp_flexion", "little_mcp_flexion"),
    ]
    assert all(b.max_difference == 0.7 for b in spec.bands)
    assert len(spec.posture) == 20
    assert set(spec.posture) == set(spec.synergy_map)


def test_spec_from_dict_forms():
    spec = HandSpec.from_dict(
        {
            "synergy_map": {"j1": "s1", "j2": {"synergy": "s2", "sign": -1, "offset": 0.25}},
            "coordination": {
                "ratio": [{"joint": "j2", "reference": "j1", "ratio": 0.5}],
                "band": [{"joints": ["j1", "j2"], "max_difference": 0.1}],
            },
            "posture": {"j1": 1},
        }
    )
    assert spec.path is None and spec.urdf is None
    assert spec.synergy_map == {"j1": SynergyLink("s1"), "j2": SynergyLink("s2", -1.0, 0.25)}
    assert spec.ratios == [RatioCoupling("j2", "j1", 0.5)]
    assert (spec.bands[0].a, spec.bands[0].b, spec.bands[0].max_difference) == ("j1", "j2", 0.1)
    assert spec.posture == {"j1": 1.0}


@pytest.mark.parametrize(
    "data, match",
    [
        ({"contact": {}}, r"unknown section\(s\) \['contact'\]"),
        ({"contacts": {"thumb": 3}}, r"\[contacts\] thumb must be a link name"),
        ({"synergy_map": {"j1": {"sign": 1}}}, r"\[synergy_map\] j1: expected"),
        ({"coordination": {"ratio": [{"joint": "a"}]}}, r"coordination.ratio\]\] #1"),
        ({"coordination": {"band": [{"joints": ["a"]}]}}, r"coordination.band\]\] #1"),
        (
            {"coordination": {"band": [{"joints": ["a", "b"], "max_difference": -1}]}},
            r"#1: max_difference -1.0 < 0",
        ),
    ],
)
def test_spec_from_dict_errors(data, match):
    with pytest.raises(SpecError, match=match):
        HandSpec.from_dict(data)


# -- postures -----------------------------------------------------------------------------


def test_configuration_round_trip(hand):
    rng = _rng(1)
    for _ in range(20):
        x = _random_joints(hand, rng)
        wrist = _random_wrist(rng)
        q = hand.configuration(x, wrist)
        assert q.shape == (27,)
        np.testing.assert_allclose(q[:7], pin.SE3ToXYZQUAT(wrist), atol=1e-15)
        np.testing.assert_allclose(hand.joint_coordinates(q), x, atol=1e-12)
        # a 4x4 pose is the same wrist as its SE3
        np.testing.assert_allclose(hand.configuration(x, wrist.homogeneous), q, atol=1e-15)
    q0 = hand.configuration(np.zeros(20))
    np.testing.assert_array_equal(q0, pin.neutral(hand.model))


def test_configuration_wrong_size(hand):
    with pytest.raises(ValueError, match="expected 20 joint coordinates"):
        hand.configuration(np.zeros(19))


def test_the_joints_at_a_limit_are_named_with_their_side(hand):
    x = 0.5 * (hand.lower + hand.upper)
    assert hand.joints_at_limits(hand.configuration(x)) == []
    a, b = hand.joint_names[0], hand.joint_names[5]
    x[0], x[5] = hand.lower[0], hand.upper[5] - 1e-5
    assert hand.joints_at_limits(hand.configuration(x)) == [
        (a, "lower", hand.lower[0]),
        (b, "upper", hand.upper[5] - 1e-5),
    ]
    assert hand.joints_at_limits(hand.configuration(x), tol=1e-6) == [(a, "lower", hand.lower[0])]


def test_rest_posture_within_limits(hand):
    x = hand.rest_posture()
    assert x.shape == (20,)
    assert np.all(hand.lower <= x) and np.all(x <= hand.upper)
    # every posture of the two specs lies inside the limits, so nothing was clipped
    for joint, value in hand.spec.posture.items():
        assert x[hand.v_index(joint)] == value


def test_v_index_follows_pinocchio_order(hand):
    for k, name in enumerate(hand.joint_names):
        assert hand.v_index(name) == k
        assert hand.model.joints[hand.joint_id(name)].idx_v == 6 + k


# -- names, paths and spec files ----------------------------------------------------------


def _same_hand(a: Hand, b: Hand) -> None:
    assert a.joint_names == b.joint_names
    assert a.link_names == b.link_names
    assert a.urdf_path.samefile(b.urdf_path)
    assert a.spec.name == b.spec.name and a.spec.contacts == b.spec.contacts
    assert a.spec.synergy_map == b.spec.synergy_map
    for Ma, Mb in zip(a.model.jointPlacements, b.model.jointPlacements, strict=True):
        assert Ma == Mb


@pytest.mark.parametrize("name", HANDS)
def test_builtin_name_path_and_spec_agree(name):
    builtin = load_hand(name)
    assert builtin.urdf_path.samefile(URDF_DIR / f"{name}.urdf")
    by_urdf = load_hand(URDF_DIR / f"{name}.urdf")  # finds the spec beside it
    by_spec = load_hand(str(URDF_DIR / f"{name}.toml"))  # the spec names its URDF
    explicit = Hand(URDF_DIR / f"{name}.urdf", HandSpec.load(URDF_DIR / f"{name}.toml"))
    for other in (by_urdf, by_spec, explicit):
        _same_hand(builtin, other)


def test_urdf_without_spec(tmp_path):
    shutil.copy(URDF_DIR / "hand.urdf", tmp_path / "bare.urdf")
    h = load_hand(tmp_path / "bare.urdf")
    assert h.spec.path is None and h.contact_surfaces == {}
    assert h.name == "pingrasp_human_hand"  # the URDF's robot name
    np.testing.assert_array_equal(h.rest_posture(), np.clip(0.0, h.lower, h.upper))


def test_default_hand_is_human_hand():
    assert load_hand().urdf_path.name == "hand.urdf"


# -- bad input ----------------------------------------------------------------------------

TWO_LINKS = """<robot name="tiny">
  <link name="base"/>
  <link name="tip">
    <collision><geometry><cylinder radius="0.01" length="0.02"/></geometry></collision>
  </link>
  <joint name="{name}" type="{type}">
    <parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


@pytest.fixture
def human(tmp_path) -> tuple[Path, str]:
    """A copy of hand.urdf in tmp_path and the text of its spec, to edit."""
    shutil.copy(URDF_DIR / "hand.urdf", tmp_path / "hand.urdf")
    return tmp_path, (URDF_DIR / "hand.toml").read_text()


def _spec(tmp_path: Path, text: str, old: str, new: str) -> Path:
    assert old in text
    path = tmp_path / "edited.toml"
    path.write_text(text.replace(old, new))
    return path


def test_missing_urdf(tmp_path):
    path = tmp_path / "nowhere.urdf"
    with pytest.raises(HandFileError, match="URDF file not found") as err:
        load_hand(path)
    assert err.value.path == str(path) and str(path) in str(err.value)


def test_missing_spec(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(HandFileError, match="hand spec file not found") as err:
        load_hand(URDF_DIR / "hand.urdf", path)
    assert str(path) in str(err.value)


def test_spec_names_missing_urdf(tmp_path):
    (tmp_path / "h.toml").write_text('[hand]\nurdf = "gone.urdf"\n')
    with pytest.raises(HandFileError, match="URDF file not found") as err:
        load_hand(tmp_path / "h.toml")
    assert str(tmp_path / "gone.urdf") in str(err.value)


def test_spec_without_urdf_key(tmp_path):
    (tmp_path / "h.toml").write_text('[hand]\nname = "x"\n')
    with pytest.raises(SpecError, match=r"\[hand\] urdf = \.\.\. is required") as err:
        load_hand(tmp_path / "h.toml")
    assert str(tmp_path / "h.toml") in str(err.value)


def test_malformed_xml(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="x"><link name="a"></robot>')
    with pytest.raises(HandFileError, match="malformed XML") as err:
        load_hand(path)
    assert str(path) in str(err.value)


def test_not_a_robot(tmp_path):
    path = tmp_path / "model.urdf"
    path.write_text('<sdf version="1.6"><model name="x"/></sdf>')
    with pytest.raises(HandFileError, match=r"not a URDF: root element is <sdf>") as err:
        load_hand(path)
    assert str(path) in str(err.value)


def test_unknown_link(human):
    tmp, text = human
    spec = _spec(tmp, text, 'thumb = "thumb_distal"', 'thumb = "thumb_tip"')
    with pytest.raises(LinkNotFound) as err:
        load_hand(tmp / "hand.urdf", spec)
    msg = str(err.value)
    assert str(spec) in msg
    assert "no link named 'thumb_tip' ([contacts] thumb)" in msg
    assert "the hand's links are: palm, index_mcp_link, index_proximal" in msg
    assert err.value.name == "thumb_tip" and "thumb_distal" in err.value.links
    # every link is listed, not the first dozen
    assert all(link in msg for link in err.value.links)


def test_unknown_joint(human):
    tmp, text = human
    spec = _spec(tmp, text, "\nthumb_ip = { synergy", "\nthumb_iq = { synergy")
    with pytest.raises(JointNotFound) as err:
        load_hand(tmp / "hand.urdf", spec)
    msg = str(err.value)
    assert str(spec) in msg
    assert "no joint named 'thumb_iq' ([synergy_map]) (did you mean 'thumb_ip'" in msg
    assert "the hand's joints are: index_mcp_abd" in msg
    assert "thumb_ip" in err.value.joints
    assert all(j in msg for j in err.value.joints)


def test_unknown_joint_in_posture(human):
    tmp, text = human
    spec = _spec(tmp, text, "little_dip = 0.4", "little_dop = 0.4")
    with pytest.raises(JointNotFound, match=r"'little_dop' \(\[posture\]\)"):
        load_hand(tmp / "hand.urdf", spec)


def test_contact_link_without_geometry(human):
    tmp, text = human
    spec = _spec(tmp, text, 'thumb = "thumb_distal"', 'thumb = "thumb_cmc_link"')
    with pytest.raises(ContactGeometryError, match="has no collision geometry") as err:
        load_hand(tmp / "hand.urdf", spec)
    assert err.value.link == "thumb_cmc_link" and "'thumb_cmc_link'" in str(err.value)


def test_contact_link_with_box(human):
    # a box contact link is the face of its box that the role's pad faces
    tmp, text = human
    spec = _spec(tmp, text, 'thumb = "thumb_distal"', 'thumb = "palm"')
    s = load_hand(tmp / "hand.urdf", spec).surface("thumb")
    assert s.link == "palm" and s.kind == "box_face" and s.radius == 0 and s.half_length == 0
    np.testing.assert_allclose(s.placement[:3, 2], [0, 0, -1], atol=1e-15)  # the palmar face


def test_contact_box_in_small_urdf(tmp_path):
    path = tmp_path / "tiny.urdf"
    path.write_text(
        TWO_LINKS.format(name="j", type="revolute").replace(
            '<cylinder radius="0.01" length="0.02"/>', '<box size="0.01 0.02 0.03"/>'
        )
    )
    (tmp_path / "tiny.toml").write_text('[contacts]\nfinger = "tip"\n')
    with pytest.raises(SpecError, match="'tip' is a box; a box contact surface needs a \\[pads\\]"):
        load_hand(path)
    (tmp_path / "tiny.toml").write_text(
        '[contacts]\nfinger = "tip"\n'
        "[pads]\ntip = { direction = [1, 0, 0.2], half_angle_deg = 30 }\n"
    )
    s = load_hand(path).surface("finger")
    assert s.kind == "box_face" and s.pad.half_angle == pytest.approx(math.pi / 6)
    np.testing.assert_allclose(s.half_extents, [0.01, 0.015])  # the +x face: its y, z halves


def test_unsupported_joint(tmp_path):
    path = tmp_path / "planar.urdf"
    path.write_text(TWO_LINKS.format(name="slide_plane", type="planar"))
    with pytest.raises(
        UnsupportedJointError, match="joint 'slide_plane' has unsupported type"
    ) as err:
        load_hand(path)
    assert err.value.joint == "slide_plane" and err.value.kind == "Planar"
    assert isinstance(err.value, PingraspError)


def test_malformed_toml(human):
    tmp, text = human
    spec = _spec(tmp, text, "[contacts]", "[contacts")
    with pytest.raises(HandFileError, match="malformed TOML") as err:
        load_hand(tmp / "hand.urdf", spec)
    assert str(spec) in str(err.value) and "line" in str(err.value)


def test_malformed_toml_beside_urdf(human):
    tmp, text = human
    (tmp / "hand.toml").write_text(text.replace("[posture]", "[posture"))
    with pytest.raises(HandFileError, match="malformed TOML") as err:
        load_hand(tmp / "hand.urdf")
    assert str(tmp / "hand.toml") in str(err.value)


def test_bad_synergy_sign(human):
    tmp, text = human
    old = 'thumb_ip = { synergy = "thumb_ip_flexion", sign = 1.0'
    spec = _spec(tmp, text, old, old.replace("1.0", "2.0"))
    with pytest.raises(SpecError, match=r"\[synergy_map\] thumb_ip: sign must be \+1 or -1") as e:
        load_hand(tmp / "hand.urdf", spec)
    assert str(spec) in str(e.value)


@pytest.mark.parametrize(
    "entry, match",
    [
        ('sign = "minus"', r"thumb_ip: sign must be"),
        ("sign = true", r"thumb_ip: sign must be"),
        ('sign = 1.0, offset = "x"', r"thumb_ip: offset must be"),
    ],
)
def test_non_numeric_synergy_sign_or_offset(human, entry, match):
    tmp, text = human
    old = 'thumb_ip = { synergy = "thumb_ip_flexion", sign = 1.0, offset = 0.0'
    new = f'thumb_ip = {{ synergy = "thumb_ip_flexion", {entry}'
    spec = _spec(tmp, text, old, new)
    with pytest.raises(SpecError, match=match) as err:
        HandSpec.load(spec)
    assert str(spec) in str(err.value)


def test_non_numeric_posture(human):
    tmp, text = human
    spec = _spec(tmp, text, "thumb_ip = 0.1", 'thumb_ip = "bent"')
    with pytest.raises(SpecError, match=r"\[posture\] thumb_ip must be a number"):
        HandSpec.load(spec)


def test_posture_outside_limits_is_clipped(human):
    tmp, text = human
    spec = _spec(tmp, text, "index_pip = 0.6", f"index_pip = {math.pi}")
    h = load_hand(tmp / "hand.urdf", spec)
    k = h.v_index("index_pip")
    assert h.rest_posture()[k] == h.upper[k] == math.radians(105)


def test_multi_dof_joint_is_not_a_joint_coordinate(tmp_path):
    path = tmp_path / "ball.urdf"
    path.write_text(TWO_LINKS.format(name="ball", type="floating"))
    h = load_hand(path)
    assert h.n_joints == 6
    with pytest.raises(SpecError, match="joint 'ball' has 6 DoF, expected 1"):
        h.v_index("ball")


def test_continuous_joint_round_trip(tmp_path):
    path = tmp_path / "wheel.urdf"
    path.write_text(TWO_LINKS.format(name="wheel", type="continuous"))
    h = load_hand(path)
    assert (h.model.nq, h.model.nv, h.n_joints) == (9, 7, 1)
    for angle in (-3.0, -0.5, 0.0, 1.0, 3.1):
        q = h.configuration(np.array([angle]))
        np.testing.assert_allclose(q[7:], [math.cos(angle), math.sin(angle)], atol=1e-16)
        np.testing.assert_allclose(h.joint_coordinates(q), [angle], atol=1e-14)
    assert h.lower[0] == -np.inf and h.upper[0] == np.inf


@pytest.mark.parametrize(
    "spec, message",
    [
        ({"hand": {"urdf": "h.urdf", "nmae": "x"}}, r"\[hand\] .*nmae"),
        ({"synergy_map": {"j": {"synergy": "a", "sgin": -1}}}, r"\[synergy_map\] j: .*sgin"),
    ],
)
def test_a_misspelt_spec_key_is_an_error_not_ignored(spec, message):
    from pingrasp.exceptions import SpecError

    with pytest.raises(SpecError, match=message):
        HandSpec.from_dict(spec)


# -- pads ---------------------------------------------------------------------------------


def test_pads_are_parsed_normalised_and_given_to_the_contact_surfaces():
    spec = HandSpec.from_dict(
        {"pads": {"thumb": {"direction": [0, 0, -2], "half_angle_deg": 60}}}, None
    )
    pad = spec.pads["thumb"]
    assert isinstance(pad, Pad) and pad.half_angle == pytest.approx(math.pi / 3)
    np.testing.assert_allclose(pad.direction, [0, 0, -1], atol=0)
    h = load_hand("hand")
    for role, s in h.contact_surfaces.items():
        assert s.pad is not None, role
        np.testing.assert_allclose(s.pad.direction, [0, 0, -1], atol=0)
    assert h.surface("thumb").pad.half_angle == pytest.approx(math.radians(60))
    assert h.surface("palm").pad.half_angle == pytest.approx(math.radians(5))
    # a link name not a role finds the pad by link (thumb_distal is the thumb role's link)
    assert h.surface("index_distal").pad == h.surface("index").pad


@pytest.mark.parametrize(
    "entry, message",
    [
        ({"direction": [0, 0, 0], "half_angle_deg": 60}, "finite nonzero vector"),
        ({"direction": [0, float("nan"), 1], "half_angle_deg": 60}, "finite nonzero vector"),
        ({"direction": [0, 1], "half_angle_deg": 60}, "3 numbers"),
        ({"direction": [0, True, 1], "half_angle_deg": 60}, "3 numbers"),
        ({"direction": "down", "half_angle_deg": 60}, "3 numbers"),
        ({"direction": [0, 0, -1], "half_angle_deg": 0}, r"in \(0, 180\]"),
        ({"direction": [0, 0, -1], "half_angle_deg": 181}, r"in \(0, 180\]"),
        ({"direction": [0, 0, -1], "half_angle_deg": "wide"}, "must be a number"),
        ({"direction": [0, 0, -1]}, "needs half_angle_deg"),
        ({"direction": [0, 0, -1], "half_angle_deg": 60, "halfangle": 3}, "halfangle"),
        ("down", "expected"),
    ],
)
def test_bad_pads_are_refused_naming_the_key(entry, message):
    with pytest.raises(SpecError, match=message) as err:
        HandSpec.from_dict({"pads": {"thumb": entry}}, None)
    assert "[pads] thumb" in str(err.value)


def test_a_pad_of_180_degrees_is_allowed():
    spec = HandSpec.from_dict({"pads": {"thumb": {"direction": [1, 0, 0], "half_angle_deg": 180}}})
    assert spec.pads["thumb"].half_angle == pytest.approx(math.pi)


def test_a_pad_naming_no_role_and_no_link_is_refused(human):
    tmp, text = human
    bad = "[pads]\nthumbb = { direction = [0, 0, -1], half_angle_deg = 9 }\n"
    spec = _spec(tmp, text, "[pads]\n", bad)
    with pytest.raises(SpecError, match=r"\[pads\] thumbb: neither a contact role .* 'thumb'"):
        load_hand(tmp / "hand.urdf", spec)


def test_a_pad_outside_the_surface_is_refused(human):
    tmp, text = human
    # along the digit's axis: the cylinder's side has no normal within 30 deg of +y
    old = "index = { direction = [0.0, 0.0, -1.0], half_angle_deg = 60.0 }"
    spec = _spec(tmp, text, old, "index = { direction = [0.0, 1.0, 0.2], half_angle_deg = 30.0 }")
    with pytest.raises(SpecError, match="pad outside the link's surface") as err:
        load_hand(tmp / "hand.urdf", spec)
    assert "'index_distal'" in str(err.value) and "[pads] index" in str(err.value)
    # the palm's face nearest +x (its ulnar side) is 90 deg from -z: a 5-degree pad on it fits,
    # but a pad between two faces wider than neither does not
    old = "palm = { direction = [0.0, 0.0, -1.0], half_angle_deg = 5.0 }"
    spec = _spec(tmp, text, old, "palm = { direction = [1.0, 0.0, -1.0], half_angle_deg = 40.0 }")
    with pytest.raises(SpecError, match="pad outside the link's surface.*'palm'"):
        load_hand(tmp / "hand.urdf", spec)


def test_a_box_contact_without_a_pad_is_refused(human):
    tmp, text = human
    spec = _spec(tmp, text, "palm = { direction = [0.0, 0.0, -1.0], half_angle_deg = 5.0 }\n", "")
    with pytest.raises(SpecError, match="'palm' is a box; a box contact surface needs a"):
        load_hand(tmp / "hand.urdf", spec)


def test_the_palm_contact_is_its_palmar_face():
    s = load_hand("hand").surface("palm")
    # the palm box: 82 x 100 x 26 mm at (-0.5, 46, -2) mm; its -z face is 15 mm below the origin
    np.testing.assert_allclose(s.placement[:3, 2], [0, 0, -1], atol=0)
    np.testing.assert_allclose(s.placement[:3, 3], [-0.0005, 0.046, -0.015], atol=1e-15)
    np.testing.assert_allclose(s.half_extents, [0.041, 0.05], atol=1e-15)
    R = s.placement[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_the_rest_posture_and_the_santello_mean_lie_within_the_limits():
    # the limits of the human hand are anatomical (docs/model.md): its [posture] stays inside
    h = load_hand("hand")
    for name, value in h.spec.posture.items():
        k = h.v_index(name)
        assert h.lower[k] <= value <= h.upper[k], name
    # the thumb's MCP: ASSH's active 10 deg of hyperextension would exclude the synergy
    # means (Santello -24.7 deg, the hand's own -28.7); the model allows 30 (docs/model.md)
    k = h.v_index("thumb_mcp")
    assert (h.lower[k], h.upper[k]) == pytest.approx((math.radians(-30), math.radians(55)))
