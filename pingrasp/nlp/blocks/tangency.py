"""Tangential contact J2, paper Eq. (5): each finger normal pointing at the object's centre."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .base import Block, Construction


def tangential_contact(obj, points, normals, P):
    """Tangential contact J2 = sum_i (1 + d_i^T n_i / (|d_i| |n_i|)) [-], paper Eq. (5).

    d_i runs from the object centre (a cylinder: its axis) to rho_i, n_i is the
    outward normal of the finger surface at rho_i; each term is 1 + cos(alpha_i),
    zero when the finger normal points at the centre.
    """
    total = 0
    for x, n in zip(points, normals, strict=True):
        d = obj.centre_direction(x, P)
        total = total + 1 + ca.dot(d, n) / (ca.sqrt(ca.dot(d, d)) * ca.sqrt(ca.dot(n, n)))
    return total


@dataclass(frozen=True, eq=False)
class Tangency(Block):
    """The objective term J2 at the final node's contact points and normals."""

    term = "J2"

    def terminal(self, c: Construction) -> None:
        c.terms[self.term] = tangential_contact(c.object_type, c.points, c.normals, c.P_obj)
