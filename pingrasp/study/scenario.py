"""Grasp scenarios (TOML): hand, object, contacts, objective, model (n_z or full), N.

A scenario file, e.g. ``scenarios/tripod.toml``::

    [scenario]
    name = "tripod"
    hand = "hand"                 # built-in name, or a URDF / spec path (relative to this file)
    contacts = ["thumb", "index", "middle"]   # spec roles or link names
    objective = "j1+j2"           # or "j1"
    model = "synergy"             # or "full"
    n_z = 15
    nodes = 10
    non_penetration = "final"     # "off" (the paper's problem), "final" node, or "all" nodes
    # synergy_file = "path/to/santello_synergies.csv"   (else $PINGRASP_SYNERGIES, else
    #                                 the hand's default basis, its spec's [synergies] default)

    [object]
    type = "sphere"
    radius = 0.03
    position = [0.0, 0.0, 0.0]

    [initial]                     # the hand placed away from the object
    wrist_position = [0.03, -0.09, 0.10]
    wrist_rpy = [0.0, 0.0, 0.0]
    posture = "mean"              # "mean" (synergy mean; rest posture without synergies) or "rest"

    [bounds]                      # optional: totals of the per-node increment bounds
    [solver]                      # optional: IPOPT settings (SolverOptions)

Units: metres and radians throughout.
"""

from __future__ import annotations

