"""Grasp scenarios (TOML): hand, object, contacts, objective, model (n_z or full), N.

A scenario file, e.g. ``scenarios/tripod.toml``::

    [scenario]
    name = "tripod"
    hand = "hand"                 # built-in name, or a URDF / spec path (relative to this file)
    contacts = ["thumb", "index", "middle"]   # spec roles or link names, each a different link
    objective = "j1+j2"           # or "j1"
    model = "synergy"             # or "full"
    n_z = 15
    nodes = 10                    # time nodes N, 1 ... MAX_NODES (200)
    non_penetration = "final"     # "off" (the paper's problem), "final" node, or "all" nodes
    grasp = "touch"               # "touch" (the paper's J1, J2) or "hold" (pads, force closure)
    dynamics = false              # true: the reach as optimal control (pingrasp.nlp.ocp)
    duration = 0.8                # [s] of the reach, with dynamics = true
    # synergy_file = "path/to/santello_synergies.csv"   (else $PINGRASP_SYNERGIES, else
    #                                 the hand's default basis, its spec's [synergies] default)
    #                                 a hand joint it lacks a row for is an error (the
    #                                 spec's [synergy_map] leaves joints out on purpose)

    [object]
    type = "sphere"
    radius = 0.03
    position = [0.0, 0.0, 0.0]
    # or type = "mesh", file = "meshes/bottle.ply" (relative to this file), scale = 1.0;
    # every type and its keys: docs/objects.md

    [initial]                     # the hand placed away from the object
    wrist_position = [0.03, -0.09, 0.10]
    wrist_rpy = [0.0, 0.0, 0.0]
    # or, without wrist_position (or without [initial]): a start derived from the
    # geometry (pingrasp/study/approach.py): approach = [0, 0, -1] (the direction the
    # hand moves towards the object), roll = 0.0 [rad], standoff [m] (default: L)
    posture = "mean"              # "mean" (synergy mean; rest posture without synergies) or "rest"

    [hold]                        # optional, grasp = "hold": mu, edges, mass, gravity, max_force
    [bounds]                      # optional: totals of the per-node increment bounds, and
                                  # residual [rad]: how far off the synergies the joints may go,
                                  # residual_joints: which (names or patterns; default all)
    [solver]                      # optional: IPOPT settings (SolverOptions)

Units: metres and radians throughout.
"""

from __future__ import annotations

