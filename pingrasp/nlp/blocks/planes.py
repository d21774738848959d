"""Non-interpenetration of the hand and the object as smooth NLP constraints (two blocks).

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
* a mesh: its convex hull reduced to at most :data:`HULL_POINTS` vertices v_k (farthest
  point sampling) and a radius r = max over the hull's vertices of the distance to the
  nearest kept one: n^T v_i <= n^T v_k + |v_i - v_k| for that k, so n^T v_k + r <= b
  bounds the whole hull (conservative by at most r, reported by
  :func:`reduced_hull`; a few mm on the Dex3-1's links);
* the object side: :meth:`pingrasp.objects.GraspObject.lower_support`.

The blocks: :class:`SeparatingPlanes` (a plane [n; b] per shape at the nodes
the problem is built for, switched off at a solve by fixing its unknowns and
relaxing its rows) and :class:`TangentPlanes` (at the final node, the plane tangent
to each contact digit at its contact point, which needs no unknowns).

Units: metres.  The independent check is coal's (see :mod:`pingrasp.analysis.verify`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin

from ...model.hand import Hand
from ...modes import Objective, Planes
from .base import Block, Bounds, Construction, Selection

log = logging.getLogger(__name__)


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


#: the collision shapes a separating plane can bound (coal's class names); any other
#: shape has no plane: see :func:`skipped_shapes`
PRIMITIVE_KINDS = ("Cylinder", "Capsule", "Sphere", "Box", "BVHModelOBBRSS")
#: most vertices of a mesh's reduced hull (one row each per plane)
HULL_POINTS = 60


def reduced_hull(vertices: np.ndarray, most: int = HULL_POINTS) -> tuple[np.ndarray, float]:
    """(points, radius): at most ``most`` of the convex hull's vertices, chosen by farthest
    point sampling, and the largest distance [m] of a hull vertex to its nearest chosen
    one: every hull vertex is within ``radius`` of a chosen point, so
    max_k n^T p_k + radius >= max_i n^T v_i for every unit n."""
    from scipy.spatial import ConvexHull

    v = np.asarray(vertices, dtype=float)
    v = v[ConvexHull(v).vertices]
    chosen = [int(np.argmax(np.linalg.norm(v - v.mean(axis=0), axis=1)))]
    near = np.linalg.norm(v - v[chosen[0]], axis=1)
    while len(chosen) < min(most, len(v)):
        chosen.append(int(np.argmax(near)))
        near = np.minimum(near, np.linalg.norm(v - v[chosen[-1]], axis=1))
    return v[chosen], float(near.max())


def skipped_shapes(hand: Hand) -> list[tuple[str, str, str]]:
    """(shape, coal class, link) of every collision shape that gets no separating plane.

    With non-interpenetration on, these links are not kept out of the object by the NLP;
    only coal's check (:mod:`pingrasp.analysis.verify`) sees them.
    """
    model = hand.model
    return [
        (g.name, type(g.geometry).__name__, model.frames[g.parentFrame].name)
        for g in hand.collision_model.geometryObjects
        if type(g.geometry).__name__ not in PRIMITIVE_KINDS
    ]


def hand_primitives(hand: Hand) -> list[HandPrimitive]:
    """The hand's collision geometry as primitives; meshes are skipped with a warning
    (:func:`skipped_shapes` lists them)."""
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
        elif kind == "BVHModelOBBRSS":
            pts, r = reduced_hull(np.asarray(g.geometry.vertices(), dtype=float))
            pts = pts @ M.rotation.T + M.translation
            out.append(HandPrimitive(g.name, link, g.parentJoint, pts, r, r == 0.0))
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
        #: links with a collision shape but no separating plane (meshes, ``exclude``)
        self.unconstrained_links = tuple(
            sorted({link for _, _, link in skipped_shapes(hand)} | set(exclude))
        )
        self.tolerance = float(tolerance)
        # min_{y in O} n^T y of a numeric n and object: one CasADi function (the plane
        # guess of every solve asks for it per shape; DM arithmetic was most of its cost)
        n, P = ca.SX.sym("n", 3), ca.SX.sym("P", object_type.n_params())
        self.lowest_support = ca.Function(
            "lowest_support", [n, P], [ca.mmin(ca.vertcat(*object_type.lower_support(n, P)))]
        )
        # ... and of every shape's n at once (3 x shapes -> 1 x shapes): one call of some
        # 80 us where one per shape was most of the guess's time
        self._lowest_supports = self.lowest_support.map(max(len(self.primitives), 1))

    @property
    def n_variables(self) -> int:
        return 4 * len(self.primitives)

    def plane(self, prim: HandPrimitive, oMi: list, P_obj) -> tuple[ca.SX, list[tuple]]:
        """The plane of one shape at joint placements ``oMi``: its unknowns [n; b] and rows.

        Rows, as (expression, lower, upper): n^T n = 1; every support point of the
        shape behind the plane (n^T x + r - b <= tolerance / 2); the object in front
        of it (min_{y in O} n^T y - b >= -tolerance / 2).
        """
        half = self.tolerance / 2
        v = ca.SX.sym(f"sep_{prim.name}", 4)
        n, b = v[:3], v[3]
        R, p = oMi[prim.joint]
        rows = [(ca.dot(n, n) - 1, 0.0, 0.0)]
        for pt in prim.points:
            rows.append((ca.dot(n, p + R @ ca.DM(pt)) + prim.radius - b, -np.inf, half))
        for s in self.object_type.lower_support(n, P_obj):
            rows.append((s - b, -half, np.inf))
        return v, rows

    def initial_guess(self, q: np.ndarray, obj) -> np.ndarray:
        """Planes between each shape and the object centre, at configuration q."""
        model = self.hand.model
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        if not self.primitives:
            return np.zeros(0)
        normals, highest = [], []
        for prim in self.primitives:
            M = data.oMi[prim.joint]
            pts = np.array([M.act(pt) for pt in prim.points])
            centre = pts.mean(axis=0)
            n = obj.position - centre
            nn = np.linalg.norm(n)
            n = n / nn if nn > 1e-12 else np.array([0.0, 0.0, 1.0])
            normals.append(n)
            highest.append(float(np.max(pts @ n) + prim.radius))
        N = np.array(normals)
        lowest = np.array(self._lowest_supports(N.T, obj.params())).ravel()
        b = 0.5 * (np.array(highest) + lowest)
        return np.hstack([N, b[:, None]]).ravel()


@dataclass(frozen=True, eq=False)
class TangentPlanes(Block):
    """Non-interpenetration of each contact digit at the final node, by its tangent plane.

    The plane tangent to the digit at rho_i (the digit, convex, lies behind it)
    must have the object in front of it, up to the tolerance:
    min_{y in O} n_i^T y - n_i^T rho_i >= -tolerance / 2.  A closed tangential
    contact has slack tolerance / 2 in it (a free plane of the digit would be
    exactly active there).  Needed with J1 alone; with J1 + J2 on an object whose
    closed contacts are tangent (:attr:`GraspObject.tangent_at_closure`) the rows
    are off: at J1 = J2 = 0 a digit and the object touch with opposite normals and
    are separated by their common tangent plane, and a row there sits at the
    solution with a zero multiplier (no strict complementarity) and stalled IPOPT
    on half of the paper's rows.
    """

    tolerance: float = PENETRATION_TOLERANCE
    #: whether the object's closed contacts are tangent (rows off under J1 + J2)
    tangent_at_closure: bool = True
    closing = False  # off in the stage that first closes the grasp

    def terminal(self, c: Construction) -> None:
        half = self.tolerance / 2
        for k, (x, n) in enumerate(zip(c.points, c.normals, strict=True)):
            for s_lo in c.object_type.lower_support(n, c.P_obj):
                c.g.add("tangent", s_lo - ca.dot(n, x), -half, np.inf, c.nodes, tag=k)

    def select(self, sel: Selection, bounds: Bounds, x, g, x0) -> None:
        if sel.planes is Planes.OFF or (
            sel.objective is Objective.J1_J2 and self.tangent_at_closure
        ):
            bounds.relax(g.indices("tangent"))


@dataclass(frozen=True, eq=False)
class SeparatingPlanes(Block):
    """A separating plane [n_L; b_L] between each hand shape L and the object (see above).

    Built at the nodes ``built`` asks for (the final node, or all); at the final node
    the contact digits' shapes are left out (``skip``): the tangent planes stand in for
    them.  At a solve, the planes of the nodes that the solve's mode does not cover
    are off: their unknowns fixed at the start's values, their rows relaxed.
    """

    separation: SeparationConstraints
    built: Planes
    skip: frozenset = field(default_factory=frozenset)
    closing = False  # off in the stage that first closes the grasp

    def terminal(self, c: Construction) -> None:
        for node in self.built.nodes(c.nodes):
            oMn = c.final_placements() if node == c.nodes else c.kin.placements(c.q[node])
            for prim in self.separation.primitives:
                if node == c.nodes and prim.name in self.skip:
                    continue
                v, rows = self.separation.plane(prim, oMn, c.P_obj)
                for expr, lower, upper in rows:
                    c.g.add("plane", expr, lower, upper, node, tag=prim.name)
                c.x.add("plane", v, -np.inf, np.inf, node, tag=prim.name)

    def select(self, sel: Selection, bounds: Bounds, x, g, x0) -> None:
        active = set(sel.planes.nodes(len(x.select("configuration"))))
        for b in x.select("plane"):
            if b.node not in active:
                bounds.fix(b.slice, x0[b.slice])
                bounds.relax(g.indices("plane", b.node, b.tag))
