"""Which attempts a grasp set keeps, their order, and the near-duplicates it collapses.

**Kept**: the attempt converged (pingrasp's verdict: the NLP's, coal's check with
non-interpenetration on, and in hold mode the independent hold check), coal finds no
link deeper in the object than :data:`~pingrasp.study.solver.COAL_PENETRATION_TOL`
(1e-5 m), and, when the plan simulates, MuJoCo holds the object in every direction.

**Order** (best first): force closure first, then the Ferrari-Canny epsilon L1
(larger first), then the objective J1 + J2 [m^2 + -] (smaller first), then the
largest pad angle [deg] (smaller first), then the attempt's index: a total order,
the same whatever order the attempts ran in.

**Near-duplicates**: going down that order, a kept grasp repeats an earlier distinct
one when every contact point is within ``contact_mm`` of the same contact's point of
it (default 5 mm), the wrist positions are within ``wrist_mm`` (default 10 mm) and the
wrist orientations within ``wrist_deg`` (default 15 deg, the angle of R_a^T R_b).
It is then ``duplicate_of`` that grasp and gets no rank; the distinct kept grasps are
ranked 1, 2, ... in the order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..solver import COAL_PENETRATION_TOL


@dataclass(frozen=True)
class Tolerances:
    """When two grasps are the same grasp: contact points [mm], wrist position [mm] and
    wrist orientation [deg] (see the module docstring)."""

    contact_mm: float = 5.0
    wrist_mm: float = 10.0
    wrist_deg: float = 15.0


def is_kept(row: dict, simulated: bool) -> bool:
    """Whether an attempt's row is a grasp of the set (module docstring)."""
    pen = row.get("max_penetration_m")
    ok = bool(row.get("converged")) and pen is not None and pen <= COAL_PENETRATION_TOL
    return ok and (not simulated or row.get("sim_success") is True)


def order_key(row: dict) -> tuple:
    """The sort key of the module docstring's order (smaller is better)."""
    eps = row.get("epsilon_l1")
    j = (row.get("J1_m2") or 0.0) + abs(row.get("J2") or 0.0)
    pad = row.get("pad_angle_max_deg")
    return (not row.get("force_closure"), -(eps if eps is not None else -np.inf), j,
            pad if pad is not None else np.inf, row["index"])  # fmt: skip


def _rotation(pose) -> np.ndarray:
    """The rotation matrix of an (x y z qx qy qz qw) pose."""
    x, y, z, w = np.asarray(pose[3:7], dtype=float) / np.linalg.norm(pose[3:7])
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def _features(row: dict) -> tuple:
    """(contact points (k, 3) [m], wrist pose, wrist rotation) of an index row."""
    w = np.asarray(row["wrist_pose"], dtype=float)
    points = np.asarray(row["contact_points_m"], dtype=float).reshape(-1, 3)
    return points, w, _rotation(w)


def _repeats(features: tuple, others: list[tuple], tol: Tolerances) -> np.ndarray:
    """For each of ``others`` (features of grasps with as many contacts), whether the
    grasp of ``features`` repeats it (the module docstring's rule), all at once."""
    p, w, R = features
    P = np.stack([o[0] for o in others])
    W = np.stack([o[1][:3] for o in others])
    Rs = np.stack([o[2] for o in others])
    close = np.max(np.linalg.norm(P - p, axis=2), axis=1) <= tol.contact_mm * 1e-3
    close &= np.linalg.norm(W - w[:3], axis=1) <= tol.wrist_mm * 1e-3
    c = (np.einsum("nij,ik->njk", Rs, R).trace(axis1=1, axis2=2) - 1.0) / 2.0
    return close & (np.degrees(np.arccos(np.clip(c, -1.0, 1.0))) <= tol.wrist_deg)


def same_grasp(a: dict, b: dict, tol: Tolerances) -> bool:
    """Whether rows ``a`` and ``b`` hold the same grasp within ``tol``."""
    fa, fb = _features(a), _features(b)
    return fa[0].shape == fb[0].shape and bool(_repeats(fa, [fb], tol)[0])


class _Distinct:
    """The distinct grasps found so far: a new grasp is compared with all of them at
    once (a loop of :func:`same_grasp` made ranking K = 1000 attempts cost ~10 s,
    quadratic in K), by the same rule."""

    def __init__(self) -> None:
        self.rows: list[dict] = []
        self._features: list[tuple] = []

    def first_same(self, row: dict, tol: Tolerances) -> dict | None:
        """The first distinct grasp that ``row`` repeats, or None (``row`` is then
        distinct, and kept)."""
        f = _features(row)
        shaped = [i for i, g in enumerate(self._features) if g[0].shape == f[0].shape]
        if shaped:
            hits = np.flatnonzero(_repeats(f, [self._features[i] for i in shaped], tol))
            if len(hits):
                return self.rows[shaped[hits[0]]]
        self.rows.append(row)
        self._features.append(f)
        return None


def rank_rows(rows: list[dict], simulated: bool, tol: Tolerances | None = None) -> list[dict]:
    """``rows`` with ``kept``, ``rank`` and ``duplicate_of`` set (new dicts, same order)."""
    tol = Tolerances() if tol is None else tol
    out = [dict(r, kept=is_kept(r, simulated), rank=None, duplicate_of=None) for r in rows]
    distinct = _Distinct()
    for r in sorted((r for r in out if r["kept"]), key=order_key):
        first = distinct.first_same(r, tol)
        if first is None:
            r["rank"] = len(distinct.rows)
        else:
            r["duplicate_of"] = first["id"]
    return out


__all__ = ["Tolerances", "is_kept", "order_key", "rank_rows", "same_grasp"]
