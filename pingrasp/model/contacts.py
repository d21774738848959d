"""Contact points rho on a contact link's surface, as functions of two surface coordinates.

Paper §2.2: a contact point rho is constrained to lie on the finger digit
surface and is defined in the digit's coordinate system.  Here rho is not a
free 3-vector with an equality constraint but a parametrisation of the surface
itself, so the constraint holds exactly and the NLP has two unknowns per
contact, ``xi = (a, b)``:

* cylinder (radius r, half-length h, axis z of the primitive): a = angle around
  the axis [rad], b = position along it [m], b in [-h, h];
* capsule (a cylinder with hemispherical caps): a = angle, b = arc length along
  the generatrix [m], b in [-(h + r pi/2), h + r pi/2]; on |b| <= h a cylinder,
  beyond it the cap, reached at polar angle (|b| - h)/r (C1 across the seam);
* sphere (radius r): a = azimuth, b = elevation [rad], b in [-pi/2, pi/2].

Each returns the point and the outward unit normal in the link frame; the
primitive's placement in the link frame comes from the collision geometry.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .hand import ContactSurface


def surface_point(surface: ContactSurface, xi):
    """(rho, n): point [m] and outward unit normal on the surface, in the link frame."""
    a, b = xi[0], xi[1]
    r, h = surface.radius, surface.half_length
    ca_, sa = ca.cos(a), ca.sin(a)
    if surface.kind == "cylinder":
        n_loc = ca.vertcat(ca_, sa, 0)
        x_loc = ca.vertcat(r * ca_, r * sa, b)
    elif surface.kind == "sphere":
        cb, sb = ca.cos(b), ca.sin(b)
        n_loc = ca.vertcat(cb * ca_, cb * sa, sb)
        x_loc = r * n_loc
    elif surface.kind == "capsule":
        over = ca.fmax(ca.fabs(b) - h, 0.0)
        phi = over / r  # polar angle on the cap, 0 at the seam
        s = ca.sign(b)
        n_loc = ca.vertcat(ca.cos(phi) * ca_, ca.cos(phi) * sa, s * ca.sin(phi))
        centre = ca.vertcat(0, 0, ca.fmin(ca.fmax(b, -h), h))
        x_loc = centre + r * n_loc
    else:  # pragma: no cover - rejected when the hand is loaded
        raise ValueError(f"unsupported contact surface {surface.kind!r}")
    T = surface.placement
    R, p = ca.DM(T[:3, :3]), ca.DM(T[:3, 3])
    return p + R @ x_loc, R @ n_loc


def surface_bounds(surface: ContactSurface) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of xi = (a, b). The angle a is left within +-2 pi (two turns) to avoid a seam."""
    if surface.kind == "cylinder":
        hb = surface.half_length
    elif surface.kind == "capsule":
        hb = surface.half_length + surface.radius * math.pi / 2
    else:
        hb = math.pi / 2
    return np.array([-2 * math.pi, -hb]), np.array([2 * math.pi, hb])


def surface_point_numeric(surface: ContactSurface, xi) -> tuple[np.ndarray, np.ndarray]:
    x, n = surface_point(surface, ca.DM(np.asarray(xi, dtype=float)))
    return np.array(x).ravel(), np.array(n).ravel()


def facing_angle(surface: ContactSurface, direction_in_link: np.ndarray) -> float:
    """The angle a whose outward normal (at b = 0) best faces a direction given in the link frame.

    Used for the initial guess: the contact starts on the side of the digit that
    faces the object.
    """
    R = surface.placement[:3, :3]
    d = R.T @ np.asarray(direction_in_link, dtype=float)
    return float(np.arctan2(d[1], d[0]))
