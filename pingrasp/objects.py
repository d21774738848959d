"""Objects to grasp: their surfaces as CasADi expressions, their coal shapes for checking.

An object has a pose (position ``p`` [m], rotation ``R``) and dimensions [m].
Inside the NLP these are parameters, packed as ``[p (3), R column-major (9),
dims]``, so one NLP serves every pose and size of a shape.  Each shape gives,
for a point x in the world:

* ``residual(x)``: g, the vector from x to the closest point of the surface
  (paper Eq. (4): J1 = sum g^T g);
* ``centre_direction(x)``: d, from the object's centre to x (for a cylinder:
  from its axis, perpendicular to it; paper Eq. (5)).

A further shape joins by subclassing :class:`GraspObject` and registering in
``OBJECT_TYPES``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import coal
import numpy as np

from .exceptions import ScenarioError


def rotation_from_rpy(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), as URDF's rpy."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass
class GraspObject:
    """Base class: a rigid object with a pose and dimensions (SI units)."""

    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))

    kind: ClassVar[str] = ""
    dim_names: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self):
        self.position = np.asarray(self.position, dtype=float).reshape(3)
        self.rotation = np.asarray(self.rotation, dtype=float).reshape(3, 3)
        if not np.all(np.isfinite(self.position)):
            raise ScenarioError(f"{self.kind} position must be finite, got {self.position}")
        if not np.all(np.isfinite(self.rotation)):
            raise ScenarioError(f"{self.kind} rotation must be finite")
        if (
            np.abs(self.rotation.T @ self.rotation - np.eye(3)).max() > 1e-9
            or np.linalg.det(self.rotation) < 0
        ):
            raise ScenarioError(f"{self.kind} rotation is not a rotation matrix")
        for name in self.dim_names:
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise ScenarioError(
                    f"{self.kind} {name} must be a positive number of metres, got {v}"
                )

    # -- parameters ----------------------------------------------------------------------
    @property
    def dims(self) -> np.ndarray:
        return np.array([float(getattr(self, n)) for n in self.dim_names])

    @classmethod
    def n_params(cls) -> int:
        return 12 + len(cls.dim_names)

    def params(self) -> np.ndarray:
        """The NLP parameter vector of this object: [p, R (column-major), dims]."""
        return np.concatenate([self.position, self.rotation.T.ravel(), self.dims])

    @staticmethod
    def unpack(P):
        """(p, R, dims) from a (symbolic) parameter vector."""
        p = P[0:3]
        R = ca.horzcat(P[3:6], P[6:9], P[9:12])
        return p, R, P[12:]

    # -- the surface ------------------------------------------------------------------------
    @classmethod
    def residual(cls, x, P):  # pragma: no cover - abstract
        """g: from x to the closest surface point (world frame) [m]."""
        raise NotImplementedError

    @classmethod
    def centre_direction(cls, x, P):  # pragma: no cover - abstract
        """d: from the object's centre (or axis) to x [m]."""
        raise NotImplementedError

    @classmethod
    def core_radius(cls, P):
        """Radius of the object's inner core around its centre (axis) [m]."""
        return cls.unpack(P)[2][0]

    @property
    def characteristic_length(self) -> float:
        """Length that scales torques in the grasp analysis [m]."""
        return float(self.dims[0])

    def coal_shape(self) -> coal.CollisionGeometry:  # pragma: no cover - abstract
        raise NotImplementedError

    def signed_distance(self, x: np.ndarray) -> float:
        """Signed distance of a point to the surface (negative inside) [m]."""
        g = np.array(self.residual(ca.DM(x), ca.DM(self.params()))).ravel()
        inside = self.contains(x)
        return -float(np.linalg.norm(g)) if inside else float(np.linalg.norm(g))

    def contains(self, x: np.ndarray) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    def to_dict(self) -> dict:
        out = {"type": self.kind, "position": self.position.tolist()}
        out["rotation"] = self.rotation.tolist()
        out.update({n: float(getattr(self, n)) for n in self.dim_names})
        return out

    def describe(self) -> str:
        dims = ", ".join(f"{n} {getattr(self, n):g} m" for n in self.dim_names)
        return f"{self.kind} ({dims}) at {np.round(self.position, 4).tolist()} m"