import copy
import dataclasses
import sys
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import PingraspError, ScenarioError, SynergyError, unknown_names
from ..model.hand import BUILTIN_HANDS, Hand, HandSpec, resolve_hand_path
from ..model.objects import GraspObject, ObjectSpec, rotation_from_rpy
from ..modes import Grasp, HandModel, Objective, Planes, Posture, node_count, whole_number
from ..nlp.options import RESIDUAL_WITH_DYNAMICS
from ..nlp.problem import HoldOptions, ReachBounds, SolverOptions
from ..synergies import (
    MISSING_MATRIX_HELP,
    MappedSynergies,
    find_synergies,
    hand_spec_of,
    map_onto_hand,
    read_synergies,
)
from .approach import DEFAULT_APPROACH, approach_wrist

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BUILTIN_DIR = Path(__file__).resolve().parents[1] / "scenarios"
# "plan": read by pingrasp.study.plan (a grasp set's start space), not by a solve
SECTIONS = {"scenario", "object", "initial", "bounds", "solver", "hold", "plan"}
SCENARIO_KEYS = {"name", "description", "hand", "spec", "contacts", "objective", "model", "n_z",
                 "nodes", "synergy_file", "non_penetration", "grasp", "dynamics",
                 "duration"}  # fmt: skip


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A built-in scenario name ('tripod', 'prismatic') or a path."""
    p = Path(name_or_path)
    if not p.suffix and (BUILTIN_DIR / f"{p}.toml").is_file():
        return BUILTIN_DIR / f"{p}.toml"
    return p


@dataclass
class Scenario:
    """A grasp to compute: everything the NLP and its solve need (SI units).

    Checked at construction (:meth:`validate`): the modes are held as the enums of
    :mod:`pingrasp.modes` (they compare equal to, and are written as, their strings),
    ``object`` as an :class:`~pingrasp.model.objects.ObjectSpec` (an ``[object]``
    table or a GraspObject is accepted and made once), ``n_z`` is None for the full
    model.  ``contacts`` must name different links (a role and its link are one),
    ``nodes`` is at most :data:`~pingrasp.modes.MAX_NODES`.
    """

    name: str
    hand: str
    contacts: list[str]
    object: ObjectSpec
    objective: Objective = Objective.J1_J2
    model: HandModel = HandModel.SYNERGY
    n_z: int | None = 15
    nodes: int = 10
    spec: str | None = None
    synergy_file: str | None = None
    wrist_position: np.ndarray | None = None
    wrist_rpy: np.ndarray = field(default_factory=lambda: np.zeros(3))
    approach: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_APPROACH))
    roll: float = 0.0
    standoff: float | None = None
    posture: Posture = Posture.MEAN
    non_penetration: Planes = Planes.FINAL
    grasp: Grasp = Grasp.TOUCH
    dynamics: bool = False
    duration: float = 0.8
    hold: HoldOptions = field(default_factory=HoldOptions)
    bounds: ReachBounds = field(default_factory=ReachBounds)
    solver: SolverOptions = field(default_factory=SolverOptions)
    description: str = ""
    path: Path | None = None

    def __post_init__(self) -> None:
        self.validate()

    # -- loading ---------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path, **overrides) -> Scenario:
        path = resolve_scenario_path(path)
        if not path.is_file():
            raise ScenarioError(f"{path}: scenario file not found")
        try:
            data = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError(f"{path}: malformed TOML: {exc}") from None
        try:
            sc = cls.from_dict(data, base=path.parent)
        except ScenarioError as exc:
            raise ScenarioError(f"{path}: {exc}") from None
        sc.path = path
        return sc.replace(**overrides) if overrides else sc

    @classmethod
    def from_dict(cls, data: dict, base: Path | None = None) -> Scenario:
        base = base or Path.cwd()
        if msg := unknown_names(data, SECTIONS, "section"):
            raise ScenarioError(msg)
        s = _table(data, "scenario")
        if msg := unknown_names(s, SCENARIO_KEYS):
            raise ScenarioError(f"[scenario] {msg}")
        if "object" not in data:
            raise ScenarioError("an [object] section is required")
        hand = str(s.get("hand", "hand"))
        hand = _relative(hand, base) if hand not in BUILTIN_HANDS else hand
        init = _table(data, "initial")
        wrist_position = init.pop("wrist_position", None)
        wrist_rpy = init.pop("wrist_rpy", [0, 0, 0])
        posture = str(init.pop("posture", "mean"))
        automatic = {k: init.pop(k) for k in ("approach", "roll", "standoff") if k in init}
        if wrist_position is not None and automatic:
            raise ScenarioError(
                f"[initial] gives wrist_position and {sorted(automatic)}: a start is either "
                "the wrist's pose or an approach (approach, roll, standoff), not both"
            )
        if init:
            raise ScenarioError(f"[initial] unknown key(s) {sorted(init)}")
        return cls(
            name=str(s.get("name", "scenario")),
            description=str(s.get("description", "")),
            hand=hand,
            spec=_relative(s["spec"], base) if "spec" in s else None,
            contacts=s.get("contacts", ["thumb", "index", "middle"]),
            object=_object_files(data["object"], base),
            objective=str(s.get("objective", "j1+j2")),
            model=str(s.get("model", "synergy")),
            n_z=s.get("n_z", 15),
            nodes=s.get("nodes", 10),
            synergy_file=_relative(s["synergy_file"], base) if "synergy_file" in s else None,
            wrist_position=wrist_position,
            wrist_rpy=wrist_rpy,
            posture=posture,
            **automatic,
            non_penetration=str(s.get("non_penetration", "final")),
            grasp=str(s.get("grasp", "touch")),
            dynamics=s.get("dynamics", False),
            duration=s.get("duration", 0.8),
            hold=settings_from(HoldOptions, _table(data, "hold"), "[hold]"),
            bounds=settings_from(ReachBounds, _table(data, "bounds"), "[bounds]"),
            solver=settings_from(SolverOptions, _table(data, "solver"), "[solver]"),
        )

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed (None values are ignored), validated.

        ``model="full"`` drops n_z; an ``n_z`` switches to the synergy model.
        """
        changes = {k: v for k, v in changes.items() if v is not None}
        names = {f.name for f in fields(self)}
        for k in changes:
            if k not in names:
                raise ScenarioError(f"no scenario setting {k!r}")
        if changes.get("grasp") == Grasp.HOLD and "non_penetration" not in changes:
            # a hold grasp keeps the hand out of the object: the paper's "off" becomes "final"
            if Planes.parse(self.non_penetration) is Planes.OFF:
                changes["non_penetration"] = Planes.FINAL
        if changes.get("model") == HandModel.FULL:
            changes["n_z"] = None
        elif "n_z" in changes:
            changes["model"] = HandModel.SYNERGY
        return dataclasses.replace(copy.deepcopy(self), **changes)

    def validate(self) -> None:
        """Check every setting, holding each as its typed value; ScenarioError naming it."""
        self.objective = Objective.parse(self.objective)
        self.model = HandModel.parse(self.model)
        self.n_z = None if self.model is HandModel.FULL else whole_number(self.n_z, "n_z")
        self.nodes = node_count(self.nodes, "nodes")
        self.contacts = checked_contacts(self.contacts, self._spec_if_readable())
        self.non_penetration = Planes.parse(self.non_penetration)
        self.grasp = Grasp.parse(self.grasp)
        if not isinstance(self.hold, HoldOptions):
            raise ScenarioError(f"hold must be HoldOptions, got {self.hold!r}")
        if self.grasp is Grasp.HOLD and self.non_penetration is Planes.OFF:
            raise ScenarioError(
                "grasp 'hold' keeps the hand out of the object: non_penetration must be "
                "'final' or 'all', got 'off'"
            )
        self.posture = Posture.parse(self.posture)
        self._check_dynamics()
        if self.wrist_position is not None:
            self.wrist_position = three_numbers(self.wrist_position, "[initial] wrist_position")
        self.wrist_rpy = three_numbers(self.wrist_rpy, "[initial] wrist_rpy")
        self.approach = three_numbers(self.approach, "[initial] approach")
        if np.linalg.norm(self.approach) < 1e-9:
            raise ScenarioError("[initial] approach must be a non-zero direction, got [0, 0, 0]")
        self.roll = finite_number(self.roll, "[initial] roll")
        if self.standoff is not None:
            self.standoff = finite_number(self.standoff, "[initial] standoff")
            if self.standoff < 0:
                raise ScenarioError(f"[initial] standoff must be >= 0 m, got {self.standoff}")
        self.object = ObjectSpec.parse(self.object)

    def _check_dynamics(self) -> None:
        """``dynamics`` a boolean, ``duration`` a positive number of seconds."""
        if not isinstance(self.dynamics, (bool, np.bool_)):
            raise ScenarioError(f"dynamics must be true or false, got {self.dynamics!r}")
        self.dynamics = bool(self.dynamics)
        self.duration = finite_number(self.duration, "duration")
        if self.duration <= 0:
            raise ScenarioError(
                f"duration must be a positive number of seconds, got {self.duration}"
            )
        if self.dynamics and self.grasp is Grasp.HOLD:
            raise ScenarioError("dynamics = true is not available with grasp 'hold' (yet)")
        if self.dynamics and self.bounds.residual > 0:
            raise ScenarioError(RESIDUAL_WITH_DYNAMICS)
        if self.dynamics and self.nodes < 2:
            raise ScenarioError(f"dynamics = true needs nodes >= 2, got {self.nodes}")

    def _spec_if_readable(self) -> HandSpec | None:
        """The hand's spec for the checks of the contacts; None if it cannot be read here
        (loading the hand then says why)."""
        try:
            return hand_spec_of(self.hand_source())
        except PingraspError:
            return None

    # -- what it builds ------------------------------------------------------------------------
    def make_object(self) -> GraspObject:
        """The object, made once when the scenario was checked (shared: do not modify it)."""
        return self.object.shape

    def load_hand(self) -> Hand:
        return Hand(resolve_hand_path(self.hand), self.spec)

    def hand_source(self) -> HandSpec | str:
        """What names the scenario's hand for its default basis, as :class:`Hand` reads it.

        A hand given by its spec file is that spec; otherwise the scenario's ``spec``
        when it has one, else the hand (whose spec lies beside its URDF).
        """
        if self.spec and resolve_hand_path(self.hand).suffix != ".toml":
            return HandSpec.load(self.spec)
        return self.hand

    def synergy_source(self, hand: Hand | None = None) -> Path | None:
        """The synergy file this scenario reads: its ``synergy_file``, else $PINGRASP_SYNERGIES,
        else its hand's default basis; None for the full model or when there is none.

        The one resolution every entry point uses (:func:`pingrasp.solve`, the sweep,
        derive, the command line): :func:`pingrasp.synergies.find_synergies` with the
        hand.  ``hand``: the scenario's hand when it is loaded already (its spec is
        not read again); by default :meth:`hand_source`.
        """
        if self.model is HandModel.FULL:
            return None
        source = self.hand_source() if hand is None else hand
        return find_synergies(None, self.synergy_file, hand=source)

    def load_synergies(self, hand: Hand) -> MappedSynergies | None:
        """The synergy matrix of :meth:`synergy_source` mapped onto the hand; None for the
        full model; SynergyError (saying where a matrix comes from) when there is none,
        and naming the hand joints whose row the matrix lacks (a joint the spec's
        ``[synergy_map]`` maps, or any joint for the hand's own basis): a solve never
        freezes a joint the spec moves (:func:`map_onto_hand`, ``allow_missing=False``)."""
        if self.model is HandModel.FULL:
            return None
        source = self.synergy_source(hand)
        if source is None:
            raise SynergyError(MISSING_MATRIX_HELP.rstrip())
        return map_onto_hand(read_synergies(source), hand, allow_missing=False)

    def initial_configuration(self, hand: Hand, synergies=None) -> np.ndarray:
        """q_0: the wrist placed as the scenario says, fingers in the mean (or rest) posture."""
        if self.posture is Posture.MEAN and synergies is not None:
            joints = np.asarray(synergies.mean, dtype=float)
        else:
            joints = hand.rest_posture()
        if self.wrist_position is None:  # no hand-picked pose: the approach of approach.py
            wrist = approach_wrist(hand, joints, self.contacts, self.make_object(),
                                   self.approach, self.roll, self.standoff)  # fmt: skip
        else:
            wrist = pin.SE3(rotation_from_rpy(self.wrist_rpy),
                            np.asarray(self.wrist_position, float))  # fmt: skip
        return hand.configuration(joints, wrist)

    def _start_dict(self) -> dict:
        """The start's settings: the wrist's pose, or (no pose given) the approach."""
        if self.wrist_position is not None:
            return {"wrist_position": np.asarray(self.wrist_position).tolist(),
                    "wrist_rpy": np.asarray(self.wrist_rpy).tolist()}  # fmt: skip
        return {"approach": np.asarray(self.approach).tolist(), "roll": self.roll,
                "standoff": self.standoff}  # fmt: skip

    def to_dict(self) -> dict:
        """The settings as JSON data (plain strings for the modes); the sweep hashes it."""
        return {
            "name": self.name,
            "hand": self.hand,
            "contacts": self.contacts,
            "object": self.object.to_dict(),
            "objective": self.objective.value,
            "model": self.model.value,
            "n_z": self.n_z,
            "nodes": self.nodes,
            **self._start_dict(),
            "posture": self.posture.value,
            "non_penetration": self.non_penetration.value,
            # a touch grasp's settings read as before hold grasps existed (the sweep's
            # row hashes of the paper's problem stay valid)
            **(
                {"grasp": self.grasp.value, "hold": dataclasses.asdict(self.hold)}
                if self.grasp is Grasp.HOLD
                else {}
            ),
            # likewise a kinematic solve's settings read as before the OCP existed
            **({"dynamics": True, "duration": self.duration} if self.dynamics else {}),
        }


