"""A hand: its URDF loaded through Pinocchio (free-flyer wrist added) plus its spec.

The spec (TOML, beside the URDF by default) holds everything hand-specific that
a URDF cannot say: which links are the contact links, how the hand's joints
correspond to the joints of a synergy matrix, the finger-coordination
constraints of the full-joint model, a rest posture and the hand's own default
synergy basis (``[synergies] default = FILE``, see :mod:`pingrasp.derive`).  No
code in pingrasp names a link or a joint of a particular hand.
"""

from __future__ import annotations

import math
import os
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import (
    ContactGeometryError,
    HandFileError,
    JointNotFound,
    LinkNotFound,
    ScenarioError,
    SpecError,
    unknown_names,
)
from .fit import FitError, SurfaceFit, fit_pad_sphere, frame_along
from .subtree import subtree_urdf

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BUILTIN_DIR = Path(__file__).resolve().parents[1] / "hands"
BUILTIN_HANDS = {"hand": "hand.urdf", "paradigmatic": "paradigmatic.urdf", "dex3": "dex3.toml"}
# the surface kinds of contact links, and the coal shapes (lower-case class names) they come from
SURFACE_KINDS = ("cylinder", "capsule", "sphere", "box_face")
GEOMETRY_KINDS = dict(cylinder="cylinder", capsule="capsule", sphere="sphere", box="box_face")
# meshes (coal's BVH models and convex hulls): a sphere fitted to the pad region
MESH_KINDS = ("bvhmodelobbrss",)
BOX_FACE_MARGIN = 0.1  # a box face's contact stays this fraction of each half-extent off its edges
PAD_TOL = 1e-12  # [rad] slack of the pad-reachability check


@dataclass(frozen=True, eq=False)
class Pad:
    """Where on a contact link a contact may be: a cone of outward surface normals.

    ``direction`` (3,): unit vector in the LINK frame, the outward surface normal at the
    pad's centre (e.g. the fingertip pulp: -z of a phalanx of the human hand);
    ``half_angle`` [rad] in (0, pi]: a contact's outward normal n may be at most this
    far from it (n . direction >= cos(half_angle)).
    """

    direction: np.ndarray
    half_angle: float

    def __eq__(self, other) -> bool:
        if not isinstance(other, Pad):
            return NotImplemented
        return self.half_angle == other.half_angle and np.array_equal(
            self.direction, other.direction
        )

    def __hash__(self) -> int:
        return hash((tuple(self.direction), self.half_angle))


def parse_pad(where, key: str, entry) -> Pad:
    """A ``[pads]`` entry ``{ direction = [x, y, z], half_angle_deg = A }``, checked."""
    what = f"[pads] {key}"
    if not isinstance(entry, dict):
        raise SpecError(where, f"{what}: expected {{ direction = [x, y, z], half_angle_deg = A }}")
    if msg := unknown_names(entry, {"direction", "half_angle_deg"}):
        raise SpecError(where, f"{what}: {msg}")
    for name in ("direction", "half_angle_deg"):
        if name not in entry:
            raise SpecError(where, f"{what}: needs {name}")
    d = entry["direction"]
    if (
        not isinstance(d, list)
        or len(d) != 3
        or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in d)
    ):
        raise SpecError(where, f"{what}: direction must be 3 numbers [x, y, z], got {d!r}")
    v = np.array(d, dtype=float)
    norm = float(np.linalg.norm(v))
    if not np.all(np.isfinite(v)) or not norm > 1e-12:
        raise SpecError(where, f"{what}: direction must be a finite nonzero vector, got {d!r}")
    v = v / norm
    v.setflags(write=False)
    angle = _number(where, f"{what}: half_angle_deg", entry["half_angle_deg"])
    if not 0.0 < angle <= 180.0:
        raise SpecError(where, f"{what}: half_angle_deg must be in (0, 180], got {angle!r}")
    return Pad(v, math.radians(angle))


