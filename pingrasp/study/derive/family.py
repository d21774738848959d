"""A grasp family: grasp types by contact roles, objects with size ranges and placements (TOML)."""

from __future__ import annotations

import hashlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from ...exceptions import ScenarioError, unknown_names
from ...model.objects import OBJECT_TYPES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


DEFAULT_FAMILY = Path(__file__).resolve().parents[2] / "scenarios" / "derive" / "everyday.toml"
FAMILY_KEYS = {"name", "description", "seed", "nodes", "non_penetration", "standoff",
               "lateral", "tilt", "spin", "clearance", "objective"}  # fmt: skip
PLACEMENT_KEYS = ("standoff", "lateral", "tilt", "spin", "clearance")


class FamilyError(ScenarioError):
    """A grasp family file with a bad value (which key, which value, what is allowed)."""


@dataclass(frozen=True)
class ObjectEntry:
    """Objects of one type: ``count`` draws, each dimension uniform in its [low, high] [m]."""

    type: str
    count: int
    ranges: tuple[tuple[str, float, float], ...]
    placement: tuple[tuple[str, object], ...] = ()


@dataclass(frozen=True)
class GraspType:
    """A grasp type: its contact roles (of the hand's spec) and its objects."""

    name: str
    contacts: tuple[str, ...]
    objects: tuple[ObjectEntry, ...]


@dataclass
class Family:
    """A seeded description of the grasps a basis is derived from (see the module docstring).

    ``standoff`` [m] (low, high), ``lateral`` [m], ``tilt`` [rad], ``spin`` [rad]
    (low, high) and ``clearance`` [m] place the objects relative to the hand's grasp
    frame (an object entry may override them); ``nodes`` is N of each reach.
    """

    name: str
    grasps: list[GraspType]
    seed: int = 0
    nodes: int = 5
    objective: str = "j1+j2"
    non_penetration: str = "final"
    standoff: tuple[float, float] = (0.005, 0.02)
    lateral: float = 0.008
    tilt: float = 0.25
    spin: tuple[float, float] = (-0.6, 0.6)
    clearance: float = 0.002
    description: str = ""
    path: Path | None = None
    sha256: str | None = None

    @classmethod
    def load(cls, path: str | Path | None = None) -> Family:
        """Read a family file (default: the built-in ``scenarios/derive/everyday.toml``)."""
        path = Path(path) if path is not None else DEFAULT_FAMILY
        if not path.is_file():
            raise FamilyError(f"{path}: grasp family file not found")
        raw = path.read_bytes()
        try:
            data = tomllib.loads(raw.decode("utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise FamilyError(f"{path}: malformed TOML: {exc}") from None
        try:
            fam = cls.from_dict(data)
        except FamilyError as exc:
            raise FamilyError(f"{path}: {exc}") from None
        fam.path = path
        fam.sha256 = hashlib.sha256(raw).hexdigest()
        return fam

    @classmethod
    def from_dict(cls, data: dict) -> Family:
        if msg := unknown_names(data, {"family", "grasp"}, "section"):
            raise FamilyError(msg)
        head = dict(data.get("family", {}))
        if msg := unknown_names(head, FAMILY_KEYS):
            raise FamilyError(f"[family] {msg}")
        grasps = [_grasp_type(g, i) for i, g in enumerate(data.get("grasp", []))]
        if not grasps:
            raise FamilyError("no [[grasp]] entries")
        names = [g.name for g in grasps]
        if len(set(names)) != len(names):
            raise FamilyError(f"grasp names must differ, got {names}")
        fam = cls(
            name=str(head.get("name", "family")),
            description=str(head.get("description", "")),
            grasps=grasps,
            seed=_whole(head.get("seed", 0), "[family] seed", 0),
            nodes=_whole(head.get("nodes", 5), "[family] nodes", 1),
            objective=str(head.get("objective", "j1+j2")),
            non_penetration=str(head.get("non_penetration", "final")),
        )
        for key in PLACEMENT_KEYS:
            if key in head:
                setattr(fam, key, _placement_value(key, head[key], "[family]"))
        from ...modes import Objective, Planes

        try:
            fam.objective = Objective.parse(fam.objective).value
        except ScenarioError as exc:
            raise FamilyError(f"[family] objective: {exc}") from None
        if fam.non_penetration not in Planes.values():
            raise FamilyError(
                f"[family] non_penetration must be one of {Planes.values()}, "
                f"got {fam.non_penetration!r}"
            )
        return fam

    def placement(self, entry: ObjectEntry) -> dict:
        out = {k: getattr(self, k) for k in PLACEMENT_KEYS}
        out.update(dict(entry.placement))
        return out

    @property
    def n_grasps(self) -> int:
        return sum(o.count for g in self.grasps for o in g.objects)


def _whole(value, what: str, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise FamilyError(f"{what} must be a whole number >= {least}, got {value!r}")
    return int(value)


def _range(value, what: str) -> tuple[float, float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value, value]
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        or not all(math.isfinite(v) for v in value)
        or value[0] > value[1]
    ):
        raise FamilyError(f"{what} must be [low, high] (finite, low <= high), got {value!r}")
    return float(value[0]), float(value[1])


def _placement_value(key: str, value, where: str):
    if key in ("standoff", "spin"):
        lo, hi = _range(value, f"{where} {key}")
        if key == "standoff" and lo < 0:
            raise FamilyError(f"{where} standoff must be >= 0 m, got {value!r}")
        return lo, hi
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise FamilyError(f"{where} {key} must be a number >= 0, got {value!r}")
    return float(value)


def _grasp_type(g: dict, i: int) -> GraspType:
    where = f"[[grasp]] #{i + 1}"
    if not isinstance(g, dict):
        raise FamilyError(f"{where}: expected a table")
    if msg := unknown_names(g, {"name", "contacts", "object"}):
        raise FamilyError(f"{where}: {msg}")
    contacts = g.get("contacts")
    if (
        not isinstance(contacts, list)
        or not contacts
        or not all(isinstance(c, str) for c in contacts)
    ):
        raise FamilyError(f"{where}: contacts must be a list of contact roles, got {contacts!r}")
    name = str(g.get("name", f"grasp{i + 1}"))
    objects = []
    for k, o in enumerate(g.get("object", [])):
        w = f"{where} ({name}) object #{k + 1}"
        o = dict(o)
        kind = o.pop("type", None)
        if kind not in OBJECT_TYPES:
            raise FamilyError(f"{w}: type must be one of {sorted(OBJECT_TYPES)}, got {kind!r}")
        count = _whole(o.pop("count", 1), f"{w} count", 0)
        placement = tuple(
            (key, _placement_value(key, o.pop(key), w)) for key in PLACEMENT_KEYS if key in o
        )
        dims = OBJECT_TYPES[kind].dim_names
        ranges = []
        for dim in dims:
            if dim not in o:
                raise FamilyError(f"{w}: needs {dim} = [low, high] (m)")
            lo, hi = _range(o.pop(dim), f"{w} {dim}")
            if lo <= 0:
                raise FamilyError(f"{w} {dim} must be > 0 m, got [{lo}, {hi}]")
            ranges.append((dim, lo, hi))
        if msg := unknown_names(o, ["type", "count", *dims, *PLACEMENT_KEYS]):
            raise FamilyError(f"{w}: {msg}")
        objects.append(ObjectEntry(kind, count, tuple(ranges), placement))
    if not objects:
        raise FamilyError(f"{where} ({name}): no [[grasp.object]] entries")
    return GraspType(name, tuple(contacts), tuple(objects))
