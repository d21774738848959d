"""The objectives of the paper: contact closure J1 (Eq. 4) and tangential contact J2 (Eq. 5)."""

from __future__ import annotations

import casadi as ca

from ..model.objects import GraspObject

OBJECTIVES = ("j1", "j1+j2")


def contact_closure(obj: type[GraspObject], points, P):
    """Contact closure J1 = sum_i g_i^T g_i [m^2], paper Eq. (4).

    g_i is the vector from the contact point rho_i (world frame) to the closest
    point of the object surface; ``points`` is a list of 3-vectors, ``P`` the
    object's parameter vector.
    """
    total = 0
    for x in points:
        g = obj.residual(x, P)
        total = total + ca.dot(g, g)
    return total


def tangential_contact(obj: type[GraspObject], points, normals, P):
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


def check_objective(name: str) -> str:
    from ..exceptions import ScenarioError

    key = str(name).lower().replace(" ", "")
    if key not in OBJECTIVES:
        raise ScenarioError(f"objective must be one of {list(OBJECTIVES)}, got {name!r}")
    return key
