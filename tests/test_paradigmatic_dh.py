"""urdf/paradigmatic.urdf reproduces the DH kinematics of the SynGrasp paradigmatic hand.

The reference is computed here, with numpy, from the Denavit-Hartenberg table of
shared/data/paradigmatic_hand.md written out below (independent of urdf/generate.py):
H(row, q) = Rz(theta + q) Tz(d) Tx(a) Rx(alpha), T_tip = B H1 H2 H3 H4, B = Rz(90 deg) plus
the base translation, lengths in mm converted to m.  Joint k of a finger turns about z of
the frame after row k - 1, so Pinocchio's joint frame oMi of finger_jointk is
B H1 ... H(k-1) Rz(q_k), and the tip frame finger_tip is T_tip.
"""

from __future__ import annotations

import csv
import math
import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pingrasp.model.hand import load_hand

PI = math.pi
MM = 1e-3
FINGERS = ("thumb", "index", "middle", "ring", "little")
# base translations in the palm frame [mm]
BASES = {
    "thumb": (-37, 45, 0),
    "index": (-24, 73, 0),
    "middle": (-8, 73, 0),
    "ring": (8, 73, 0),
    "little": (24, 73, 0),
}
# DH rows [alpha, a (mm), theta, d (mm)], joints 1..4
DH = {
    "thumb": [(-PI / 2, 0, 0, 0), (0, 25, 0, 0), (PI / 2, 15, 0, 0), (0, 10, 0, 0)],
    "index": [(-PI / 2, 0, 0, 0), (0, 37, 0, 0), (0, 30, 0, 0), (0, 15, 0, 0)],
    "middle": [(-PI / 2, 0, 0, 0), (0, 40, 0, 0), (0, 35, 0, 0), (0, 17, 0, 0)],
    "ring": [(-PI / 2, 0, 0, 0), (0, 37, 0, 0), (0, 30, 0, 0), (0, 15, 0, 0)],
    "little": [(-PI / 2, 0, 0, 0), (0, 27, 0, 0), (0, 25, 0, 0), (0, 10, 0, 0)],
}
TOL = 1e-12
N_SAMPLES = 100


def shared_data_dir() -> Path | None:
    candidates = [Path(__file__).resolve().parents[1].parent / "shared" / "data"]
    if os.environ.get("PINGRASP_SHARED"):
        env = Path(os.environ["PINGRASP_SHARED"])
        candidates += [env / "data", env]
    for c in candidates:
        if (c / "paradigmatic_hand.md").is_file():
            return c
    return None


DATA = shared_data_dir()
needs_data = pytest.mark.skipif(
    DATA is None,
    reason="shared/data/paradigmatic_hand.md not found beside the repository "
    "(../shared/data) nor under $PINGRASP_SHARED",
)


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def trans(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def dh(row: tuple, q: float) -> np.ndarray:
    alpha, a, theta, d = row
    return rot_z(theta + q) @ trans(0, 0, d * MM) @ trans(a * MM, 0, 0) @ rot_x(alpha)


def finger_frames(finger: str, q: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """The 4 joint frames (after each joint's rotation) and the tip frame, in the palm frame."""
    T = trans(*(c * MM for c in BASES[finger])) @ rot_z(PI / 2)
    joints = []
    for row, qk in zip(DH[finger], q, strict=True):
        joints.append(T @ rot_z(row[2] + qk))
        T = T @ dh(row, qk)
    return joints, T


@pytest.fixture(scope="module")
def hand():
    return load_hand("paradigmatic")


def test_urdf_reproduces_dh(hand):
    model = hand.model
    data = model.createData()
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(N_SAMPLES):
        angles = {f: rng.uniform(-PI, PI, 4) for f in FINGERS}
        x = np.zeros(hand.n_joints)
        for f in FINGERS:
            for k in range(4):
                x[hand.v_index(f"{f}_joint{k + 1}")] = angles[f][k]
        q = hand.configuration(x)  # wrist at the identity: world = palm frame
        pin.framesForwardKinematics(model, data, q)
        for f in FINGERS:
            joints, tip = finger_frames(f, angles[f])
            for k, T in enumerate(joints, start=1):
                M = data.oMi[model.getJointId(f"{f}_joint{k}")]
                worst = max(worst, np.abs(M.homogeneous - T).max())
            M = data.oMf[model.getFrameId(f"{f}_tip", pin.FrameType.BODY)]
            worst = max(worst, np.abs(M.homogeneous - tip).max())
    assert worst <= TOL, worst


def test_dh_reference_at_zero():
    # with every angle 0 the index finger lies along +y from its base: 37 + 30 + 15 mm
    _, tip = finger_frames("index", np.zeros(4))
    np.testing.assert_allclose(tip[:3, 3], [-0.024, 0.073 + 0.082, 0.0], atol=1e-15)


# -- the table above is the data file's ---------------------------------------------------


def _number(text: str) -> float:
    """'0', '25', '-pi/2', 'pi/2' -> float."""
    m = re.fullmatch(r"\s*(-?)pi(?:/(\d+))?\s*", text)
    if m:
        return (-1 if m.group(1) else 1) * PI / (int(m.group(2)) if m.group(2) else 1)
    return float(text)


@needs_data
def test_table_is_the_data_file():
    text = (DATA / "paradigmatic_hand.md").read_text()
    bases = {
        f: tuple(float(c) for c in xyz.split(","))
        for f, xyz in re.findall(r"^\|\s*(\w+)\s*\|\s*\(([^)]*)\)\s*\|\s*$", text, re.M)
    }
    assert bases == {f: tuple(map(float, b)) for f, b in BASES.items()}
    rows = {}
    for line in re.findall(r"^\|\s*\w+\s*\|\s*\[.*$", text, re.M):
        name, *cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[name] = [tuple(_number(v) for v in c.strip("[]").split(",")) for c in cells]
    assert rows == {f: [tuple(float(v) for v in r) for r in DH[f]] for f in FINGERS}
    assert "Rz(+90°) = [[0,-1,0],[1,0,0],[0,0,1]]" in text
    np.testing.assert_allclose(
        rot_z(PI / 2)[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-16
    )


@needs_data
def test_spec_maps_joints_in_synergy_row_order(hand):
    """finger_jointk reads row 4 * finger + k of the synergy matrix (thumb 1-4, index 1-4, ...)."""
    with open(DATA / "santello_synergies.csv", newline="") as fh:
        names = [row["joint"] for row in csv.DictReader(fh)]
    assert len(names) == 20
    expected = {
        f"{f}_joint{k + 1}": names[4 * i + k] for i, f in enumerate(FINGERS) for k in range(4)
    }
    assert {j: s.synergy for j, s in hand.spec.synergy_map.items()} == expected