@dataclass
class Sphere(GraspObject):
    """A sphere of ``radius`` [m] centred at ``position``."""

    radius: float = 0.03
    kind: ClassVar[str] = "sphere"
    dim_names: ClassVar[tuple[str, ...]] = ("radius",)

    @classmethod
    def residual(cls, x, P):
        p, _, dims = cls.unpack(P)
        r = x - p
        n = ca.sqrt(ca.dot(r, r))
        return (dims[0] / n - 1.0) * r  # c + R r/|r| - x

    @classmethod
    def centre_direction(cls, x, P):
        p, _, _ = cls.unpack(P)
        return x - p

    def coal_shape(self):
        return coal.Sphere(self.radius)

    def contains(self, x):
        return bool(np.linalg.norm(np.asarray(x) - self.position) < self.radius)


@dataclass
class Cylinder(GraspObject):
    """A finite solid cylinder: ``radius``, ``length`` [m], axis = rotation[:, 2], centred."""

    radius: float = 0.02
    length: float = 0.12
    kind: ClassVar[str] = "cylinder"
    dim_names: ClassVar[tuple[str, ...]] = ("radius", "length")

    @classmethod
    def _axial(cls, x, P):
        p, R, dims = cls.unpack(P)
        e = R[:, 2]
        a = ca.dot(x - p, e)
        radial = x - p - a * e
        return p, e, a, radial, dims[0], dims[1] / 2

    @classmethod
    def residual(cls, x, P):
        """Closest point of the whole surface (lateral, caps, rims)."""
        p, e, a, radial, r, h = cls._axial(x, P)
        rho = ca.sqrt(ca.dot(radial, radial))
        unit = radial / rho
        a_c = ca.fmin(ca.fmax(a, -h), h)
        outside_lateral = ca.logic_or(rho >= r, ca.fabs(a) > h)
        # outside (or beyond a cap): clamp to the solid, then to its boundary
        rho_c = ca.fmin(rho, r)
        beyond_cap = ca.logic_and(ca.fabs(a) > h, rho < r)
        lateral_pt = p + a_c * e + r * unit
        cap_pt = p + a_c * e + rho_c * unit
        out_pt = ca.if_else(beyond_cap, cap_pt, lateral_pt)
        # inside: the nearer of the lateral surface and the nearer cap
        cap_in = p + ca.sign(a) * h * e + radial
        in_pt = ca.if_else(r - rho <= h - ca.fabs(a), p + a * e + r * unit, cap_in)
        return ca.if_else(outside_lateral, out_pt, in_pt) - x

    @classmethod
    def centre_direction(cls, x, P):
        _, _, _, radial, _, _ = cls._axial(x, P)
        return radial

    def coal_shape(self):
        return coal.Cylinder(self.radius, self.length)  # coal takes the full length

    def contains(self, x):
        d = np.asarray(x) - self.position
        e = self.rotation[:, 2]
        a = d @ e
        return bool(abs(a) < self.length / 2 and np.linalg.norm(d - a * e) < self.radius)


OBJECT_TYPES: dict[str, type[GraspObject]] = {"sphere": Sphere, "cylinder": Cylinder}


def make_object(spec: dict) -> GraspObject:
    """An object from a scenario table: ``type``, ``position``, ``rpy`` or ``rotation``, dims."""
    spec = dict(spec)
    kind = spec.pop("type", None)
    if kind not in OBJECT_TYPES:
        raise ScenarioError(f"[object] type must be one of {sorted(OBJECT_TYPES)}, got {kind!r}")
    cls = OBJECT_TYPES[kind]
    kwargs = {}
    if "position" in spec:
        kwargs["position"] = _vector(spec.pop("position"), 3, "[object] position")
    if "rpy" in spec:
        kwargs["rotation"] = rotation_from_rpy(_vector(spec.pop("rpy"), 3, "[object] rpy"))
    elif "rotation" in spec:
        kwargs["rotation"] = np.asarray(spec.pop("rotation"), dtype=float)
    for name in cls.dim_names:
        if name in spec:
            try:
                kwargs[name] = float(spec.pop(name))
            except (TypeError, ValueError):
                raise ScenarioError(f"[object] {name} must be a number of metres") from None
    if spec:
        allowed = ["type", "position", "rpy", "rotation", *cls.dim_names]
        raise ScenarioError(
            f"[object] unknown key(s) {sorted(spec)} for a {kind}; allowed: {allowed}"
        )
    return cls(**kwargs)


def _vector(value, n: int, where: str) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float).reshape(n)
    except (TypeError, ValueError):
        raise ScenarioError(f"{where} must be {n} numbers, got {value!r}") from None
    if not np.all(np.isfinite(v)):
        raise ScenarioError(f"{where} must be finite, got {value!r}")
    return v