import copy
import sys
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..analysis.verify import verify_grasp
from ..exceptions import PingraspError, ScenarioError, unknown_names
from ..model.hand import Hand, resolve_hand_path
from ..model.objects import GraspObject, make_object, rotation_from_rpy
from ..modes import Objective, Planes
from ..nlp.problem import GraspProblem, ReachBounds, SolverOptions
from ..result import GraspResult

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BUILTIN_DIR = Path(__file__).resolve().parents[1] / "scenarios"
SECTIONS = {"scenario", "object", "initial", "bounds", "solver"}
SCENARIO_KEYS = {"name", "description", "hand", "spec", "contacts", "objective", "model", "n_z",
                 "nodes", "synergy_file", "non_penetration"}  # fmt: skip


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A built-in scenario name ('tripod', 'prismatic') or a path."""
    p = Path(name_or_path)
    if not p.suffix and (BUILTIN_DIR / f"{p}.toml").is_file():
        return BUILTIN_DIR / f"{p}.toml"
    return p


@dataclass
class Scenario:
    """A grasp to compute: everything the NLP and its solve need (SI units)."""

    name: str
    hand: str
    contacts: list[str]
    object: dict
    objective: str = "j1+j2"
    model: str = "synergy"
    n_z: int | None = 15
    nodes: int = 10
    spec: str | None = None
    synergy_file: str | None = None
    wrist_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    wrist_rpy: np.ndarray = field(default_factory=lambda: np.zeros(3))
    posture: str = "mean"
    non_penetration: str = "final"
    bounds: ReachBounds = field(default_factory=ReachBounds)
    solver: SolverOptions = field(default_factory=SolverOptions)
    description: str = ""
    path: Path | None = None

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
        s = dict(data.get("scenario", {}))
        if msg := unknown_names(s, SCENARIO_KEYS):
            raise ScenarioError(f"[scenario] {msg}")
        if "object" not in data:
            raise ScenarioError("an [object] section is required")
        hand = str(s.get("hand", "hand"))
        hand = _relative(hand, base) if hand not in ("hand", "paradigmatic") else hand
        init = dict(data.get("initial", {}))
        sc = cls(
            name=str(s.get("name", "scenario")),
            description=str(s.get("description", "")),
            hand=hand,
            spec=_relative(s["spec"], base) if "spec" in s else None,
            contacts=list(s.get("contacts", ["thumb", "index", "middle"])),
            object=dict(data["object"]),
            objective=str(s.get("objective", "j1+j2")),
            model=str(s.get("model", "synergy")),
            n_z=s.get("n_z", 15),
            nodes=s.get("nodes", 10),
            synergy_file=_relative(s["synergy_file"], base) if "synergy_file" in s else None,
            wrist_position=np.asarray(init.pop("wrist_position", [0, 0, 0]), dtype=float),
            wrist_rpy=np.asarray(init.pop("wrist_rpy", [0, 0, 0]), dtype=float),
            posture=str(init.pop("posture", "mean")),
            non_penetration=str(s.get("non_penetration", "final")),
            bounds=_dataclass_from(ReachBounds, data.get("bounds", {}), "[bounds]"),
            solver=_dataclass_from(SolverOptions, data.get("solver", {}), "[solver]"),
        )
        if init:
            raise ScenarioError(f"[initial] unknown key(s) {sorted(init)}")
        sc.validate()
        return sc

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed (None values are ignored), validated."""
        new = copy.deepcopy(self)
        for k, v in changes.items():
            if v is None:
                continue
            if k not in {f.name for f in fields(self)}:
                raise ScenarioError(f"no scenario setting {k!r}")
            setattr(new, k, v)
        if changes.get("model") == "full":
            new.n_z = None
        elif changes.get("n_z") is not None:
            new.model = "synergy"
        new.validate()
        return new

    def validate(self) -> None:
        self.objective = Objective.parse(self.objective).value
        if self.model not in ("synergy", "full"):
            raise ScenarioError(f"model must be 'synergy' or 'full', got {self.model!r}")
        if self.model == "full":
            self.n_z = None
        elif isinstance(self.n_z, bool) or not isinstance(self.n_z, (int, np.integer)):
            raise ScenarioError(f"n_z must be a whole number of synergies, got {self.n_z!r}")
        if isinstance(self.nodes, bool) or not isinstance(self.nodes, (int, np.integer)):
            raise ScenarioError(f"nodes must be a whole number >= 1, got {self.nodes!r}")
        if self.nodes < 1:
            raise ScenarioError(f"nodes must be >= 1, got {self.nodes}")
        if self.non_penetration not in Planes.values():
            raise ScenarioError(
                f"non_penetration must be one of {Planes.values()}, got {self.non_penetration!r}"
            )
        if self.posture not in ("mean", "rest"):
            raise ScenarioError(f"[initial] posture must be 'mean' or 'rest', got {self.posture!r}")
        for name in ("wrist_position", "wrist_rpy"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ScenarioError(f"[initial] {name} must be 3 finite numbers, got {v.tolist()}")
        make_object(self.object)  # validates type, dimensions and pose

    # -- what it builds ------------------------------------------------------------------------
    def make_object(self) -> GraspObject:
        return make_object(self.object)

    def load_hand(self) -> Hand:
        return Hand(resolve_hand_path(self.hand), self.spec)

    def hand_source(self):
        """What names the scenario's hand for its default basis: its spec, else the hand."""
        from ..model.hand import HandSpec

        return HandSpec.load(self.spec) if self.spec else self.hand

    def synergy_source(self) -> Path | None:
        """The synergy file this scenario reads: its ``synergy_file``, else $PINGRASP_SYNERGIES,
        else its hand's default basis; None for the full model or when there is none.

        The one resolution every entry point uses (:func:`solve`, the sweep, derive, the
        command line): :func:`pingrasp.synergies.basis.find_synergies` with the hand.
        """
        from ..synergies.basis import find_synergies

        if self.model == "full":
            return None
        return find_synergies(None, self.synergy_file, hand=self.hand_source())

    def load_synergies(self, hand: Hand):
        """The synergy matrix mapped onto the hand, or None for the full model."""
        from ..synergies.basis import load_synergies, map_onto_hand

        if self.model == "full":
            return None
        return map_onto_hand(load_synergies(scenario_value=self.synergy_file, hand=hand), hand)

    def initial_configuration(self, hand: Hand, synergies=None) -> np.ndarray:
        """q_0: the wrist placed as the scenario says, fingers in the mean (or rest) posture."""
        if self.posture == "mean" and synergies is not None:
            joints = np.asarray(synergies.mean, dtype=float)
        else:
            joints = hand.rest_posture()
        wrist = pin.SE3(rotation_from_rpy(self.wrist_rpy), np.asarray(self.wrist_position, float))
        return hand.configuration(joints, wrist)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "hand": self.hand,
            "contacts": self.contacts,
            "object": {
                k: (list(v) if isinstance(v, (list, tuple)) else v) for k, v in self.object.items()
            },
            "objective": self.objective,
            "model": self.model,
            "n_z": self.n_z,
            "nodes": self.nodes,
            "wrist_position": np.asarray(self.wrist_position).tolist(),
            "wrist_rpy": np.asarray(self.wrist_rpy).tolist(),
            "posture": self.posture,
            "non_penetration": self.non_penetration,
        }


