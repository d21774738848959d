"""Joint limits and per-node increment bounds: the bounds of the F_d chain's unknowns.

* Joint limits at every node: q_lo <= q_n <= q_hi in Pinocchio's layout, the
  URDF's limits for the joints' coordinates, unbounded for the wrist (free flyer).
* Increment bounds, so that the motion is a reach over N nodes and not a jump:
  |w_n| <= translation / N [m] and rotation / N [rad] per wrist component,
  |a_n| <= synergy / N per synergy amplitude or joint / N [rad] per joint
  increment of the full model (:class:`~pingrasp.nlp.options.ReachBounds`
  holds the totals).
"""

from __future__ import annotations

import fnmatch

import numpy as np

from ...exceptions import ScenarioError
from ..options import ReachBounds


def joint_q_indices(hand) -> np.ndarray:
    """q index of each joint coordinate (v order), -1 where q is not the coordinate."""
    out = -np.ones(hand.n_joints, dtype=int)
    m = hand.model
    for name in hand.joint_names:
        j = m.joints[m.getJointId(name)]
        if j.nq == j.nv:
            out[j.idx_v - 6 : j.idx_v - 6 + j.nv] = range(j.idx_q, j.idx_q + j.nq)
    return out


def configuration_bounds(hand) -> tuple[np.ndarray, np.ndarray]:
    """(q_lo, q_hi) [rad, m] in Pinocchio's layout; +-inf where q is not limited."""
    nq = hand.model.nq
    q_lo, q_hi = np.full(nq, -np.inf), np.full(nq, np.inf)
    jq = joint_q_indices(hand)
    valid = jq >= 0
    q_lo[jq[valid]] = hand.lower[valid]
    q_hi[jq[valid]] = hand.upper[valid]
    return q_lo, q_hi


def increment_bounds(bounds: ReachBounds, nodes: int, synergy: bool) -> tuple[np.ndarray, float]:
    """(per-node bound of the 6 wrist components, of each amplitude or joint increment)."""
    w_step = np.r_[np.full(3, bounds.translation / nodes), np.full(3, bounds.rotation / nodes)]
    a_step = (bounds.synergy if synergy else bounds.joint) / nodes
    return w_step, a_step


def residual_bound(
    bounds: ReachBounds, nodes: int, synergy: bool, joint_names: list[str]
) -> np.ndarray:
    """Per-node bound of each joint's residual off the synergies [rad], in the order of
    ``joint_names``: r / N on the joints ``bounds.residual_joints`` names (every joint
    if it names none), 0 elsewhere; all 0 for the full model or without a residual.
    ScenarioError for a name or pattern that matches no joint."""
    step = np.zeros(len(joint_names))
    if not synergy or bounds.residual <= 0:
        return step
    patterns = bounds.residual_joints or ("*",)
    for pattern in patterns:
        hit = [k for k, name in enumerate(joint_names) if fnmatch.fnmatchcase(name, pattern)]
        if not hit:
            raise ScenarioError(
                f"[bounds] residual_joints: {pattern!r} matches no joint of the hand "
                f"(its joints: {', '.join(joint_names)})"
            )
        step[hit] = bounds.residual / nodes
    return step