@dataclass(frozen=True)
class SynergyLink:
    """How one hand joint reads a synergy joint: ``q_hand = sign * q_synergy + offset`` [rad]."""

    synergy: str
    sign: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class RatioCoupling:
    """``q[joint] = ratio * q[reference]`` (e.g. DIP = 2/3 PIP)."""

    joint: str
    reference: str
    ratio: float


@dataclass(frozen=True)
class BandCoupling:
    """``|q[a] - q[b]| <= max_difference`` [rad] (neighbouring MCP flexions)."""

    a: str
    b: str
    max_difference: float


@dataclass
class HandSpec:
    """The hand-specific facts a URDF does not carry (see module docstring)."""

    path: Path | None
    name: str = ""
    urdf: Path | None = None
    contacts: dict[str, str] = field(default_factory=dict)
    synergy_map: dict[str, SynergyLink] = field(default_factory=dict)
    ratios: list[RatioCoupling] = field(default_factory=list)
    bands: list[BandCoupling] = field(default_factory=list)
    posture: dict[str, float] = field(default_factory=dict)
    # [synergies] default = FILE: the hand's own synergy basis (relative to the spec)
    default_synergies: Path | None = None
    # [hand] package_dirs = [...]: where package://NAME/... meshes are (relative to the spec)
    package_dirs: list[Path] = field(default_factory=list)
    # [pads]: contact role or link name -> its pad (checked against the hand when loaded)
    pads: dict[str, Pad] = field(default_factory=dict)
    # [hand] root = LINK: load only that link's sub-tree of the URDF (a hand in a robot)
    root: str | None = None

    def pad_for(self, role: str, link: str) -> Pad | None:
        """The pad of a contact role on ``link``: the role's entry, else the link's, else None."""
        return self.pads.get(role, self.pads.get(link))

    @classmethod
    def load(cls, path: str | Path) -> HandSpec:
        path = Path(path)
        if not path.is_file():
            raise HandFileError(path, "hand spec file not found")
        try:
            data = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise HandFileError(path, f"malformed TOML: {exc}") from None
        return cls.from_dict(data, path)

    @classmethod
    def from_dict(cls, data: dict, path: Path | None = None) -> HandSpec:
        where = path if path is not None else "<spec>"
        known = {"hand", "contacts", "synergy_map", "coordination", "posture", "synergies", "pads"}
        if msg := unknown_names(data, known, "section"):
            raise SpecError(where, msg)
        hand = data.get("hand", {})
        if msg := unknown_names(hand, {"name", "urdf", "package_dirs", "root"}):
            raise SpecError(where, f"[hand] {msg}")
        urdf = hand.get("urdf")
        base = path.parent if path is not None else Path.cwd()
        spec = cls(path=path, name=str(hand.get("name", "")))
        dirs = hand.get("package_dirs", [])
        if isinstance(dirs, str) or not all(isinstance(d, str) for d in dirs):
            raise SpecError(where, f"[hand] package_dirs must be a list of folders, got {dirs!r}")
        spec.package_dirs = [base / d for d in dirs]
        if isinstance(urdf, str) and urdf.startswith("package://"):
            spec.urdf = find_package_file(urdf, package_roots(spec.package_dirs), where)
        else:
            spec.urdf = (base / urdf) if urdf else None
        root = hand.get("root")
        if root is not None and (not isinstance(root, str) or not root.strip()):
            raise SpecError(where, f"[hand] root must be a link name, got {root!r}")
        spec.root = root
        for role, link in data.get("contacts", {}).items():
            if not isinstance(link, str):
                raise SpecError(where, f"[contacts] {role} must be a link name, got {link!r}")
            spec.contacts[role] = link
        pads = data.get("pads", {})
        if not isinstance(pads, dict):
            raise SpecError(where, f"[pads] must be a table (ROLE = {{ ... }}), got {pads!r}")
        for key, entry in pads.items():
            spec.pads[key] = parse_pad(where, key, entry)
        for joint, entry in data.get("synergy_map", {}).items():
            if isinstance(entry, str):
                entry = {"synergy": entry}
            if not isinstance(entry, dict) or "synergy" not in entry:
                raise SpecError(where, f"[synergy_map] {joint}: expected {{ synergy = NAME, ... }}")
            if msg := unknown_names(entry, {"synergy", "sign", "offset"}):
                raise SpecError(where, f"[synergy_map] {joint}: {msg}")
            sign = entry.get("sign", 1.0)
            if isinstance(sign, bool) or sign not in (1, -1):
                msg = f"[synergy_map] {joint}: sign must be +1 or -1, got {sign!r}"
                raise SpecError(where, msg)
            offset = _number(where, f"[synergy_map] {joint}: offset", entry.get("offset", 0.0))
            spec.synergy_map[joint] = SynergyLink(str(entry["synergy"]), float(sign), offset)
        coord = data.get("coordination", {})
        for i, r in enumerate(coord.get("ratio", [])):
            try:
                spec.ratios.append(RatioCoupling(r["joint"], r["reference"], float(r["ratio"])))
            except (KeyError, TypeError, ValueError):
                raise SpecError(
                    where, f"[[coordination.ratio]] #{i + 1}: needs joint, reference, ratio"
                ) from None
        for i, b in enumerate(coord.get("band", [])):
            try:
                a, bb = b["joints"]
                d = float(b["max_difference"])
            except (KeyError, TypeError, ValueError):
                raise SpecError(
                    where, f"[[coordination.band]] #{i + 1}: needs joints = [A, B], max_difference"
                ) from None
            if d < 0:
                raise SpecError(where, f"[[coordination.band]] #{i + 1}: max_difference {d} < 0")
            spec.bands.append(BandCoupling(a, bb, d))
        for joint, value in data.get("posture", {}).items():
            spec.posture[joint] = _number(where, f"[posture] {joint}", value)
        syn = data.get("synergies", {})
        if not isinstance(syn, dict):
            raise SpecError(where, f"[synergies] must be a table (default = FILE), got {syn!r}")
        if msg := unknown_names(syn, {"default"}):
            raise SpecError(where, f"[synergies] {msg}")
        if "default" in syn:
            if not isinstance(syn["default"], str) or not syn["default"].strip():
                msg = f"[synergies] default must be a file name, got {syn['default']!r}"
                raise SpecError(where, msg)
            spec.default_synergies = base / syn["default"]
        return spec


