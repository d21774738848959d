"""The director formulation (pingrasp.model.director) against Pinocchio, and its own consistency.

The director model is built from yourdfpy's parse of the URDF; Pinocchio appears
here only as the reference it is compared with.  Wrist increments of F_d are in
the "world" convention (phi' = phi + du, R' = exp(hat(theta)) R) unless a test
says "local" (Pinocchio's integrate, M' = M exp6([du, theta])).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pingrasp.exceptions import HandFileError, UnsupportedJointError
from pingrasp.model.director import DirectorModel, exp_so3
from pingrasp.model.hand import Hand

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"
HANDS = ("hand.urdf", "paradigmatic.urdf")
TOL = 1e-12


class Case:
    """A director model, the same URDF in Pinocchio, and the map between joint orders."""

    def __init__(self, path: Path, lower: np.ndarray, upper: np.ndarray, model: pin.Model):
        self.director = DirectorModel(path)
        self.model = model
        self.data = model.createData()
        self.lower, self.upper = lower, upper
        ids = [model.getJointId(n) for n in self.director.joint_names]
        #: Pinocchio velocity index of each director joint coordinate
        self.v_index = np.array([model.joints[i].idx_v for i in ids])

    def random_angles(self, rng) -> np.ndarray:
        return rng.uniform(self.lower, self.upper)  # director order

    def pin_q(self, R, p, angles) -> np.ndarray:
        """Pinocchio configuration from a wrist pose and joint angles in director order."""
        q = pin.neutral(self.model)
        q[:7] = pin.SE3ToXYZQUAT(pin.SE3(R, p))
        for name, value in zip(self.director.joint_names, angles, strict=True):
            j = self.model.joints[self.model.getJointId(name)]
            if j.nq == 2:  # continuous joint: (cos, sin)
                q[j.idx_q : j.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                q[j.idx_q] = value
        return q

    def pin_v(self, u) -> np.ndarray:
        """Pinocchio velocity from director increments [du, theta, joints] (local wrist)."""
        v = np.zeros(self.model.nv)
        v[:6] = u[:6]
        v[self.v_index] = u[6:]
        return v

    def pin_placements(self, q_pin) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        pin.forwardKinematics(self.model, self.data, q_pin)
        pin.updateFramePlacements(self.model, self.data)
        out = {}
        for f, M in zip(self.model.frames, self.data.oMf, strict=True):
            if f.type == pin.FrameType.BODY:
                out[f.name] = (M.rotation.copy(), M.translation.copy())
        return out

    def fk_error(self, q, q_pin) -> float:
        """Largest |phi - p| and |d_I - R[:, I]| over every link the director places."""
        ref = self.pin_placements(q_pin)
        mine = self.director.placements(q)
        assert set(mine) == set(ref)  # bodies, fixed frames and intermediate links: all links
        return max(
            max(np.abs(R - ref[n][0]).max(), np.abs(p - ref[n][1]).max())
            for n, (R, p) in mine.items()
        )


def hand_case(name: str) -> Case:
    hand = Hand(URDF_DIR / name)
    director = DirectorModel(URDF_DIR / name)
    order = [hand.v_index(n) for n in director.joint_names]  # hand's joint coordinates
    return Case(URDF_DIR / name, hand.lower[order], hand.upper[order], hand.model)


@pytest.fixture(scope="module", params=HANDS)
def case(request) -> Case:
    return hand_case(request.param)


def random_rotation(rng) -> np.ndarray:
    w, x, y, z = rng.normal(size=4)
    return pin.Quaternion(w, x, y, z).normalized().matrix()


def random_start(case: Case, rng):
    R, p = random_rotation(rng), rng.normal(scale=0.3, size=3)
    x = case.random_angles(rng)
    return R, p, x


def svd_rank(A: np.ndarray) -> tuple[int, float, float]:
    """Numerical rank (singular values above 1e-8 of the largest), the gap ratio
    s[rank - 1] / s[rank] (inf when full rank) and the 2-norm s[0]."""
    s = np.linalg.svd(A, compute_uv=False)
    rank = int(np.sum(s > 1e-8 * s[0]))
    gap = s[rank - 1] / s[rank] if rank < len(s) and s[rank] > 0 else np.inf
    return rank, gap, s[0]


# --- structure ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, expected",
    [
        ("hand.urdf", {"cardan": 4, "nino": 1, "revolute": 10}),
        ("paradigmatic.urdf", {"cardan": 5, "revolute": 10}),
    ],
)
def test_joint_classification(name, expected):
    d = DirectorModel(URDF_DIR / name)
    assert Counter(d.kinds.values()) == expected
    assert d.n_bodies == 16 and d.n_dof == 26 and d.n_q == 192
    assert d.n_constraints == 166 and d.n_q - d.n_constraints == d.n_dof
    # the joint coordinates are the URDF's non-fixed joints, every one exactly once
    hand = Hand(URDF_DIR / name)
    assert sorted(d.joint_names) == sorted(hand.joint_names)
    assert all(d.joint_index[n] == k for k, n in enumerate(d.joint_names))
    # parents precede children, the root is the wrist body
    assert all(c.parent < c.child for c in d.connections)
    assert d.body_names[0] == "palm" and d.body_index("palm") == 0


def test_hand_nino_is_the_thumb_cmc():
    d = DirectorModel(URDF_DIR / "hand.urdf")
    (nino,) = [c for c in d.connections if c.kind == "nino"]
    assert nino.joints == ("thumb_cmc_abd", "thumb_cmc_flex")
    assert nino.cos_angle == pytest.approx(np.cos(np.radians(80.0)), abs=1e-12)
    # the 6 mm offset is along the common perpendicular only: c = gamma (a1 x a2)
    alpha, beta, gamma = nino.offset_coeffs
    assert abs(alpha) < 1e-15 and abs(beta) < 1e-15
    assert np.linalg.norm(gamma * np.cross(nino.axis1_I, nino.axis2_I)) == pytest.approx(0.006)
    p = DirectorModel(URDF_DIR / "paradigmatic.urdf")
    assert p.kinds["thumb_link1"] == "cardan"
    assert set(p.fixed_frames) == {
        f"{f}_tip" for f in ("thumb", "index", "middle", "ring", "little")
    }


# --- forward kinematics ---------------------------------------------------------------------------


def test_fk_matches_pinocchio(case):
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(120):
        R, p, x = random_start(case, rng)
        q = case.director.from_minimal(R, p, x)
        worst = max(worst, case.fk_error(q, case.pin_q(R, p, x)))
        assert np.abs(case.director.constraints(q)).max() <= TOL
    assert worst <= TOL


# --- Eq. (1): chains of increments ----------------------------------------------------------------


def run_chain(case: Case, rng, wrist_frame: str, steps: int = 25, size: float = 0.05):
    """Chain q_{n+1} = F_d(u_{n+1}, q_n); return the worst FK and constraint errors."""
    d = case.director
    R, p, x = random_start(case, rng)
    q = d.from_minimal(R, p, x)
    q_pin = case.pin_q(R, p, x)
    worst_fk = worst_g = 0.0
    for _ in range(steps):
        u = rng.uniform(-size, size, d.n_dof)
        q = d.F_d(u, q, wrist_frame)
        if wrist_frame == "world":  # accumulate the minimal coordinates in numpy
            R, p, x = exp_so3(u[3:6]) @ R, p + u[:3], x + u[6:]
            q_pin = case.pin_q(R, p, x)
        else:  # Pinocchio's own Lie-group integration
            q_pin = pin.integrate(case.model, q_pin, case.pin_v(u))
        worst_g = max(worst_g, np.abs(d.constraints(q)).max())
        worst_fk = max(worst_fk, case.fk_error(q, q_pin))
    return worst_fk, worst_g


@pytest.mark.parametrize("wrist_frame", ["world", "local"])
def test_chain_of_increments(case, wrist_frame):
    rng = np.random.default_rng(2)
    for _ in range(3):
        worst_fk, worst_g = run_chain(case, rng, wrist_frame)
        assert worst_g <= TOL
        assert worst_fk <= TOL


def test_world_wrist_increment_uses_pin_exp3(case):
    """The world convention written with Pinocchio's exp3: R' = exp3(theta) R, p' = p + du."""
    rng = np.random.default_rng(3)
    R, p, x = random_start(case, rng)
    d = case.director
    u = rng.uniform(-0.05, 0.05, d.n_dof)
    Rn, pn = d.placements(d.F_d(u, d.from_minimal(R, p, x)))[d.body_names[0]]
    assert np.abs(Rn - pin.exp3(u[3:6]) @ R).max() <= TOL
    assert np.abs(pn - (p + u[:3])).max() <= TOL


