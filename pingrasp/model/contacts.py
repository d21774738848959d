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
* sphere (radius r): a = azimuth, b = elevation [rad], b in [-pi/2, pi/2];
* box_face (one face of a box link, the one its pad faces): a, b = the in-face
  coordinates [m] along the face's x and y from its centre, each within
  (1 - BOX_FACE_MARGIN) of the face's half-extent, so that a contact stays off the
  edges (10 % of each half-extent: 4.1 and 5.0 mm on the human hand's palm); the
  normal is the face's, constant.

Each returns the point and the outward unit normal in the link frame; the
primitive's placement in the link frame comes from the collision geometry (for a
box face: the face's frame, see :class:`~pingrasp.model.hand.ContactSurface`).

A surface's pad (the spec's ``[pads]``) is a cone of allowed outward normals:
:func:`pad_cosine` is n(xi) . direction, which the NLP bounds below by
cos(half_angle); :func:`pad_start` is the xi at the pad's centre (a start inside it).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .hand import BOX_FACE_MARGIN, ContactSurface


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
    elif surface.kind == "box_face":
        n_loc = ca.DM([0.0, 0.0, 1.0])
        x_loc = ca.vertcat(a, b, 0)
    else:  # pragma: no cover - rejected when the hand is loaded
        raise ValueError(f"unsupported contact surface {surface.kind!r}")
    T = surface.placement
    R, p = ca.DM(T[:3, :3]), ca.DM(T[:3, 3])
    return p + R @ x_loc, R @ n_loc


def surface_bounds(surface: ContactSurface) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of xi = (a, b). The angle a is left within +-2 pi (two turns) to avoid a seam;
    a box face's (a, b) [m] within its half-extents less the margin; a sphere fitted to a
    mesh (x axis its pad direction) within its contact cap |a| <= A_a, |b| <= A_b
    (:class:`~pingrasp.model.fit.SurfaceFit`), over the true mesh."""
    if surface.kind == "box_face":
        h = (1.0 - BOX_FACE_MARGIN) * np.asarray(surface.half_extents, dtype=float)
        return -h, h.copy()
    if surface.fit is not None:  # a sphere fitted to a mesh: its contact cap only
        h = np.asarray(surface.fit.half_angles, dtype=float)
        return -h, h.copy()
    if surface.kind == "cylinder":
        hb = surface.half_length
    elif surface.kind == "capsule":
        hb = surface.half_length + surface.radius * math.pi / 2
    else:
        hb = math.pi / 2
    return np.array([-2 * math.pi, -hb]), np.array([2 * math.pi, hb])


#: :func:`surface_point` of a surface's shape as one CasADi function, by that shape
_NUMERIC: dict[tuple, ca.Function] = {}


def surface_point_numeric(surface: ContactSurface, xi) -> tuple[np.ndarray, np.ndarray]:
    """:func:`surface_point` at numeric ``xi``: (rho, n) as arrays (3,).

    Evaluated by a CasADi function of :func:`surface_point`'s expressions, made once per
    surface shape (kind, sizes, placement): the same operations as on DM numbers, about
    a fifth of the time (a plan attempt asks for it some ten times).
    """
    key = (surface.kind, surface.radius, surface.half_length, surface.placement.tobytes())
    f = _NUMERIC.get(key)
    if f is None:
        if len(_NUMERIC) >= 4096:  # many hands in one process: start the cache again
            _NUMERIC.clear()
        s = ca.SX.sym("xi", 2)
        f = _NUMERIC[key] = ca.Function("surface_point", [s], list(surface_point(surface, s)))
    x, n = f(np.asarray(xi, dtype=float).reshape(2))
    return np.array(x).ravel(), np.array(n).ravel()


def facing_angle(surface: ContactSurface, direction_in_link: np.ndarray) -> float:
    """The angle a whose outward normal (at b = 0) best faces a direction given in the link frame.

    Used for the initial guess: the contact starts on the side of the digit that
    faces the object.  A box face has no angle: its start is its centre, a = 0.
    """
    if surface.kind == "box_face":
        return 0.0
    R = surface.placement[:3, :3]
    d = R.T @ np.asarray(direction_in_link, dtype=float)
    return float(np.arctan2(d[1], d[0]))


def pad_start(surface: ContactSurface) -> np.ndarray:
    """xi (2,) at the centre of the surface's pad: a start that satisfies it.

    Cylinder: the side's normal nearest the pad's direction d (a = its azimuth in the
    primitive's frame, b = 0); capsule: the same if that point is within the pad, else
    the point of a cap whose normal is d; sphere: d's azimuth and elevation; box face:
    its centre (0, 0).  Raises ValueError for a surface without a pad.
    """
    if surface.pad is None:
        raise ValueError(f"contact {surface.role!r} (link {surface.link!r}) has no pad")
    if surface.kind == "box_face":
        return np.zeros(2)
    d = surface.placement[:3, :3].T @ surface.pad.direction
    a = float(np.arctan2(d[1], d[0]))
    if surface.kind == "sphere":
        return np.array([a, float(np.arcsin(np.clip(d[2], -1.0, 1.0)))])
    if surface.kind == "capsule" and math.hypot(d[0], d[1]) < math.cos(surface.pad.half_angle):
        phi = float(np.arcsin(min(1.0, abs(d[2]))))  # polar angle from the seam
        return np.array([a, math.copysign(surface.half_length + surface.radius * phi, d[2])])
    return np.array([a, 0.0])


def pad_cosine(surface: ContactSurface, xi):
    """n(xi) . pad direction (both in the link frame), a CasADi expression of xi.

    The contact lies on the pad where it is >= cos(pad.half_angle).  Raises ValueError
    for a surface without a pad.
    """
    if surface.pad is None:
        raise ValueError(f"contact {surface.role!r} (link {surface.link!r}) has no pad")
    _, n = surface_point(surface, xi)
    return ca.dot(n, ca.DM(surface.pad.direction))
