"""Non-interpenetration of the hand and the object as smooth NLP constraints.

Two convex sets are disjoint (or touch) iff a plane separates them.  For every
collision shape L of the hand (phalanges, palm) the NLP carries a unit normal
n_L and an offset b_L with

    max_{x in L} n_L^T x  <=  b_L  <=  min_{y in O} n_L^T y,      n_L^T n_L = 1,

both sides written with support functions in closed form, so the constraints
are smooth and have exact derivatives (no distance function with its kinks):

* a hand cylinder of radius r between axis end points A, B is bounded by its
  capsule: n^T A + r <= b and n^T B + r <= b (the capsule contains the
  cylinder, so this is conservative by at most the cap beyond each end);
* a hand capsule: the same, exactly; a sphere: n^T c + r <= b; a box: its 8
  corners;
* the object side: :meth:`pingrasp.objects.GraspObject.lower_support`.

Units: metres.  The independent check is coal's (see :mod:`pingrasp.verify`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from ..model.hand import Hand

log = logging.getLogger(__name__)
MODES = ("off", "final", "all")


@dataclass(frozen=True)
class HandPrimitive:
    """A collision shape of the hand as support points and a radius, fixed in a joint frame.

    max_{x in shape} n^T x = max_k n^T (oMi * points[k]) + radius, for unit n.
    """

    name: str
    link: str
    joint: int
    points: np.ndarray  # (k, 3) in the parent joint frame [m]
    radius: float  # [m]
    exact: bool  # False where the support bounds the shape (cylinder -> capsule)


def hand_primitives(hand: Hand) -> list[HandPrimitive]:
    """The hand's collision geometry as primitives; meshes are skipped with a warning."""
    out = []
    model = hand.model
    for g in hand.collision_model.geometryObjects:
        kind = type(g.geometry).__name__
        M = g.placement  # in the parent joint frame
        link = model.frames[g.parentFrame].name
        if kind in ("Cylinder", "Capsule"):
            h = g.geometry.halfLength
            pts = np.array([M.act(np.array([0, 0, s * h])) for s in (-1.0, 1.0)])
            out.append(
                HandPrimitive(
                    g.name, link, g.parentJoint, pts, g.geometry.radius, kind == "Capsule"
                )
            )
        elif kind == "Sphere":
            out.append(
                HandPrimitive(
                    g.name, link, g.parentJoint, M.translation[None, :], g.geometry.radius, True
                )
            )
        elif kind == "Box":
            hs = g.geometry.halfSide
            corners = [
                M.act(np.array([sx, sy, sz]) * hs)
                for sx in (-1, 1)
                for sy in (-1, 1)
                for sz in (-1, 1)
            ]
            out.append(HandPrimitive(g.name, link, g.parentJoint, np.array(corners), 0.0, True))
        else:
            log.warning("non-interpenetration: skipping %s (%s) of link %s", g.name, kind, link)
    return out


# Penetration the constraints tolerate [m]. A closed contact (J1 = 0) of a digit on the
# object is a touching configuration: with a zero tolerance it sits on the boundary of
# the feasible set, where the interior-point method can only approach it (J1 stalls
# near 1e-13 after ~1000 iterations); a micrometre makes it strictly feasible.
PENETRATION_TOLERANCE = 1e-6


class SeparationConstraints:
    """Adds the separating-plane variables and constraints of one node to an NLP under construction.

    Each shape and the object may overlap by at most ``tolerance`` [m] along n.
    """

    def __init__(
        self,
        hand: Hand,
        object_type,
        tolerance: float = PENETRATION_TOLERANCE,
        exclude: tuple[str, ...] = (),
    ):
        self.hand = hand
        self.object_type = object_type
        self.primitives = [p for p in hand_primitives(hand) if p.link not in exclude]
        self.excluded = tuple(exclude)
        self.tolerance = float(tolerance)

    @property
    def n_variables(self) -> int:
        return 4 * len(self.primitives)

    def build(self, oMi: list, P_obj, add, skip=()) -> list[tuple[HandPrimitive, ca.SX, list[int]]]:
        """Planes of one node for placements ``oMi``.

        ``add(expr, lower, upper)`` appends constraint rows and returns their
        indices; shapes named in ``skip`` get no plane.  Returns, per shape, the
        new variables [n; b] and the rows they enter, so a solve can switch a
        plane off (rows relaxed, variables fixed).
        """
        out = []
        half = self.tolerance / 2
        for prim in self.primitives:
            if prim.name in skip:
                continue
            v = ca.SX.sym(f"sep_{prim.name}", 4)
            n, b = v[:3], v[3]
            R, p = oMi[prim.joint]
            rows = add(ca.dot(n, n) - 1, 0.0, 0.0)
            for pt in prim.points:
                rows += add(ca.dot(n, p + R @ ca.DM(pt)) + prim.radius - b, -np.inf, half)
            for s in self.object_type.lower_support(n, P_obj):
                rows += add(s - b, -half, np.inf)
            out.append((prim, v, rows))
        return out

    def initial_guess(self, q: np.ndarray, obj) -> np.ndarray:
        """Planes between each shape and the object centre, at configuration q."""
        model = self.hand.model
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        out = []
        for prim in self.primitives:
            M = data.oMi[prim.joint]
            pts = np.array([M.act(pt) for pt in prim.points])
            centre = pts.mean(axis=0)
            n = obj.position - centre
            nn = np.linalg.norm(n)
            n = n / nn if nn > 1e-12 else np.array([0.0, 0.0, 1.0])
            hi = float(np.max(pts @ n) + prim.radius)
            supports = self.object_type.lower_support(ca.DM(n), ca.DM(obj.params()))
            lo = min(float(v) for v in supports)
            out.append(np.r_[n, 0.5 * (hi + lo)])
        return np.concatenate(out) if out else np.zeros(0)