class Solver:
    """Solves scenarios, reusing one NLP per structure (hand, object, contacts, n_z, N, objective).

    Hands and synergy matrices are loaded once per source as well.  This is what
    the command line, the sweep and the examples use.
    """

    def __init__(self):
        self._hands: dict = {}
        self._synergies: dict = {}
        self._problems: dict = {}

    def hand(self, sc: Scenario) -> Hand:
        key = (str(sc.hand), str(sc.spec))
        if key not in self._hands:
            self._hands[key] = sc.load_hand()
        return self._hands[key]

    @staticmethod
    def _synergy_source(sc: Scenario, hand: Hand) -> str:
        """The file a synergy scenario will read, resolved now (the environment may change)."""
        from ..synergies.basis import find_synergies

        if sc.model == "full":
            return ""
        try:
            return str(find_synergies(None, sc.synergy_file, hand=hand))
        except PingraspError:
            return str(sc.synergy_file)  # load_synergies raises the clear error below

    def synergies(self, sc: Scenario, hand: Hand):
        if sc.model == "full":
            return None
        key = (str(sc.hand), str(sc.spec), self._synergy_source(sc, hand))
        if key not in self._synergies:
            self._synergies[key] = sc.load_synergies(hand)
        return self._synergies[key]

    def problem(self, sc: Scenario) -> GraspProblem:
        """The NLP of the scenario's structure, built on first use.

        n_z, the objective and whether the planes are on are solve-time choices,
        so one NLP serves a whole synergy sweep of a grasp.
        """
        hand = self.hand(sc)
        syn = self.synergies(sc, hand)
        obj = sc.make_object()
        key = (str(sc.hand), str(sc.spec), self._synergy_source(sc, hand), type(obj),
               tuple(sc.contacts), sc.model, sc.nodes, sc.non_penetration, repr(sc.bounds),
               repr(sc.solver))  # fmt: skip
        if key not in self._problems:
            self._problems[key] = GraspProblem(
                hand, type(obj), sc.contacts, synergies=syn, n_z=sc.n_z, nodes=sc.nodes,
                objective=sc.objective, bounds=sc.bounds, options=sc.solver,
                non_penetration=sc.non_penetration,
            )  # fmt: skip
        return self._problems[key]

    def solve(self, sc: Scenario, x0: np.ndarray | None = None) -> GraspResult:
        """Solve one scenario and check the answer with coal."""
        prob = self.problem(sc)
        hand = prob.hand
        obj = sc.make_object()
        q0 = sc.initial_configuration(hand, prob.synergies)
        result = prob.solve(
            obj, q0, x0=x0, n_z=sc.n_z, objective=sc.objective, non_penetration=sc.non_penetration
        )
        result.verification = verify_grasp(hand, result.q_final, obj, prob.contact_links)
        result.info["scenario"] = sc.to_dict()
        return result


def solve(scenario: str | Path | Scenario, **overrides) -> GraspResult:
    """One grasp: ``solve("tripod", n_z=5)``; see :class:`Scenario` for the settings."""
    sc = scenario if isinstance(scenario, Scenario) else Scenario.load(scenario)
    if overrides:
        sc = sc.replace(**overrides)
    return Solver().solve(sc)


def _relative(value: str, base: Path) -> str:
    p = Path(str(value))
    return str(p if p.is_absolute() else (base / p))


def _dataclass_from(cls, values: dict, where: str):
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
        if isinstance(v, float) and not (np.isfinite(v) and v > 0) and f.name != "extra":
            raise ScenarioError(f"{where} {f.name} must be a positive number, got {v}")
    return obj


__all__ = ["Scenario", "Solver", "solve", "resolve_scenario_path", "PingraspError"]