def finite_number(value, name: str) -> float:
    """``value`` as a finite float; ScenarioError naming ``name`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise ScenarioError(f"{name} must be a number, got {value!r}")
    return float(value)


def _table(data: dict, section: str) -> dict:
    value = data.get(section, {})
    if not isinstance(value, dict):
        raise ScenarioError(f"[{section}] must be a table (a section of keys), got {value!r}")
    return dict(value)


def three_numbers(value, name: str) -> np.ndarray:
    """``value`` as 3 finite floats; ScenarioError naming ``name`` and the value otherwise."""
    ok = not isinstance(value, str)
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        ok = False
    if not ok or v.shape != (3,) or not np.all(np.isfinite(v)):
        shown = v.tolist() if ok else value
        raise ScenarioError(f"{name} must be 3 finite numbers, got {shown!r}")
    return v


def checked_contacts(contacts, spec: HandSpec | None = None) -> list[str]:
    """The contacts as a list of distinct links: ScenarioError naming a duplicate.

    A contact is a role of the spec's ``[contacts]`` or a link name (as
    :meth:`Hand.contact_links` reads them), so a role and the link it names are the
    same contact; ``spec`` None checks the names alone.
    """
    ok = isinstance(contacts, (list, tuple)) and all(
        isinstance(c, str) and c.strip() for c in contacts
    )
    if not ok:
        raise ScenarioError(
            f"contacts must be a list of contact roles (the spec's [contacts]) or link names, "
            f"got {contacts!r}"
        )
    contacts = list(contacts)
    if not contacts:
        raise ScenarioError("contacts: at least one contact is needed, got []")
    roles = spec.contacts if spec is not None else {}
    seen: dict[str, str] = {}
    for name in contacts:
        link = roles.get(name, name)
        if link in seen and seen[link] == name:
            raise ScenarioError(
                f"contacts: {name!r} is named twice (contacts = {contacts!r}): each contact "
                "must be a different link"
            )
        if link in seen:
            raise ScenarioError(
                f"contacts: {seen[link]!r} and {name!r} are the same link {link!r} "
                f"(contacts = {contacts!r}; the spec's [contacts] maps roles to links): "
                "each contact must be a different link"
            )
        seen[link] = name
    return contacts


def _object_files(table, base: Path):
    """An ``[object]`` table with a mesh's ``file`` relative to the scenario's folder."""
    if isinstance(table, dict) and isinstance(table.get("file"), str):
        return {**table, "file": _relative(table["file"], base)}
    return table


def _relative(value: str, base: Path) -> str:
    p = Path(str(value))
    return str(p if p.is_absolute() else (base / p))


def settings_from(cls, values: dict, where: str):
    """An instance of the settings dataclass ``cls`` (ReachBounds, SolverOptions) from a table,
    each value checked against the type of its default; ScenarioError naming ``where``."""
    if msg := unknown_names(values, {f.name for f in fields(cls)}):
        raise ScenarioError(f"{where} {msg}")
    try:
        obj = cls(**values)
    except TypeError as exc:  # pragma: no cover - guarded above
        raise ScenarioError(f"{where}: {exc}") from None
    defaults = cls()
    for f in fields(obj):
        v = getattr(obj, f.name)
        default = getattr(defaults, f.name)
        if isinstance(default, bool) and not isinstance(v, bool):
            raise ScenarioError(f"{where} {f.name} must be true or false, got {v!r}")
        if isinstance(default, float) and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise ScenarioError(f"{where} {f.name} must be a number, got {v!r}")
        if type(default) is int and type(v) is not int:
            raise ScenarioError(f"{where} {f.name} must be a whole number, got {v!r}")
        if isinstance(v, int) and not isinstance(v, bool) and isinstance(default, float):
            v = float(v)
            setattr(obj, f.name, v)
        if f.name in getattr(cls, "NONNEGATIVE", ()):
            if not (np.isfinite(v) and v >= 0):
                raise ScenarioError(f"{where} {f.name} must be a number >= 0, got {v}")
        elif isinstance(v, float) and not (np.isfinite(v) and v > 0) and f.name != "extra":
            raise ScenarioError(f"{where} {f.name} must be a positive number, got {v}")
    return obj


__all__ = [
    "PingraspError",
    "Scenario",
    "checked_contacts",
    "resolve_scenario_path",
    "settings_from",
]
