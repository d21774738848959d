"""A grasp that holds: contacts on the pads, forces that resist every disturbance of a set.

Two blocks, both after the nodes (at the final posture q_N), in a problem built with
``grasp = "hold"`` (docs/formulation.md, "Hold"):

* :class:`PadCones`: each contact's outward surface normal n_i (link frame) within
  its pad's cone, n_i . d_i >= cos(theta_i), d_i the pad's direction and theta_i
  its half-angle (the hand spec's ``[pads]``) [-]: the digit touches with its pulp,
  not its side or back.
* :class:`HoldForces`: force closure by construction.  For each disturbance wrench
  w_j of a set, unknown contact forces inside linearised friction cones balance it:

      sum_i sum_k lambda_jik [e_ik; (rho_i - c) x e_ik / L] + w_j = 0     (6 rows)
      sum_i sum_k lambda_jik <= 1,   lambda_jik >= 0                        (1 row)

  e_ik = n_i + mu' (cos(2 pi k / m) t1_i + sin(2 pi k / m) t2_i) is edge k of
  contact i's cone (unit normal component; n_i the finger's outward normal, which
  points into the object at a closed contact; t1_i, t2_i a tangent basis turning
  with the contact), c the object's centre, L its characteristic length [m], mu' =
  :attr:`HoldOptions.inset_mu`.  Forces are in units of ``max_force`` [N] (the
  budget row bounds each disturbance's total normal force by it) and the twelve
  disturbances are +-margin along the force and the torque axes, margin = weight /
  max_force.  Every w_j then lies in the grasp wrench space W_L1 of the analysis
  (:mod:`pingrasp.analysis.quality`), so W_L1 contains their convex hull (a cross-
  polytope of radius margin) and with it the ball of radius margin / sqrt(6): the
  grasp's epsilon L1 is at least that, and the grasp is in force closure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..layout import Layout
from ..options import HoldOptions
from .base import Block, Bounds, Construction, Selection

#: the disturbance wrench directions: +-x, +-y, +-z of the force, then of the torque
DIRECTIONS = np.vstack([np.eye(6), -np.eye(6)])[[0, 6, 1, 7, 2, 8, 3, 9, 4, 10, 5, 11]]
DIRECTION_NAMES = ("+fx", "-fx", "+fy", "-fy", "+fz", "-fz",
                   "+tx", "-tx", "+ty", "-ty", "+tz", "-tz")  # fmt: skip


def pad_axis(direction: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to a pad's ``direction`` (link frame).

    The contact's first tangent is n x axis: defined wherever n is within 90 degrees
    of the pad direction, i.e. on the whole pad of a half-angle below 90 degrees.
    """
    d = np.asarray(direction, dtype=float)
    helper = np.eye(3)[int(np.argmin(np.abs(d)))]
    e = np.cross(d, helper)
    return e / np.linalg.norm(e)


@dataclass(frozen=True, eq=False)
class PadCones(Block):
    """Every contact normal within its pad: rows n_i . d_i - cos(theta_i) >= 0 [-]."""

    pads: tuple  # one Pad (direction in the link frame, half_angle [rad]) per contact

    def terminal(self, c: Construction) -> None:
        cosines = []
        for k, (pad, n_local) in enumerate(zip(self.pads, c.local_normals, strict=True)):
            d = ca.DM(np.asarray(pad.direction, dtype=float))
            cosines.append(ca.dot(n_local, d))
            c.g.add("pad", cosines[-1] - math.cos(pad.half_angle), 0.0, np.inf, tag=k)
        c.outputs["pad_cosines"] = ca.vertcat(*cosines)


def cone_edges(normal, tangent, mu: float, m: int) -> list:
    """The m edges of a linearised friction cone about ``normal`` (unit), as 3-vectors."""
    t2 = ca.cross(normal, tangent)
    return [normal + mu * (math.cos(2 * math.pi * k / m) * tangent
                           + math.sin(2 * math.pi * k / m) * t2) for k in range(m)]  # fmt: skip