# --- constraint Jacobian and null space -----------------------------------------------------------


@pytest.mark.parametrize("wrist_frame", ["world", "local"])
def test_null_space(case, wrist_frame):
    rng = np.random.default_rng(4)
    d = case.director
    for _ in range(3):
        q = d.from_minimal(*random_start(case, rng))
        G, P = d.constraint_jacobian(q), d.null_space(q, wrist_frame)
        assert G.shape == (166, 192) and P.shape == (192, 26)
        rank_P, gap_P, norm_P = svd_rank(P)
        rank_G, gap_G, norm_G = svd_rank(G)
        assert np.abs(G @ P).max() <= TOL * norm_G * norm_P
        assert rank_P == d.n_dof and gap_P == np.inf
        assert rank_G == d.n_q - d.n_dof and gap_G > 1e8


def test_jacobian_matches_finite_differences(case):
    rng = np.random.default_rng(5)
    d = case.director
    h = 1e-6
    for _ in range(2):
        q = d.from_minimal(*random_start(case, rng))
        q = q + rng.normal(scale=1e-2, size=q.shape)  # off the manifold too
        E = np.eye(d.n_q)
        fd = np.column_stack(
            [(d.constraints(q + h * e) - d.constraints(q - h * e)) / (2 * h) for e in E]
        )
        assert np.abs(d.constraint_jacobian(q) - fd).max() <= 1e-6


