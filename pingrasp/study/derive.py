"""Hand-specific synergies: the principal components of the hand's own grasps.

Santello's eigen-postures were measured on human hands and fit a model hand only
through a joint correspondence (paper §4: "a kinematically appropriate synergy
matrix must be used").  Here a hand derives its own basis:

1. a seeded *family* (TOML, e.g. ``scenarios/derive/everyday.toml``) names grasp
   types by contact roles of the hand's spec and, per type, objects (sphere,
   cylinder, box, capsule, any registered type) with size ranges and placements
   relative to the hand (:class:`Family`);
2. every grasp is solved with the full joint model (objective J1 + J2, paper
   Eqs. (4)-(5), the spec's finger coordination at every node, by default no hand
   link inside the object at the grasp), cold-started from the rest posture;
3. the final joint postures of the converged grasps, X (m grasps x n joints)
   [rad], give the basis (:func:`principal_components`): the mean posture
   qm = mean of the rows, and the right singular vectors of the centred matrix
   X - qm = U Sigma V^T, ordered by decreasing singular value, as eigen-postures
   S = V, each with its variance sigma_j^2 / (m - 1) [rad^2] (the eigenvalues of
   the postures' covariance, as Santello's PCA).  Components whose singular value
   is below ``RANK_RTOL`` times the largest are left out: with DIP = 2/3 PIP
   imposed on four fingers the postures of a 20-joint hand span at most 16
   directions, and the coupled directions carry only the solver's constraint
   tolerance.

Where the objects go (:func:`grasp_frame`), for any hand and without a number of
a particular hand in the code: at the rest posture, with the wrist at the
origin, the contact point of each contact role is the centre of its contact
surface.  The hand *closes* along the joint motion that brings all the spec's
contact points together fastest, g = -grad_q sum_i |p_i - p_mean|^2; each point
then moves along v_i = J_i g (J_i its Jacobian), and the approach axis ``a`` is
the mean of the unit v_i: the direction the digits close in, into the grasp
(the spec's rest posture must be open: the digits not yet past each other).
The origin ``c`` of a grasp type's frame is the centroid of *its* contact
points; ``across`` is a x f normalised, f the direction from the wrist to the
centroid of all contact points (across the palm; when a and f are parallel, the
direction of the contact points' largest spread across a).  An object is placed
with its centre on c + a t, its near side ``standoff`` beyond c (t = standoff +
the object's half-extent along a, from its support function), shifted across a
by up to ``lateral``; an axis-shaped object lies across a.  If any link of the
hand (coal's distances at the rest posture) is then nearer the object than
``clearance``, the object moves on along a in steps of 2 mm until none is.  So
the hand starts backed away from the object by at least the standoff, touching
nothing, and reaches for it.

Reproducibility: the draws come from numpy's PCG64 seeded by (seed, grasp type,
object entry); the grasps are solved independently (cold start, one NLP per
structure), in worker processes for ``jobs > 1``, and collected in plan order,
so the files do not depend on ``jobs``, on timing or on dict order.  The files
hold no dates or times.  Units: metres, radians.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..analysis.verify import link_distances
from ..exceptions import ScenarioError, SynergyError, unknown_names
from ..model.hand import Hand, HandSpec
from ..model.objects import OBJECT_TYPES, make_object
from ..synergies import CSV_MEAN_COLUMN, SynergyBasis
from .cache import ProblemCache
from .pool import Failure, ProcessPool
from .provenance import code_digest, file_digest, versions

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

FORMAT = "pingrasp-derived-synergies/1"
DEFAULT_FAMILY = Path(__file__).resolve().parents[1] / "scenarios" / "derive" / "everyday.toml"
RANK_RTOL = 1e-6  # singular values below this fraction of the largest are not components
FAMILY_KEYS = {"name", "description", "seed", "nodes", "non_penetration", "standoff",
               "lateral", "tilt", "spin", "clearance", "objective"}  # fmt: skip
PLACEMENT_KEYS = ("standoff", "lateral", "tilt", "spin", "clearance")
CLEARANCE_STEP = 0.002  # m: how far an object that touches the hand at the start moves away
CLEARANCE_STEPS = 50
AXIS_TYPES = ("cylinder", "capsule", "box")  # objects with an axis laid across the approach


class FamilyError(ScenarioError):
    """A grasp family file with a bad value (which key, which value, what is allowed)."""


# -- the family ---------------------------------------------------------------------------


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
        from ..modes import Objective, Planes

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


# -- where the objects go -------------------------------------------------------------------


@dataclass(frozen=True)
class GraspFrame:
    """A grasp type's frame in the wrist frame (wrist at the origin, rest posture) [m].

    ``origin`` c: centroid of the grasp's contact points; ``approach`` a: the unit
    direction the hand's contact points close in; ``across`` and ``normal``
    (= a x across) complete a right-handed frame.
    """

    origin: np.ndarray
    approach: np.ndarray
    across: np.ndarray
    normal: np.ndarray


def _contact_points(hand: Hand, roles: list[str], joints: np.ndarray):
    """Centres of the roles' contact surfaces and their Jacobians w.r.t. the joint coordinates."""
    m = hand.model
    d = m.createData()
    q = hand.configuration(joints)
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    points, jacobians = [], []
    for role in roles:
        s = hand.surface(role)
        oMf = d.oMf[s.frame_id]
        p = oMf.act(pin.SE3(s.placement)).translation.copy()
        Jf = pin.getFrameJacobian(m, d, s.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        Jp = Jf[:3] - pin.skew(p - oMf.translation) @ Jf[3:]  # v_p = v_f + w x (p - f)
        points.append(p)
        jacobians.append(Jp[:, 6:])
    return np.array(points), jacobians


def closing_axis(hand: Hand) -> tuple[np.ndarray, np.ndarray]:
    """(a, f): the approach axis (see module docstring) and the wrist-to-contacts direction."""
    roles = sorted(hand.spec.contacts)
    if len(roles) < 2:
        raise SynergyError(
            f"{hand.spec.path or hand.urdf_path}: deriving synergies needs at least two contact "
            f"roles in the spec's [contacts] (to find the direction the hand closes in); "
            f"it has {roles or 'none'}"
        )
    P, J = _contact_points(hand, roles, hand.rest_posture())
    centre = P.mean(axis=0)
    grad = sum(2.0 * (P[i] - centre) @ J[i] for i in range(len(roles)))
    v = np.array([J[i] @ (-grad) for i in range(len(roles))])
    norms = np.linalg.norm(v, axis=1)
    if np.any(norms < 1e-12):
        stuck = [roles[i] for i in np.nonzero(norms < 1e-12)[0]]
        raise SynergyError(
            f"contact role(s) {stuck} do not move when the hand closes at its rest posture "
            "(a singular rest posture?): give the spec a [posture] with slightly flexed digits"
        )
    a = (v / norms[:, None]).mean(axis=0)
    if np.linalg.norm(a) < 1e-9:
        raise SynergyError("the contact points close symmetrically: no approach axis")
    f = centre / max(np.linalg.norm(centre), 1e-12)
    return a / np.linalg.norm(a), f


def grasp_frame(hand: Hand, contacts: list[str]) -> GraspFrame:
    """The frame an object of a grasp type is placed in (see the module docstring)."""
    a, f = closing_axis(hand)
    P, _ = _contact_points(hand, list(contacts), hand.rest_posture())
    c = P.mean(axis=0)
    across = np.cross(a, f)
    if np.linalg.norm(across) < 0.1:  # the digits close towards the wrist: use their spread
        allp, _ = _contact_points(hand, sorted(hand.spec.contacts), hand.rest_posture())
        spread = allp - allp.mean(axis=0)
        spread -= np.outer(spread @ a, a)
        across = np.linalg.svd(spread, full_matrices=False)[2][0]
        across *= 1.0 if across[np.argmax(np.abs(across))] > 0 else -1.0
    across -= (across @ a) * a
    across /= np.linalg.norm(across)
    return GraspFrame(c, a, across, np.cross(a, across))


def _extent(obj, direction: np.ndarray) -> float:
    """Half-extent of an object along a unit direction, from its support function [m]."""
    import casadi as ca

    P = ca.DM(obj.params())
    low = min(float(ca.DM(e)) for e in obj.lower_support(ca.DM(-direction), P))
    # min over the object of (-n).x = -(max of n.x): max n.x - n.p is the half-extent
    return float(-low - direction @ obj.position)


def _uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(lo + (hi - lo) * rng.random())


def _axis_rotation(frame: GraspFrame, spin: float, tilt: float) -> np.ndarray:
    """A rotation whose z axis lies across the approach (turned by spin, tilted by tilt)."""
    a, e1, e2 = frame.approach, frame.across, frame.normal
    z = math.cos(tilt) * (math.cos(spin) * e1 + math.sin(spin) * e2) + math.sin(tilt) * a
    z /= np.linalg.norm(z)
    x = a - (a @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


@dataclass(frozen=True)
class PlannedGrasp:
    """One grasp of the plan: its type, contact roles and the object (a make_object dict)."""

    index: int
    grasp: str
    contacts: tuple[str, ...]
    object: dict


def plan_grasps(
    hand: Hand, family: Family, seed: int | None = None
) -> tuple[list[PlannedGrasp], list[dict]]:
    """The grasps of ``family`` for ``hand``: (planned grasps, skipped grasp types).

    A grasp type whose contact roles the hand's spec lacks is skipped (listed with
    the missing roles).  Deterministic: the same hand, family and seed give the same plan.
    """
    seed = family.seed if seed is None else int(seed)
    roles = set(hand.spec.contacts)
    planned: list[PlannedGrasp] = []
    skipped: list[dict] = []
    q_rest = hand.configuration(hand.rest_posture())
    for gi, g in enumerate(family.grasps):
        missing = [c for c in g.contacts if c not in roles]
        if missing:
            skipped.append({"grasp": g.name, "missing_roles": missing})
            continue
        frame = grasp_frame(hand, list(g.contacts))
        for oi, entry in enumerate(g.objects):
            rng = np.random.default_rng([seed, gi, oi])
            pl = family.placement(entry)
            for _ in range(entry.count):
                dims = {name: _uniform(rng, lo, hi) for name, lo, hi in entry.ranges}
                spin = _uniform(rng, *pl["spin"])
                tilt = _uniform(rng, -pl["tilt"], pl["tilt"])
                standoff = _uniform(rng, *pl["standoff"])
                shift = [_uniform(rng, -pl["lateral"], pl["lateral"]) for _ in range(2)]
                R = (
                    _axis_rotation(frame, spin, tilt)
                    if entry.type in AXIS_TYPES
                    else np.column_stack([frame.across, frame.normal, frame.approach])
                )
                obj = make_object({"type": entry.type, "rotation": R.tolist(), **dims})
                t = standoff + _extent(obj, frame.approach)
                side = shift[0] * frame.across + shift[1] * frame.normal
                for _ in range(CLEARANCE_STEPS):
                    centre = frame.origin + t * frame.approach + side
                    obj.position = centre
                    if min(link_distances(hand, q_rest, obj).values()) >= pl["clearance"]:
                        break
                    t += CLEARANCE_STEP
                spec = {"type": entry.type, "position": centre.tolist(), "rotation": R.tolist()}
                spec.update(dims)
                planned.append(PlannedGrasp(len(planned), g.name, tuple(g.contacts), spec))
    return planned, skipped


# -- solving ----------------------------------------------------------------------------------


class _GraspSolver:
    """Solves planned grasps on one hand, one NLP per (object type, contacts).

    The NLPs come from a :class:`~pingrasp.study.cache.ProblemCache` (the full joint
    model, the family's N, objective and non-penetration mode); every grasp is a
    cold start from the hand's rest posture with the wrist at the origin.
    """

    def __init__(self, hand: Hand, family: Family, cache: ProblemCache | None = None):
        self.hand = hand
        self.family = family
        self.cache = ProblemCache() if cache is None else cache

    def problem(self, kind: str, contacts: tuple[str, ...]):
        return self.cache.problem(
            self.hand, OBJECT_TYPES[kind], contacts, nodes=self.family.nodes,
            objective=self.family.objective, non_penetration=self.family.non_penetration,
        )  # fmt: skip

    def solve(self, g: PlannedGrasp) -> dict:
        """The facts of one solve (deterministic ones only, plus its time [s])."""
        out = {"index": g.index, "grasp": g.grasp}
        try:
            obj = make_object(g.object)
            prob = self.problem(obj.kind, g.contacts)
            q0 = self.hand.configuration(self.hand.rest_posture())
            r = prob.solve(
                obj, q0, objective=self.family.objective,
                non_penetration=self.family.non_penetration,
            )  # fmt: skip
        except Exception as exc:  # noqa: BLE001 - one grasp's failure is recorded, not fatal
            out.update(status="error", error=f"{type(exc).__name__}: {exc}", converged=False)
            return out
        out.update(
            status=r.status,
            converged=bool(r.converged),
            iterations=int(r.iterations),
            J1=float(r.J1),
            J2=float(r.J2),
            constraint_violation=float(r.constraint_violation),
            posture=self.hand.joint_coordinates(r.q_final).tolist(),
            solve_time_s=float(r.solve_time),
        )
        return out


_WORKER: _GraspSolver | None = None


def _init_worker(urdf: str, spec: HandSpec, family: Family) -> None:
    """A worker process's start: its own hand and solver, for its lifetime."""
    global _WORKER
    _WORKER = _GraspSolver(Hand(urdf, spec), family)


def _work(group: list[PlannedGrasp]) -> list[dict]:
    assert _WORKER is not None
    return [_WORKER.solve(g) for g in group]


def _died(group: list[PlannedGrasp], failure: Failure) -> list[dict]:
    """The outcomes of a group whose worker failed (died, or the group did not pickle)."""
    what = "worker process died while solving this grasp" if failure.died else "worker failed"
    error = f"{what} ({failure.error})"
    return [{"index": g.index, "grasp": g.grasp, "status": "error", "error": error,
             "converged": False} for g in group]  # fmt: skip


def solve_grasps(
    hand: Hand,
    family: Family,
    planned: list[PlannedGrasp],
    *,
    jobs: int = 1,
    progress: Callable[[int, int, dict], None] | None = None,
) -> list[dict]:
    """Solve the planned grasps (``jobs`` worker processes); the outcomes in plan order.

    With ``jobs > 1`` the grasps of one structure (object type, contacts) go to one
    worker together, so each NLP is built once; the largest groups go first.  A group
    whose worker dies is retried alone (:class:`~pingrasp.study.pool.ProcessPool`);
    if it kills its process again, its grasps are recorded as errors.  Every grasp is
    a cold start, so where it is solved does not change its outcome.
    """
    total = len(planned)
    outcomes: dict[int, dict] = {}

    def done(o: dict) -> None:
        outcomes[o["index"]] = o
        if progress is not None:
            progress(len(outcomes), total, o)

    if jobs <= 1 or total <= 1:
        solver = _GraspSolver(hand, family)
        for g in planned:
            done(solver.solve(g))
    else:
        groups: dict[tuple, list[PlannedGrasp]] = {}
        for g in planned:
            groups.setdefault((g.object["type"], g.contacts), []).append(g)
        order = sorted(groups.values(), key=lambda grp: (-len(grp), grp[0].index))
        pool = ProcessPool(
            min(int(jobs), len(order)), initializer=_init_worker,
            initargs=(str(hand.urdf_path), hand.spec, family),
        )  # fmt: skip
        for i, result in pool.run(_work, order):
            for o in _died(order[i], result) if isinstance(result, Failure) else result:
                done(o)
    return [outcomes[g.index] for g in planned]


# -- principal components -----------------------------------------------------------------------


def principal_components(
    postures: np.ndarray,
    joint_names: list[str],
    *,
    rtol: float = RANK_RTOL,
    source: str = "<derived>",
) -> tuple[SynergyBasis, dict]:
    """PCA of postures (m x n) [rad]: the mean and eigen-postures by decreasing variance.

    X - qm = U Sigma V^T (SVD of the centred postures); component j is V[:, j] with
    variance sigma_j^2 / (m - 1) [rad^2]; components with sigma_j <= rtol sigma_1 are
    left out (the rank of the postures).  Each component's sign makes its largest
    entry (the first of equals) positive.  Returns the basis and a dict with the
    variances of every direction, the explained fractions and the rank.
    """
    X = np.asarray(postures, dtype=float)
    if X.ndim != 2 or X.shape[1] != len(joint_names):
        raise SynergyError(f"postures must be (m, {len(joint_names)}), got {X.shape}")
    m = X.shape[0]
    if m < 2:
        raise SynergyError(f"a principal component analysis needs >= 2 postures, got {m}")
    mean = X.mean(axis=0)
    _, s, Vt = np.linalg.svd(X - mean, full_matrices=False)
    variance_all = s**2 / (m - 1)
    total = float(variance_all.sum())
    if not total > 0:
        raise SynergyError("the postures are all the same: no component has any variance")
    rank = int(np.sum(s > rtol * s[0]))
    V = Vt[:rank].T.copy()
    for j in range(rank):
        k = int(np.argmax(np.abs(V[:, j])))
        if V[k, j] < 0:
            V[:, j] = -V[:, j]
    basis = SynergyBasis(list(joint_names), mean, V, variance_all[:rank], source)
    info = {
        "grasps": m,
        "rank": rank,
        "rank_rtol": rtol,
        "singular_values": s.tolist(),
        "variance_rad2": variance_all[:rank].tolist(),
        "variance_dropped_rad2": variance_all[rank:].tolist(),
        "explained": (variance_all[:rank] / total).tolist(),
        "cumulative": np.cumsum(variance_all[:rank] / total).tolist(),
    }
    return basis, info


# -- the derivation -----------------------------------------------------------------------------


@dataclass
class DeriveReport:
    """What a derivation did: the plan, each grasp's outcome, the PCA, and its time [s]."""

    hand: str
    family: str
    seed: int
    planned: list[PlannedGrasp]
    skipped: list[dict]
    outcomes: list[dict]
    pca: dict
    wall_time_s: float = 0.0
    jobs: int = 1
    extra: dict = field(default_factory=dict)

    @property
    def converged(self) -> int:
        return sum(bool(o.get("converged")) for o in self.outcomes)

    def counts(self) -> dict[str, dict[str, int]]:
        """Per grasp type (family order): planned and converged grasps."""
        out: dict[str, dict[str, int]] = {}
        for g, o in zip(self.planned, self.outcomes, strict=True):
            c = out.setdefault(g.grasp, {"planned": 0, "converged": 0})
            c["planned"] += 1
            c["converged"] += bool(o.get("converged"))
        return out


def derive_synergies(
    hand: Hand,
    family: Family | str | Path | None = None,
    *,
    seed: int | None = None,
    jobs: int = 1,
    progress: Callable[[int, int, dict], None] | None = None,
) -> tuple[SynergyBasis, DeriveReport]:
    """Derive ``hand``'s synergy basis from its own grasps (see the module docstring).

    ``family``: a :class:`Family`, a family file, or None for the built-in
    ``everyday`` family; ``seed`` overrides the family's; ``jobs`` worker
    processes solve the grasps (the result does not depend on it); ``progress(done,
    total, outcome)`` is called after each grasp.  The basis's rows are the hand's
    joints (its joint coordinates, in the hand's order).
    """
    t0 = time.perf_counter()
    if not isinstance(family, Family):
        family = Family.load(family)
    if any(hand.model.joints[hand.model.getJointId(n)].nv != 1 for n in hand.joint_names):
        raise SynergyError("deriving synergies needs a hand whose joints all have one DoF")
    seed = family.seed if seed is None else int(seed)
    planned, skipped = plan_grasps(hand, family, seed)
    if not planned:
        raise SynergyError(
            f"no grasp of the family {family.name!r} fits the hand: its spec's contact roles "
            f"are {sorted(hand.spec.contacts)}; skipped: {skipped}"
        )
    outcomes = solve_grasps(hand, family, planned, jobs=jobs, progress=progress)
    ok = [o for o in outcomes if o.get("converged")]
    if len(ok) < 2:
        raise SynergyError(
            f"only {len(ok)} of {len(planned)} grasps converged: too few for a basis"
        )
    X = np.array([o["posture"] for o in ok])
    basis, pca = principal_components(
        X, list(hand.joint_names), source=f"derived ({hand.name}, family {family.name})"
    )
    report = DeriveReport(
        hand=hand.name, family=family.name, seed=seed, planned=planned, skipped=skipped,
        outcomes=outcomes, pca=pca, wall_time_s=time.perf_counter() - t0, jobs=int(jobs),
    )  # fmt: skip
    report.extra["family_file"] = None if family.path is None else str(family.path)
    report.extra["family_sha256"] = family.sha256
    report.extra["nodes"] = family.nodes
    report.extra["non_penetration"] = family.non_penetration
    return basis, report


# -- files ------------------------------------------------------------------------------------


def sidecar_path(out: str | Path) -> Path:
    """The provenance file beside a basis file: ``<stem>.json`` (hand.synergies.csv -> .json)."""
    return Path(out).with_suffix(".json")


def provenance(hand: Hand, basis: SynergyBasis, report: DeriveReport, command: str) -> dict:
    """The sidecar's content: how the basis was made, every grasp (the converged ones with
    their final posture [rad] over ``joints``), the variances; no dates or times."""
    grasps = []
    for g, o in zip(report.planned, report.outcomes, strict=True):
        entry = {"index": g.index, "grasp": g.grasp, "contacts": list(g.contacts),
                 "object": g.object, "status": o.get("status"),
                 "converged": bool(o.get("converged"))}  # fmt: skip
        for key in ("iterations", "J1", "J2", "constraint_violation", "error"):
            if key in o:
                entry[key] = o[key]
        if o.get("converged"):
            entry["posture_rad"] = o["posture"]
        grasps.append(entry)
    spec = hand.spec.path
    return {
        "format": FORMAT,
        "command": command,
        "hand": hand.name,
        "urdf": hand.urdf_path.name,
        "urdf_sha256": file_digest(hand.urdf_path),
        "spec": None if spec is None else Path(spec).name,
        "spec_sha256": file_digest(spec),
        "family": report.family,
        "family_file": None if not report.extra.get("family_file") else
        Path(report.extra["family_file"]).name,
        "family_sha256": report.extra.get("family_sha256"),
        "seed": report.seed,
        "nodes": report.extra.get("nodes"),
        "objective": "j1+j2",
        "model": "full (the spec's coordination at every node)",
        "non_penetration": report.extra.get("non_penetration"),
        "versions": versions(),
        "code_sha256": code_digest(),
        "joints": basis.joint_names,
        "grasps_planned": len(report.planned),
        "grasps_converged": report.converged,
        "per_grasp_type": report.counts(),
        "skipped_grasp_types": report.skipped,
        "components": basis.n_components,
        "rank_rtol": report.pca["rank_rtol"],
        "variance_rad2": report.pca["variance_rad2"],
        "explained": report.pca["explained"],
        "cumulative": report.pca["cumulative"],
        "variance_dropped_rad2": report.pca["variance_dropped_rad2"],
        "units": "radians; variance in rad^2; object sizes and positions in metres (wrist frame)",
        "grasps": grasps,
    }  # fmt: skip


def basis_csv(basis: SynergyBasis, header: list[str]) -> str:
    """The CSV text the loader reads (``joint, mean_rad, pc1..pcK``), after ``#`` comment lines."""
    buf = io.StringIO()
    for line in header:
        buf.write(f"# {line}\n" if line else "#\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["joint", CSV_MEAN_COLUMN] + [f"pc{j + 1}" for j in range(basis.n_components)])
    for i, name in enumerate(basis.joint_names):
        w.writerow([name] + [repr(float(v)) for v in (basis.mean[i], *basis.components[i])])
    return buf.getvalue()


def write_basis(
    hand: Hand, basis: SynergyBasis, report: DeriveReport, out: str | Path, command: str
) -> tuple[Path, Path]:
    """Write the basis CSV and its provenance sidecar ``<stem>.json``; returns both paths."""
    from ..result import atomic_write_text

    out = Path(out)
    if out.suffix.lower() != ".csv":
        raise SynergyError(f"{out}: a derived basis is written as .csv (joint, mean_rad, pc...)")
    side = sidecar_path(out)
    var = ", ".join(f"{v:.4g}" for v in report.pca["variance_rad2"])
    cum = ", ".join(f"{c:.4f}" for c in report.pca["cumulative"])
    header = [
        f"Synergy basis of {hand.name} derived from its own grasps (pingrasp.derive).",
        f"command: {command}",
        f"family {report.family} (sha256 {report.extra.get('family_sha256')}), seed {report.seed}",
        f"{report.converged} of {len(report.planned)} full-model J1+J2 grasps converged; "
        f"{basis.n_components} components (rank of the postures)",
        f"variance [rad^2] per component: {var}",
        f"cumulative fraction of the variance: {cum}",
        f"rows: the hand's joints; mean_rad = mean posture [rad]; pc<j> = eigen-posture j "
        f"(unit vector). Provenance: {side.name}",
    ]
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, basis_csv(basis, header))
    doc = provenance(hand, basis, report, command)
    atomic_write_text(side, json.dumps(doc, indent=1, allow_nan=False) + "\n")
    return out, side


def read_variance(path: str | Path) -> np.ndarray | None:
    """The per-component variance [rad^2] from a basis's sidecar, or None if it has none."""
    side = sidecar_path(path)
    if not side.is_file():
        return None
    try:
        data = json.loads(side.read_text())
    except ValueError:
        return None
    v = data.get("variance_rad2") if isinstance(data, dict) else None
    return None if v is None else np.array(v, dtype=float)


__all__ = [
    "DEFAULT_FAMILY",
    "DeriveReport",
    "Family",
    "FamilyError",
    "GraspFrame",
    "PlannedGrasp",
    "derive_synergies",
    "grasp_frame",
    "plan_grasps",
    "principal_components",
    "read_variance",
    "solve_grasps",
    "write_basis",
]
