"""The starts of a plan: approach direction, wrist roll, stand-off and posture, from a seed.

A plan of K attempts draws attempt i's start from its own generator,
``numpy.random.default_rng([seed, i])``, so a start depends on the seed and the
attempt's index only (not on K, the order the attempts run in, or the worker count).

* **approach** u (unit, world frame; the direction the hand moves towards the
  object, as :func:`~pingrasp.study.approach.approach_wrist` reads it): uniform over
  the spherical cap of half-angle h around an axis c, i.e. cos(theta) uniform in
  [cos h, 1] and the azimuth uniform in [0, 2 pi); ``"sphere"`` is the whole sphere
  (h = 180 deg), an axis alone the half-sphere (h = 90 deg);
* **roll** [rad] about u: uniform in [-pi, pi);
* **standoff** [m]: the object's characteristic length L (approach.py's default)
  times a factor uniform in ``standoff_range`` (default 0.8 ... 1.3);
* **posture** [rad]: with synergies the synergy mean plus S[:, :k] z with
  z ~ N(0, sigma^2) over the first k = min(n_z, 3) synergies (sigma =
  ``posture_sigma``, default 0.15 rad); without synergies the rest posture plus
  N(0, (sigma / 3)^2) per joint; clipped to the joint limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...exceptions import ScenarioError
from ..approach import DEFAULT_APPROACH

#: how many synergies the posture noise moves (the first ones: the largest variance)
POSTURE_SYNERGIES = 3


@dataclass(frozen=True)
class StartSpace:
    """Where a plan's starts are drawn from (see the module docstring); SI units, degrees
    for ``half_angle_deg``."""

    axis: tuple[float, float, float] = DEFAULT_APPROACH
    half_angle_deg: float = 180.0
    standoff_range: tuple[float, float] = (0.8, 1.3)
    posture_sigma: float = 0.15

    def __post_init__(self) -> None:
        a = np.asarray(self.axis, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-9:
            raise ScenarioError(f"[plan] approach must be 'sphere' or a non-zero 3-vector, "
                                f"got {self.axis!r}")  # fmt: skip
        object.__setattr__(self, "axis", tuple(float(v) for v in a / np.linalg.norm(a)))
        h = self.half_angle_deg
        if isinstance(h, bool) or not isinstance(h, (int, float)) or not 0 < h <= 180:
            raise ScenarioError(f"[plan] half_angle_deg must be in (0, 180], got {h!r}")
        lo, hi = _pair(self.standoff_range, "[plan] standoff_range")
        if not 0 < lo <= hi:
            raise ScenarioError(f"[plan] standoff_range must be 0 < low <= high (factors of "
                                f"the object's size), got {[lo, hi]}")  # fmt: skip
        object.__setattr__(self, "standoff_range", (lo, hi))
        s = self.posture_sigma
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not 0 <= s < np.inf:
            raise ScenarioError(f"[plan] posture_sigma must be a number >= 0 [rad], got {s!r}")

    @classmethod
    def parse(cls, approach="sphere", half_angle_deg=None, **rest) -> StartSpace:
        """From the ``[plan]`` keys: ``approach`` "sphere" or an axis [x, y, z] (then the
        half-sphere around it unless ``half_angle_deg`` says otherwise)."""
        if isinstance(approach, str):
            if approach != "sphere":
                raise ScenarioError(f"[plan] approach must be 'sphere' or [x, y, z], "
                                    f"got {approach!r}")  # fmt: skip
            h = 180.0 if half_angle_deg is None else half_angle_deg
            return cls(half_angle_deg=h, **rest)
        h = 90.0 if half_angle_deg is None else half_angle_deg
        return cls(axis=tuple(_numbers(approach)), half_angle_deg=h, **rest)

    def to_dict(self) -> dict:
        return {"axis": list(self.axis), "half_angle_deg": float(self.half_angle_deg),
                "standoff_range": list(self.standoff_range),
                "posture_sigma": float(self.posture_sigma)}  # fmt: skip


@dataclass(frozen=True)
class Start:
    """Attempt ``index``'s start: approach (unit), roll [rad], standoff [m], posture [rad]."""

    index: int
    approach: np.ndarray
    roll: float
    standoff: float
    posture: np.ndarray = field(repr=False)

    def pose(self) -> dict:
        """The wrist's part as a result's info records it: approach, roll, standoff."""
        return {"approach": self.approach.tolist(), "roll": self.roll, "standoff": self.standoff}


def cap_direction(rng: np.random.Generator, axis, half_angle_deg: float) -> np.ndarray:
    """A unit vector uniform over the cap of ``half_angle_deg`` around ``axis``."""
    c = np.asarray(axis, dtype=float)
    cos_t = rng.uniform(np.cos(np.radians(half_angle_deg)), 1.0)
    phi = rng.uniform(0.0, 2 * np.pi)
    sin_t = np.sqrt(max(0.0, 1.0 - cos_t**2))
    local = np.array([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t])
    e1 = np.cross(c, [1.0, 0.0, 0.0] if abs(c[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(c, e1)
    return local[0] * e1 + local[1] * e2 + local[2] * c


def draw_pose(space: StartSpace, seed: int, index: int, length: float):
    """(generator, approach u, roll [rad], standoff [m]) of attempt ``index``: the first
    draws of its generator; the posture is drawn next (:func:`sample_start`)."""
    rng = np.random.default_rng([int(seed), int(index)])
    u = cap_direction(rng, space.axis, space.half_angle_deg)
    roll = float(rng.uniform(-np.pi, np.pi))
    standoff = float(length * rng.uniform(*space.standoff_range))
    return rng, u, roll, standoff


def sample_start(space: StartSpace, seed: int, index: int, *, length: float, hand,
                 synergies=None, n_z: int | None = None) -> Start:  # fmt: skip
    """Attempt ``index``'s start (module docstring); ``length`` the object's L [m]."""
    rng, u, roll, standoff = draw_pose(space, seed, index, length)
    if synergies is not None:
        k = min(POSTURE_SYNERGIES, synergies.n_components, n_z or POSTURE_SYNERGIES)
        z = rng.normal(0.0, space.posture_sigma, size=k)
        joints = np.asarray(synergies.mean, dtype=float) + synergies.S[:, :k] @ z
    else:
        base = hand.rest_posture()
        joints = base + rng.normal(0.0, space.posture_sigma / 3, size=base.shape)
    joints = np.clip(joints, hand.lower, hand.upper)
    return Start(index=int(index), approach=u, roll=roll, standoff=standoff, posture=joints)


def _pair(value, name: str) -> tuple[float, float]:
    v = _numbers(value, name, 2)
    return float(v[0]), float(v[1])


def _numbers(value, name: str = "[plan] approach", n: int = 3) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        v = np.zeros(0)
    if isinstance(value, str) or v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ScenarioError(f"{name} must be {n} finite numbers, got {value!r}")
    return v


__all__ = ["POSTURE_SYNERGIES", "Start", "StartSpace", "cap_direction", "draw_pose", "sample_start"]