def test_null_space_is_derivative_of_from_minimal(case):
    rng = np.random.default_rng(6)
    d = case.director
    R, p, x = random_start(case, rng)
    h = 1e-6
    cols = []
    for i in range(3):  # wrist translation, world components
        e = np.eye(3)[i]
        cols.append((d.from_minimal(R, p + h * e, x) - d.from_minimal(R, p - h * e, x)) / (2 * h))
    for i in range(3):  # wrist rotation, world components: R -> exp(hat(h e)) R
        e = np.eye(3)[i]
        plus = d.from_minimal(pin.exp3(h * e) @ R, p, x)
        minus = d.from_minimal(pin.exp3(-h * e) @ R, p, x)
        cols.append((plus - minus) / (2 * h))
    for k in range(d.n_joints):
        e = np.eye(d.n_joints)[k]
        cols.append((d.from_minimal(R, p, x + h * e) - d.from_minimal(R, p, x - h * e)) / (2 * h))
    P = d.null_space(d.from_minimal(R, p, x))
    assert np.abs(P - np.column_stack(cols)).max() <= 1e-6


@pytest.mark.parametrize("wrist_frame", ["world", "local"])
def test_null_space_is_derivative_of_F_d(case, wrist_frame):
    rng = np.random.default_rng(7)
    d = case.director
    q = d.from_minimal(*random_start(case, rng))
    h = 1e-6
    E = np.eye(d.n_dof)
    fd = np.column_stack(
        [(d.F_d(h * e, q, wrist_frame) - d.F_d(-h * e, q, wrist_frame)) / (2 * h) for e in E]
    )
    assert np.abs(d.null_space(q, wrist_frame) - fd).max() <= 1e-6


# --- a generic URDF: prismatic, continuous, fixed frames, a general nino, parallel axes -----------

INERTIAL = (
    '<inertial><mass value="0.1"/>'
    '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'
)
GENERIC = f"""<?xml version="1.0"?>
<robot name="generic">
  <link name="base">{INERTIAL}</link>
  <link name="mount"/>
  <link name="cross"/>
  <link name="arm">{INERTIAL}</link>
  <link name="slider">{INERTIAL}</link>
  <link name="wheel">{INERTIAL}</link>
  <link name="spacer"/>
  <link name="finger">{INERTIAL}</link>
  <link name="tip"/>
  <link name="other">{INERTIAL}</link>
  <joint name="j_mount" type="fixed">
    <parent link="base"/><child link="mount"/>
    <origin xyz="0.01 0.02 0.03" rpy="0.3 -0.2 0.1"/>
  </joint>
  <joint name="j_a" type="revolute">
    <parent link="mount"/><child link="cross"/>
    <origin xyz="0.1 0 0.05" rpy="0.2 0.4 -0.3"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j_b" type="revolute">
    <parent link="cross"/><child link="arm"/>
    <origin xyz="0.004 -0.007 0.011" rpy="0.5 0.1 0.7"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j_c" type="prismatic">
    <parent link="arm"/><child link="slider"/>
    <origin xyz="0.05 0 0" rpy="0 0.3 0"/><axis xyz="0.8 0 0.6"/>
    <limit lower="-0.05" upper="0.05" effort="1" velocity="1"/>
  </joint>
  <joint name="j_d" type="continuous">
    <parent link="slider"/><child link="wheel"/>
    <origin xyz="0 0.02 0" rpy="0.1 0.2 0.3"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="j_e" type="revolute">
    <parent link="wheel"/><child link="spacer"/>
    <origin xyz="0 0 0.03"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j_f" type="revolute">
    <parent link="spacer"/><child link="finger"/>
    <origin xyz="0 0.03 0"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j_tip" type="fixed">
    <parent link="finger"/><child link="tip"/>
    <origin xyz="0 0.02 0.001" rpy="0 0 0.5"/>
  </joint>
  <joint name="j_g" type="revolute">
    <parent link="base"/><child link="other"/>
    <origin xyz="-0.05 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
</robot>
"""