@dataclass(frozen=True, eq=False)
class HoldForces(Block):
    """Forces in friction cones that balance each disturbance (see the module docstring)."""

    pads: tuple
    options: HoldOptions
    closing = False  # off in the stage that first closes the grasp

    def edges(self, c: Construction) -> list:
        """The cone edges e_ik of every contact, contact by contact (3-vectors, world)."""
        out = []
        for pad, R, n_local, n in zip(self.pads, c.rotations, c.local_normals, c.normals,
                                      strict=True):  # fmt: skip
            t = R @ ca.cross(n_local, ca.DM(pad_axis(pad.direction)))
            t = t / ca.sqrt(ca.dot(t, t))
            out += cone_edges(n, t, self.options.inset_mu, self.options.edges)
        return out

    def terminal(self, c: Construction) -> None:
        centre, _, _ = c.object_type.unpack(c.P_obj)
        L = c.object_type.length_scale(c.P_obj)
        edges = self.edges(c)
        m = self.options.edges
        W = ca.horzcat(*[ca.vertcat(e, ca.cross(c.points[k // m] - centre, e) / L)
                         for k, e in enumerate(edges)])  # fmt: skip
        c.outputs["cone_edges"] = ca.horzcat(*edges)
        c.outputs["wrench_basis"] = W
        per = W.shape[1]
        for j, direction in enumerate(DIRECTIONS):
            lam = ca.SX.sym(f"forces_{j}", per)
            c.x.add("forces", lam, 0.0, np.inf, tag=j)
            w = ca.DM(self.options.margin * direction)
            c.g.add("balance", W @ lam + w, 0.0, 0.0, tag=j)
            c.g.add("force_budget", ca.sum1(lam), -np.inf, 1.0, tag=j)

    def select(self, sel: Selection, bounds: Bounds, x: Layout, g: Layout, x0) -> None:
        if not sel.hold:  # a stage that closes the grasp first: no forces
            bounds.fix(x.indices("forces"), 0.0)
            bounds.relax(np.r_[g.indices("balance"), g.indices("force_budget")])


def balancing_forces(W: np.ndarray, options: HoldOptions, floor: float = 1e-4) -> np.ndarray:
    """A start of the forces unknowns (12, n): for each disturbance w_j, the least-squares
    lambda >= 0 of W lambda = -w_j (scipy's NNLS), plus ``floor`` to start off the bounds.

    ``W`` (6, n): the wrench basis at the start's contacts.  Where the start's contacts
    cannot balance w_j, this is the closest they come, which IPOPT then moves.
    """
    from scipy.optimize import nnls

    out = []
    for direction in DIRECTIONS:
        lam, _ = nnls(np.asarray(W, dtype=float), -options.margin * direction)
        out.append(lam + floor)
    return np.vstack(out)


#: the share of the force budget a hold solve's forces start with, spread evenly over
#: every cone edge of every contact (docs/formulation.md, "How a hold solve starts")
START_SQUEEZE = 0.9


def starting_forces(W: np.ndarray, options: HoldOptions, squeeze: float = START_SQUEEZE):
    """The start of the forces unknowns (12, n): for each disturbance, ``squeeze`` of the
    budget spread evenly over the n cone edges plus (1 - ``squeeze``) times the least-
    squares balance of :func:`balancing_forces`.

    A start inside the bounds, away from lambda = 0: the NNLS balance alone puts most
    edges at 0, where IPOPT's barrier lets them grow only a little per iteration (the
    forces' stage then crawled for 100-200 iterations on the tripod plan); the even
    squeeze is what a hand does before it knows which contact will carry a push.
    """
    lam = balancing_forces(W, options, floor=0.0)
    return (1.0 - squeeze) * lam + squeeze / lam.shape[1]


def pad_angles(cosines, pads) -> dict:
    """Each contact normal's angle from its pad's direction, and the pad's half-angle [deg]."""
    cos = np.clip(np.asarray(cosines, dtype=float).ravel(), -1.0, 1.0)
    return {
        "pad_angle_deg": np.degrees(np.arccos(cos)).tolist(),
        "pad_half_angle_deg": [math.degrees(p.half_angle) for p in pads],
    }


def contact_forces(lam: np.ndarray, edges: np.ndarray, options: HoldOptions) -> dict:
    """The hold forces of a solution: per disturbance, each contact's force [N].

    ``lam`` (12, n_contacts * m): the solution's ``forces`` unknowns, disturbance by
    disturbance; ``edges`` (3, n_contacts * m): the cone edges at the solution (the
    problem's ``cone_edges`` output).  Returns ``directions`` (the disturbances'
    names), ``forces`` (12, n_contacts, 3) [N] in the world frame, ``normal`` (12,
    n_contacts) [N] their normal components, and the settings that scale them.
    """
    m = options.edges
    nc = edges.shape[1] // m
    lam = np.asarray(lam, dtype=float).reshape(len(DIRECTIONS), nc, m)
    e = np.asarray(edges, dtype=float).reshape(3, nc, m)
    forces = options.max_force * np.einsum("jik,dik->jid", lam, e)
    return {
        "directions": list(DIRECTION_NAMES),
        "forces_N": forces.tolist(),
        "normal_N": (options.max_force * lam.sum(axis=2)).tolist(),
        "max_force_N": options.max_force,
        "weight_N": options.weight,
        "margin": options.margin,
        "mu": options.mu,
        "inset_mu": options.inset_mu,
        "edges": m,
    }