def _number(where, what: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(where, f"{what} must be a number, got {value!r}")
    return float(value)


@dataclass
class ContactSurface:
    """The collision primitive of a contact link, on which a contact point rho lives.

    ``placement`` (4x4) is the pose of the primitive in the link frame; the
    primitive's own axis is its local z (cylinder and capsule, as in URDF and
    coal).  ``radius`` and ``half_length`` in metres (half_length = 0 for a sphere).

    A ``box_face`` is the face of a box link chosen by its pad (the face whose outward
    normal is closest to the pad's direction): ``placement`` is then the FACE's frame
    (origin at the face's centre, z its outward normal, x and y along its edges),
    ``half_extents`` (2,) its half-sizes along x and y [m], and ``radius`` and
    ``half_length`` are 0.  ``pad``: the spec's pad for the role (else for the link).
    """

    role: str
    link: str
    frame_id: int
    kind: str
    radius: float
    half_length: float
    placement: np.ndarray
    geometry: str = ""  # name of the collision object in the GeometryModel
    pad: Pad | None = None
    half_extents: np.ndarray | None = None  # box_face only: the face's half-sizes (x, y) [m]
    #: a mesh link's: the sphere fitted to its pad region (:mod:`pingrasp.model.fit`)
    fit: SurfaceFit | None = None


def _check_xml(path: Path) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise HandFileError(path, f"malformed XML: {exc}") from None
    if root.tag != "robot":
        raise HandFileError(path, f"not a URDF: root element is <{root.tag}>, expected <robot>")
    return root


def installed_shares() -> list[Path]:
    """The ``share`` folders of ROS packages installed as Python wheels (cmeel's
    ``cmeel.prefix/share`` in each site-packages folder on ``sys.path``)."""
    out = []
    for entry in sys.path:
        share = Path(entry or ".") / "cmeel.prefix" / "share"
        if share.is_dir() and share not in out:
            out.append(share)
    return out


def package_roots(package_dirs: list[Path]) -> list[Path]:
    """Where a spec's ``urdf = "package://NAME/..."`` is looked for, in order: the spec's
    ``[hand] package_dirs``, ``$ROS_PACKAGE_PATH``, the installed wheels' shares."""
    env = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    return list(dict.fromkeys([*package_dirs, *env, *installed_shares()]))


def find_package_file(url: str, roots: list[Path], where) -> Path:
    """The file ``package://NAME/REST`` as ``ROOT/NAME/REST`` for the first root that has it."""
    rest = url[len("package://") :]
    for root in roots:
        if (root / rest).is_file():
            return root / rest
    raise HandFileError(
        where,
        f"[hand] urdf = {url!r}: not found in {[str(r) for r in roots]} (the spec's "
        "[hand] package_dirs, $ROS_PACKAGE_PATH, the share folders of installed wheels)",
    )


def mesh_search_dirs(urdf: Path, spec: HandSpec) -> list[Path]:
    """Where ``package://NAME/...`` meshes are looked for, in order (as ``DIR/NAME/...``).

    The spec's ``[hand] package_dirs``, then ``$ROS_PACKAGE_PATH``, then the URDF's
    folder and each of its ancestors (a URDF at ``.../NAME/urdf/hand.urdf`` finds
    ``package://NAME/meshes/...`` in ``...``), then the share folders of ROS packages
    installed as Python wheels (:func:`installed_shares`).  Relative mesh paths are the
    URDF's folder's, whatever this says.
    """
    env = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    ancestors = [urdf.resolve().parent, *urdf.resolve().parent.parents]
    out: list[Path] = []
    for d in [*spec.package_dirs, *env, *ancestors, *installed_shares()]:
        if d not in out:
            out.append(d)
    return out


def resolve_hand_path(name_or_path: str | Path) -> Path:
    """A built-in hand name ('hand', 'paradigmatic') or a path to a URDF / spec file."""
    if str(name_or_path) in BUILTIN_HANDS:
        return BUILTIN_DIR / BUILTIN_HANDS[str(name_or_path)]
    return Path(name_or_path)


class Hand:
    """A hand model: Pinocchio kinematics with a free-flyer wrist, geometry and spec.

    Configurations are Pinocchio's: ``q`` (``model.nq``; wrist position [m] and
    unit quaternion (x, y, z, w) first) and velocities/increments ``v``
    (``model.nv``; wrist twist in the wrist frame first, then one entry per joint
    DoF).  The "joint coordinates" are the entries of ``v`` after the 6 wrist ones.
    """

    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel
    spec: HandSpec
    urdf_path: Path
    joint_names: list[str]
    contact_surfaces: dict[str, ContactSurface]

    def __init__(self, urdf: str | Path, spec: str | Path | HandSpec | None = None):
        urdf = resolve_hand_path(urdf)
        if urdf.suffix == ".toml":  # given the spec: it names its URDF
            spec = HandSpec.load(urdf)
            if spec.urdf is None:
                raise SpecError(urdf, "[hand] urdf = ... is required when loading from a spec")
            urdf = spec.urdf
        if not urdf.is_file():
            raise HandFileError(urdf, "URDF file not found")
        robot = _check_xml(urdf)
        self.urdf_path = urdf.resolve()
        if spec is None:
            default = urdf.with_suffix(".toml")
            spec = HandSpec.load(default) if default.is_file() else HandSpec(path=None)
        elif not isinstance(spec, HandSpec):
            spec = HandSpec.load(spec)
        self.spec = spec
        pkg_dirs = [str(d) for d in mesh_search_dirs(urdf, spec)]
        try:
            self._build(urdf, robot, pkg_dirs)
        except (RuntimeError, ValueError, IndexError) as exc:
            hint = ""
            if "could not be found" in str(exc):
                hint = (
                    f" (searched for package:// meshes in {pkg_dirs}: name the packages' parent "
                    "folders in the spec's [hand] package_dirs, or in $ROS_PACKAGE_PATH)"
                )
            raise HandFileError(urdf, f"Pinocchio could not load it: {exc}{hint}") from None
        from .kinematics import check_supported  # local: kinematics imports casadi

        check_supported(self.model)
        # the model's frames are fixed once loaded: the links are read once
        self._link_index = dict.fromkeys(
            f.name for f in self.model.frames if f.type == pin.FrameType.BODY
        )
        self.joint_names = [self.model.names[i] for i in range(2, self.model.njoints)]
        self._check_spec()
        self.contact_surfaces = {
            role: self._contact_surface(role, link) for role, link in self.spec.contacts.items()
        }

    def _build(self, urdf: Path, robot: ET.Element, pkg_dirs: list[str]) -> None:
        """Pinocchio's model and geometry of the whole file, or of the spec's sub-tree."""
        ff, kinds = pin.JointModelFreeFlyer(), pin.GeometryType
        if self.spec.root is None:
            self.model = pin.buildModelFromUrdf(str(urdf), ff)
            build, source = pin.buildGeomFromUrdf, str(urdf)
        else:
            source = subtree_urdf(urdf, robot, self.spec.root, self._spec_where())
            self.model = pin.buildModelFromXML(source, ff)
            build = pin.buildGeomFromUrdfString
        self.collision_model = build(self.model, source, kinds.COLLISION, package_dirs=pkg_dirs)
        self.visual_model = build(self.model, source, kinds.VISUAL, package_dirs=pkg_dirs)

    # -- names and indices ---------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.spec.name or self.model.name

    @property
    def source(self) -> Path:
        """The file that loads this hand again with :class:`Hand`: its spec when the spec
        takes a sub-tree (``[hand] root``: the URDF alone is the whole robot), else the URDF."""
        if self.spec.root is not None and self.spec.path is not None:
            return Path(self.spec.path).resolve()
        return self.urdf_path

    @property
    def n_joints(self) -> int:
        """Joint coordinates (DoF after the wrist): nv - 6."""
        return self.model.nv - 6

    @property
    def link_names(self) -> list[str]:
        return list(self._links())

    def _links(self) -> dict[str, None]:
        """The link names as the keys of a dict (in the model's order), read once at load."""
        return self._link_index

    def joint_id(self, name: str, where: str = "") -> int:
        if name not in self.joint_names:
            raise JointNotFound(self._spec_where(), name, self.joint_names, where)
        return self.model.getJointId(name)

    def v_index(self, name: str, where: str = "") -> int:
        """Index of a 1-DoF joint in the joint coordinates (0 ... n_joints - 1)."""
        j = self.model.joints[self.joint_id(name, where)]
        if j.nv != 1:
            raise SpecError(self._spec_where(), f"joint {name!r} has {j.nv} DoF, expected 1")
        return j.idx_v - 6

    def joints_at_limits(self, q, tol: float = 1e-4) -> list[tuple[str, str, float]]:
        """(joint, "lower" or "upper", value [rad]) of each one-coordinate joint within
        ``tol`` [rad] of a limit in configuration ``q`` (Pinocchio's layout)."""
        q = np.asarray(q, dtype=float)
        out = []
        for name in self.joint_names:
            j = self.model.joints[self.model.getJointId(name)]
            if j.nq != 1:
                continue
            k, v = j.idx_v - 6, float(q[j.idx_q])
            if v - self.lower[k] < tol:
                out.append((name, "lower", v))
            elif self.upper[k] - v < tol:
                out.append((name, "upper", v))
        return out

    def frame_id(self, link: str, where: str = "") -> int:
        if link not in self._links():
            raise LinkNotFound(self._spec_where(), link, self.link_names, where)
        return self.model.getFrameId(link, pin.FrameType.BODY)

    def contact_links(self, names: list[str]) -> list[str]:
        """Map contact roles (spec [contacts]) or link names to link names."""
        out = []
        for n in names:
            if n in self.spec.contacts:
                out.append(self.spec.contacts[n])
            elif n in self.link_names:
                out.append(n)
            else:
                raise LinkNotFound(
                    self._spec_where(),
                    n,
                    list(self.spec.contacts) + self.link_names,
                    "a contact is a role of the spec's [contacts] or a link name",
                )
        for k, link in enumerate(out):
            if link in out[:k]:
                first = names[out.index(link)]
                what = (
                    f"{first!r} is named twice" if first == names[k]
                    else f"{first!r} and {names[k]!r} are the same link {link!r}"
                )  # fmt: skip
                raise ScenarioError(f"contacts: {what}: each contact must be a different link")
        return out

    def surface(self, name: str) -> ContactSurface:
        """The contact surface of a contact role or link (read from its collision geometry)."""
        for s in self.contact_surfaces.values():
            if name in (s.role, s.link):
                return s
        link = self.contact_links([name])[0]
        surf = self._contact_surface(name, link)
        self.contact_surfaces[name] = surf
        return surf

    # -- limits and postures ---------------------------------------------------------------
    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits over the joint coordinates [rad or m]."""
        return self._limits(self.model.lowerPositionLimit, -np.inf)

    @property
    def upper(self) -> np.ndarray:
        return self._limits(self.model.upperPositionLimit, np.inf)

    def _limits(self, qlim: np.ndarray, fill: float) -> np.ndarray:
        out = np.full(self.n_joints, fill)
        for name in self.joint_names:
            j = self.model.joints[self.model.getJointId(name)]
            if j.nq == j.nv:
                out[j.idx_v - 6 : j.idx_v - 6 + j.nv] = qlim[j.idx_q : j.idx_q + j.nq]
        return out

    def rest_posture(self) -> np.ndarray:
        """The spec's [posture] over the joint coordinates (0 elsewhere), clipped to limits."""
        x = np.zeros(self.n_joints)
        for name, value in self.spec.posture.items():
            x[self.v_index(name, "[posture]")] = value
        return np.clip(x, self.lower, self.upper)

    def configuration(
        self, joints: np.ndarray, wrist: pin.SE3 | np.ndarray | None = None
    ) -> np.ndarray:
        """Pinocchio q from joint coordinates and a wrist pose (SE3 or 4x4; identity by default)."""
        joints = np.asarray(joints, dtype=float)
        if joints.shape != (self.n_joints,):
            raise ValueError(f"expected {self.n_joints} joint coordinates, got {joints.shape}")
        if wrist is None:
            wrist = pin.SE3.Identity()
        elif not isinstance(wrist, pin.SE3):
            wrist = pin.SE3(np.asarray(wrist, dtype=float))
        q = pin.neutral(self.model)
        q[:7] = pin.SE3ToXYZQUAT(wrist)
        for name in self.joint_names:
            j = self.model.joints[self.model.getJointId(name)]
            vals = joints[j.idx_v - 6 : j.idx_v - 6 + j.nv]
            if j.nq == j.nv:
                q[j.idx_q : j.idx_q + j.nq] = vals
            elif j.nq == 2 and j.nv == 1:  # continuous joint: (cos, sin)
                q[j.idx_q : j.idx_q + 2] = [np.cos(vals[0]), np.sin(vals[0])]
            else:  # pragma: no cover - rejected by check_supported for hands
                raise ValueError(f"joint {name!r}: cannot set from joint coordinates")
        return q

    def joint_coordinates(self, q: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`configuration` for the joint part."""
        return pin.difference(self.model, pin.neutral(self.model), np.asarray(q, float))[6:]

    # -- checks ------------------------------------------------------------------------------
    def _spec_where(self):
        return self.spec.path if self.spec.path is not None else self.urdf_path

    def _check_spec(self) -> None:
        for role, link in self.spec.contacts.items():
            self.frame_id(link, f"[contacts] {role}")
        for joint in self.spec.synergy_map:
            self.v_index(joint, "[synergy_map]")
        for r in self.spec.ratios:
            self.v_index(r.joint, "[[coordination.ratio]] joint")
            self.v_index(r.reference, "[[coordination.ratio]] reference")
        for b in self.spec.bands:
            self.v_index(b.a, "[[coordination.band]]")
            self.v_index(b.b, "[[coordination.band]]")
        for joint in self.spec.posture:
            self.v_index(joint, "[posture]")
        for key in self.spec.pads:
            if key not in self.spec.contacts and key not in self._links():
                raise SpecError(
                    self._spec_where(),
                    f"[pads] {key}: neither a contact role of [contacts] nor a link of the URDF"
                    f"{_close(key, list(self.spec.contacts) + self.link_names)}",
                )

    def _contact_surface(self, role: str, link: str) -> ContactSurface:
        return self.contact_surface(role, link, self.spec.pad_for(role, link))

    def contact_surface(self, role: str, link: str, pad: Pad | None) -> ContactSurface:
        """The surface a contact ``role`` on ``link`` would have with ``pad`` (not kept):
        ContactGeometryError or SpecError when the link's geometry cannot give one."""
        fid = self.frame_id(link, f"contact {role}")
        objs = [o for o in self.collision_model.geometryObjects if o.parentFrame == fid]
        if not objs:
            raise ContactGeometryError(
                link,
                "has no collision geometry; a contact link needs a cylinder, capsule, "
                "sphere or box <collision> in the URDF",
            )
        for obj in objs:
            kind = GEOMETRY_KINDS.get(type(obj.geometry).__name__.lower())
            if kind is None and type(obj.geometry).__name__.lower() in MESH_KINDS:
                kind = "mesh"
            if kind is None:
                continue
            g = obj.geometry
            fMg = self.model.frames[fid].placement.inverse() * obj.placement
            if kind == "mesh":
                surf = self._fitted_surface(role, link, fid, obj, fMg, pad)
            elif kind == "box_face":
                if pad is None:
                    raise SpecError(
                        self._spec_where(),
                        f"contact {role!r}: link {link!r} is a box; a box contact surface needs "
                        f"a [pads] entry ({role} = {{ direction = [x, y, z], half_angle_deg = A "
                        "}) naming its face (the face whose outward normal is closest to it)",
                    )
                placement, half = box_face(fMg.homogeneous, np.asarray(g.halfSide), pad.direction)
                surf = ContactSurface(
                    role, link, fid, kind, 0.0, 0.0, placement, obj.name, pad, half
                )
            else:
                half = float(getattr(g, "halfLength", 0.0))
                surf = ContactSurface(
                    role, link, fid, kind, float(g.radius), half, fMg.homogeneous, obj.name, pad
                )
            if pad is not None and pad_gap(surf) > pad.half_angle + PAD_TOL:
                raise SpecError(
                    self._spec_where(),
                    f"[pads] {role if role in self.spec.pads else link}: pad outside the link's "
                    f"surface: no point of the {kind} of link {link!r} has an outward normal "
                    f"within {math.degrees(pad.half_angle):g} deg of {pad.direction.tolist()} "
                    f"(the nearest is {math.degrees(pad_gap(surf)):.1f} deg away)",
                )
            return surf
        kinds = sorted({type(o.geometry).__name__ for o in objs})
        supported = ", ".join(k for k in GEOMETRY_KINDS) + ", mesh (with a pad)"
        raise ContactGeometryError(
            link, f"collision geometry is {', '.join(kinds)}; supported: {supported}"
        )

    def _fitted_surface(self, role, link, fid, obj, fMg, pad) -> ContactSurface:
        """The sphere fitted to the pad region of a mesh link (:func:`fit_pad_sphere`)."""
        key = role if role in self.spec.pads else link
        if pad is None:
            raise SpecError(
                self._spec_where(),
                f"contact {role!r}: link {link!r} is a mesh; a mesh contact surface is fitted "
                f"to its pad region and needs a [pads] entry ({role} = {{ direction = "
                "[x, y, z], half_angle_deg = A }: the outward normal at the pad's centre, in "
                "the link frame)",
            )
        g = obj.geometry
        vertices = np.asarray(g.vertices(), dtype=float)
        vertices = vertices @ fMg.rotation.T + fMg.translation  # in the link frame
        tri = np.array([[t[0], t[1], t[2]] for t in map(g.tri_indices, range(g.num_tris))])
        try:
            fit = fit_pad_sphere(vertices, pad.direction, pad.half_angle, tri)
        except FitError as exc:
            raise SpecError(
                self._spec_where(), f"[pads] {key}: link {link!r}'s mesh: {exc}"
            ) from None
        T = np.eye(4)  # the sphere's x axis is the pad direction: xi = (0, 0) at its centre
        T[:3, :3] = frame_along(pad.direction)
        T[:3, 3] = fit.centre
        used = Pad(pad.direction, min(pad.half_angle, math.hypot(*fit.half_angles)))
        return ContactSurface(
            role, link, fid, "sphere", fit.radius, 0.0, T, obj.name, used, fit=fit
        )

    def __repr__(self) -> str:
        return (
            f"Hand({self.name!r}, nq={self.model.nq}, nv={self.model.nv}, "
            f"contacts={list(self.spec.contacts)})"
        )


def box_face(
    box_in_link: np.ndarray, half_side: np.ndarray, direction: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(placement, half_extents) of the face of a box whose outward normal is closest to
    ``direction`` (link frame): the face's frame in the link frame (origin at its centre,
    z its outward normal, x and y along the box's other two axes, right-handed) and its
    half-sizes along x and y [m].  A tie between faces goes to the first of x, y, z."""
    R = box_in_link[:3, :3]
    d = R.T @ np.asarray(direction, dtype=float)  # in the box frame
    i = int(np.argmax(np.abs(d)))
    s = 1.0 if d[i] >= 0 else -1.0
    j, k = (i + 1) % 3, (i + 2) % 3
    E = np.eye(3)
    axes = np.column_stack([E[j], s * E[k], s * E[i]])  # x, y, z of the face in the box frame
    T = np.eye(4)
    T[:3, :3] = R @ axes
    T[:3, 3] = box_in_link[:3, 3] + R @ (s * half_side[i] * E[i])
    return T, np.array([half_side[j], half_side[k]], dtype=float)


def pad_gap(surface: ContactSurface) -> float:
    """The smallest angle [rad] between the pad's direction and an outward normal of the
    contact surface (0: some point of the surface has the pad's direction as normal)."""
    d = surface.placement[:3, :3].T @ surface.pad.direction  # in the primitive's frame
    if surface.kind in ("sphere", "capsule"):  # every direction is a normal somewhere
        return 0.0
    if surface.kind == "cylinder":  # normals (cos a, sin a, 0): the side only, no end caps
        return float(math.asin(min(1.0, abs(d[2]))))
    return float(math.acos(max(-1.0, min(1.0, d[2]))))  # box_face: its constant normal z


def _close(name: str, names: list[str]) -> str:
    import difflib

    close = difflib.get_close_matches(str(name), names, n=3, cutoff=0.6)
    return f" (did you mean {' or '.join(map(repr, close))}?)" if close else ""


def load_hand(urdf: str | Path = "hand", spec: str | Path | HandSpec | None = None) -> Hand:
    """Load a hand: a built-in name ('hand', 'paradigmatic'), a URDF path or a spec path."""
    return Hand(urdf, spec)