@pytest.fixture(scope="module")
def generic(tmp_path_factory) -> Case:
    path = tmp_path_factory.mktemp("urdf") / "generic.urdf"
    path.write_text(GENERIC)
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    lower = np.array([-2, -2, -0.05, -np.pi, -2, -2, -2])  # j_a ... j_g (URDF order)
    return Case(path, lower, -lower, model)


def test_generic_structure(generic):
    d = generic.director
    assert d.kinds == {
        "cross": "nino", "j_c": "prismatic", "j_d": "revolute",
        "j_e": "revolute", "j_f": "revolute", "j_g": "revolute",
    }  # fmt: skip
    assert "spacer" in d.body_names  # massless, but its two axes are parallel: a body
    assert set(d.fixed_frames) == {"mount", "tip"}
    assert np.all(np.abs(d.connections[0].offset_coeffs) > 1e-4)  # alpha, beta', gamma != 0
    assert (d.n_bodies, d.n_dof, d.n_constraints) == (7, 13, 71)


@pytest.mark.parametrize("wrist_frame", ["world", "local"])
def test_generic_against_pinocchio(generic, wrist_frame):
    rng = np.random.default_rng(8)
    d = generic.director
    for _ in range(30):
        R, p, x = random_start(generic, rng)
        assert generic.fk_error(d.from_minimal(R, p, x), generic.pin_q(R, p, x)) <= TOL
    worst_fk, worst_g = run_chain(generic, rng, wrist_frame)
    assert worst_fk <= TOL and worst_g <= TOL
    q = d.from_minimal(*random_start(generic, rng))
    G, P = d.constraint_jacobian(q), d.null_space(q, wrist_frame)
    (rank_P, _, norm_P), (rank_G, _, norm_G) = svd_rank(P), svd_rank(G)
    assert np.abs(G @ P).max() <= TOL * norm_G * norm_P
    assert rank_P == d.n_dof and rank_G == d.n_q - d.n_dof
    h = 1e-6
    fd = np.column_stack(
        [(d.constraints(q + h * e) - d.constraints(q - h * e)) / (2 * h) for e in np.eye(d.n_q)]
    )
    assert np.abs(G - fd).max() <= 1e-6
    fd = np.column_stack(
        [(d.F_d(h * e, q, wrist_frame) - d.F_d(-h * e, q, wrist_frame)) / (2 * h)
         for e in np.eye(d.n_dof)]
    )  # fmt: skip
    assert np.abs(P - fd).max() <= 1e-6


# --- bad input ------------------------------------------------------------------------------------

TWO_LINKS = """<?xml version="1.0"?>
<robot name="bad">
  <link name="a"/><link name="b"/>
  <joint name="{name}" type="{kind}">
    <parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


@pytest.mark.parametrize("kind", ["planar", "floating"])
def test_unsupported_joint_type(tmp_path, kind):
    path = tmp_path / "bad.urdf"
    path.write_text(TWO_LINKS.format(name="the_bad_joint", kind=kind))
    with pytest.raises(UnsupportedJointError, match="the_bad_joint") as info:
        DirectorModel(path)
    assert info.value.joint == "the_bad_joint" and info.value.kind == kind


def test_missing_file(tmp_path):
    with pytest.raises(HandFileError, match="not found"):
        DirectorModel(tmp_path / "nowhere.urdf")


def test_malformed_file(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(HandFileError):
        DirectorModel(path)


def test_bad_arguments():
    d = DirectorModel(URDF_DIR / "hand.urdf")
    q = d.from_minimal(np.eye(3), np.zeros(3), np.zeros(d.n_joints))
    with pytest.raises(ValueError, match="wrist_frame"):
        d.F_d(np.zeros(d.n_dof), q, wrist_frame="body")
    with pytest.raises(ValueError):
        d.F_d(np.zeros(d.n_dof - 1), q)
    with pytest.raises(ValueError):
        d.from_minimal(np.eye(3), np.zeros(3), np.zeros(3))
