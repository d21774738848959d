"""Contact closure J1, paper Eq. (4): the squared gaps between the contact points and the object."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .base import Block, Construction


def contact_closure(obj, points, P):
    """Contact closure J1 = sum_i g_i^T g_i [m^2], paper Eq. (4).

    g_i is the vector from the contact point rho_i (world frame) to the closest
    point of the object surface; ``obj`` the object type, ``points`` a list of
    3-vectors, ``P`` the object's parameter vector.
    """
    total = 0
    for x in points:
        g = obj.residual(x, P)
        total = total + ca.dot(g, g)
    return total


@dataclass(frozen=True, eq=False)
class Closure(Block):
    """The objective term J1 at the final node's contact points."""

    term = "J1"

    def terminal(self, c: Construction) -> None:
        c.terms[self.term] = contact_closure(c.object_type, c.points, c.P_obj)
