"""Ranking: kept grasps, their order, near-duplicates collapsed within the tolerances."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pingrasp.study.plan.ranking import Tolerances, is_kept, order_key, rank_rows, same_grasp


def _pose(p, rpy=(0, 0, 0)):
    return pin.SE3ToXYZQUAT(pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.asarray(p, float))).tolist()


def _row(i, eps, fc=True, points=(0, 0, 0.03), wrist=(0, 0, 0.1), rpy=(0, 0, 0), **kw):
    base = {"id": f"r{i}", "index": i, "converged": True, "max_penetration_m": 0.0,
            "force_closure": fc, "epsilon_l1": eps, "J1_m2": 0.0, "J2": 0.0,
            "pad_angle_max_deg": 10.0, "sim_success": None,
            "contact_points_m": list(points) * 2, "wrist_pose": _pose(wrist, rpy)}  # fmt: skip
    return {**base, **kw}


def test_kept_needs_convergence_no_penetration_and_the_simulation_when_simulated():
    assert is_kept(_row(0, 0.1), simulated=False)
    assert not is_kept(_row(0, 0.1, converged=False), simulated=False)
    assert not is_kept(_row(0, 0.1, max_penetration_m=2e-5), simulated=False)
    assert not is_kept(_row(0, 0.1, max_penetration_m=None), simulated=False)
    assert not is_kept(_row(0, 0.1), simulated=True)
    assert is_kept(_row(0, 0.1, sim_success=True), simulated=True)


def test_order_force_closure_then_epsilon_then_index():
    rows = [_row(0, 0.0, fc=False), _row(1, 0.05), _row(2, 0.2), _row(3, 0.05)]
    assert [r["id"] for r in sorted(rows, key=order_key)] == ["r2", "r1", "r3", "r0"]


def test_near_duplicates_collapse_onto_the_better_grasp():
    tol = Tolerances(contact_mm=5.0, wrist_mm=10.0, wrist_deg=15.0)
    rows = [
        _row(0, 0.10),
        _row(1, 0.20, points=(0.004, 0, 0.03)),  # 4 mm away: the same grasp, better
        _row(2, 0.30, points=(0.006, 0, 0.03)),  # 6 mm from r0, 2 mm from r1
        _row(3, 0.05, wrist=(0, 0.02, 0.1)),  # same contacts, wrist 2 cm away: another
        _row(4, 0.04, rpy=(0, 0, np.radians(30))),  # wrist turned 30 deg: another
        _row(5, 0.50, converged=False),  # not kept: no rank, no duplicate
    ]
    out = {r["id"]: r for r in rank_rows(rows, simulated=False, tol=tol)}
    assert out["r2"]["rank"] == 1 and out["r2"]["duplicate_of"] is None
    assert out["r1"]["duplicate_of"] == "r2" and out["r1"]["rank"] is None
    assert out["r0"]["rank"] == 2  # 6 mm from r2: distinct from it (r1 is not a reference)
    assert out["r3"]["rank"] == 3 and out["r4"]["rank"] == 4
    assert out["r5"]["kept"] is False and out["r5"]["rank"] is None
    assert same_grasp(rows[0], rows[1], tol) and not same_grasp(rows[0], rows[3], tol)
    wide = rank_rows(rows, simulated=False, tol=Tolerances(contact_mm=10.0))
    assert sum(r["rank"] is not None for r in wide) == 3  # r0, r1, r2 one grasp now


def _same(a, b, tol) -> bool:
    """The module docstring's rule, written here with Pinocchio (the test's own oracle)."""
    pa = np.reshape(a["contact_points_m"], (-1, 3))
    pb = np.reshape(b["contact_points_m"], (-1, 3))
    if pa.shape != pb.shape or np.linalg.norm(pa - pb, axis=1).max() > tol.contact_mm * 1e-3:
        return False
    ma, mb = (pin.XYZQUATToSE3(np.array(r["wrist_pose"])) for r in (a, b))
    if np.linalg.norm(ma.translation - mb.translation) > tol.wrist_mm * 1e-3:
        return False
    return np.degrees(np.linalg.norm(pin.log3(ma.rotation.T @ mb.rotation))) <= tol.wrist_deg


def test_the_duplicate_search_is_the_pairwise_rule():
    """rank_rows compares a grasp with every distinct one at once; the result is that
    of the rule applied to each in turn, on crowded random rows (many near pairs)."""
    rng = np.random.default_rng(3)
    tol = Tolerances()
    rows = [_row(i, float(rng.uniform(0, 0.2)), points=rng.normal(0, 0.004, 3) + (0, 0, 0.03),
                 wrist=rng.normal(0, 0.008, 3) + (0, 0, 0.1), rpy=rng.normal(0, 0.2, 3))
            for i in range(300)]  # fmt: skip
    rows.append(_row(300, 0.1, contact_points_m=[0.0, 0.0, 0.03]))  # one contact only
    distinct, expected = [], {}
    for r in sorted(rows, key=order_key):
        first = next((d for d in distinct if _same(r, d, tol)), None)
        assert (first is not None) == any(same_grasp(r, d, tol) for d in distinct)
        if first is None:
            distinct.append(r)
        expected[r["id"]] = (len(distinct) if first is None else None,
                             None if first is None else first["id"])  # fmt: skip
    got = {r["id"]: (r["rank"], r["duplicate_of"]) for r in rank_rows(rows, False, tol)}
    assert got == expected
    assert 20 < len(distinct) < 280  # both outcomes are common
