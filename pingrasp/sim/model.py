"""A grasp result as a MuJoCo model: the hand fixed at the wrist pose, the object free.

:func:`build_model` reads a :class:`~pingrasp.result.GraspResult` (its ``urdf``,
``object`` and ``q_final``) and builds, through :class:`mujoco.MjSpec`, without
writing any file:

* **The hand**: its URDF parsed by MuJoCo (collision geometry only:
  ``discardvisual``; ``fusestatic`` off, so every URDF link stays a body of the
  same name and every joint a joint of the same name).  The URDF's root link is
  the base body and MuJoCo gives it no joint: it is **fixed** in the world, placed
  at the grasp's wrist pose ``q_final[:7]`` (Pinocchio's position and quaternion
  x, y, z, w, turned into MuJoCo's w, x, y, z).
* **Massless links** (the cardan helpers between a finger's MCP abduction and
  flexion, the thumb's CMC helper: no ``<inertial>``, no geometry) get an explicit
  mass of :data:`HELPER_MASS` and an inertia of :data:`HELPER_INERTIA` at their
  origin.  Neither ``inertiafromgeom`` (they have no geometry) nor
  ``balanceinertia`` (it fixes the triangle inequality, not a zero inertia) can
  give them one; they sit on the joint axes, so the tiny mass changes nothing the
  test measures.  Every other link keeps the URDF's mass and inertia.  The
  helpers stay massless in the URDFs on purpose (docs/model.md, "Masses and
  inertias"): Pinocchio needs no mass on them (M(q) is positive definite, every
  joint moving a massive child) and :class:`~pingrasp.model.director.DirectorModel`
  recognises an intermediate link by its having none; only MuJoCo needs one.
* **Joints**: every hand joint keeps its URDF range and gets an armature of
  :data:`ARMATURE` (the reflected inertia of a drive; without it a 4 g phalanx on
  a stiff servo would need a far smaller timestep) and is driven by a **position
  servo** (``kp`` = :data:`KP` N m/rad, critically damped: ``dampratio`` 1, its
  target clamped to the joint's range).  ``kp``: a fingertip stiffness of about
  kp / (7 cm)^2 = 1000 N/m, so 1 N bends a finger by about 1 mm; the squeeze of
  :mod:`pingrasp.sim.check` sets the forces through the targets (J^T f / kp beyond
  q_final); measured in docs/simulation.md.
* **Gravity is off** for everything (``option.gravity = 0``): the hand's own
  weight is not what the test is about, and the object feels only the test's
  disturbance force (``xfrc_applied``, :mod:`pingrasp.sim.check`).
* **The object**: a free body of mass :data:`OBJECT_MASS` (inertia from its shape,
  uniform density) at the result's pose: sphere, cylinder, box or capsule with
  the result's dimensions.
* **Contacts**: hand-object only (the hand's self-collisions are off: the
  synthesis does not model them, and neighbouring fingers may touch in a
  grasp).  Friction 0.5 (the synthesis' mu, ``QUALITY["mu"]``), ``condim`` 3
  (point contact with Coulomb friction, no torsional friction: the hard-finger
  model of the grasp analysis), **elliptic** friction cones (the exact Coulomb
  cone, not MuJoCo's pyramid, which is its inscribed 4-edge approximation),
  ``solref`` :data:`SOLREF` (a stiffer contact than MuJoCo's default 0.02 s time
  constant, so that a held object sinks ~0.1-0.4 mm into the fingers, not ~1 mm),
  MuJoCo's default ``solimp``, and ``impratio`` :data:`IMPRATIO` (friction constraints
  a hundred times stiffer than the normal ones: MuJoCo's friction is a soft constraint,
  and an object held well inside its friction cones creeps: at MuJoCo's default 1 by
  mm/s, at 10 still by about 1 mm/s on some hold grasps, which lost three of the hold
  sweep's capsules and boxes after 1-2 s of a push with every contact loaded; at 100
  the creep is ~0.05 mm/s.  The friction coefficient and the cone are unchanged: a
  contact beyond its cone still slides; docs/simulation.md measures it).
* **Integrator**: ``implicitfast``, timestep :data:`TIMESTEP` s.

Joint names in MuJoCo are the URDF's, so :class:`SimModel` maps the joint
coordinates of a Pinocchio configuration (``Hand.v_index``) onto MuJoCo ``qpos``
addresses by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import trimesh

from ..analysis.grasp import QUALITY
from ..exceptions import HandFileError, PingraspError
from ..model.hand import Hand
from ..model.objects import GraspObject, make_object

TIMESTEP = 0.001  # [s]
OBJECT_MASS = 0.1  # [kg]
FRICTION = float(QUALITY["mu"])  # [-], sliding; the synthesis' Coulomb coefficient
CONDIM = 3
SOLREF = (0.005, 1.0)  # [s], [-]: contact time constant and damping ratio
IMPRATIO = 100.0  # [-] friction-to-normal constraint impedance (elliptic cones): no creep
KP = 5.0  # [N m/rad] position servo stiffness of every hand joint
DAMPRATIO = 1.0  # critically damped servos
ARMATURE = 1e-4  # [kg m^2] on every hand joint
HELPER_MASS = 1e-4  # [kg] on massless links
HELPER_INERTIA = 1e-9  # [kg m^2] on massless links (each principal moment)
OBJECT_BODY = "object"
# collision bits: hand geoms (1) collide with the object (2) only
HAND_BITS = (1, 2)  # (contype, conaffinity)
OBJECT_BITS = (2, 1)


class SimulationError(PingraspError):
    """A result that cannot be simulated (no contacts, an unknown object, no URDF, ...)."""


@dataclass
class SimModel:
    """A compiled grasp scene: ``model``, its ``hand`` (Pinocchio) and the name maps.

    ``qpos_address[k]`` is the MuJoCo ``qpos`` index of the hand's joint coordinate k
    (``Hand.v_index`` order); ``actuator[k]`` the servo driving it.
    """

    model: mujoco.MjModel
    hand: Hand
    obj: GraspObject
    wrist_pos: np.ndarray
    wrist_quat: np.ndarray  # MuJoCo's w, x, y, z
    qpos_address: np.ndarray
    actuator: np.ndarray
    object_qpos: int  # the object's free joint: pos (3) and quat w, x, y, z (4) from here
    object_dof: int
    object_body: int
    hand_bodies: dict[int, str]  # MuJoCo body id -> link name

    @property
    def joint_names(self) -> list[str]:
        return list(self.hand.joint_names)

    @property
    def object_pose(self) -> np.ndarray:
        """The object's synthesis pose: position (3) and quaternion w, x, y, z (4)."""
        return np.concatenate([self.obj.position, quat_from_matrix(self.obj.rotation)])

    def hand_qpos(self, joints: np.ndarray) -> np.ndarray:
        """MuJoCo qpos of the hand's joint coordinates ``joints`` (object part at its pose)."""
        q = np.zeros(self.model.nq)
        q[self.qpos_address] = joints
        q[self.object_qpos : self.object_qpos + 7] = self.object_pose
        return q

    def joint_coordinates(self, qpos: np.ndarray) -> np.ndarray:
        """The hand's joint coordinates (Pinocchio's order) read from a MuJoCo qpos."""
        return np.asarray(qpos)[self.qpos_address].copy()


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def wxyz(xyzw: np.ndarray) -> np.ndarray:
    """Pinocchio's quaternion (x, y, z, w) as MuJoCo's (w, x, y, z), normalised."""
    x, y, z, w = (float(a) for a in xyzw)
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def check_result(result) -> tuple[Path, GraspObject]:
    """The result's URDF and object, or a :class:`SimulationError` naming what is wrong."""
    if not result.contact_links:
        raise SimulationError("the result has no contacts: nothing holds the object")
    urdf = Path(result.urdf)
    if not urdf.is_file():
        raise HandFileError(urdf, "the result's URDF file not found")
    if not isinstance(result.object, dict):
        raise SimulationError(f"the result's object is not a table: {result.object!r}")
    obj = make_object(result.object)  # ScenarioError for an unknown type
    k = len(result.contact_links)
    for name in ("contact_points", "contact_normals"):
        a = getattr(result, name)
        if a is None or np.asarray(a).shape != (k, 3):
            shape = None if a is None else np.asarray(a).shape
            raise SimulationError(f"the result's {name} is not {k} x 3 (it is {shape})")
    q = np.asarray(result.q_final, dtype=float)
    if q.ndim != 1 or q.size < 7 or not np.all(np.isfinite(q)):
        raise SimulationError(f"the result's q_final is not a configuration (shape {q.shape})")
    return urdf, obj


def object_geom(body, obj: GraspObject, spec=None):
    """The object's shape as a geom of ``body`` (MuJoCo sizes are half-lengths)."""
    kinds = {
        "sphere": (mujoco.mjtGeom.mjGEOM_SPHERE, lambda o: [o.radius, 0, 0]),
        "cylinder": (mujoco.mjtGeom.mjGEOM_CYLINDER, lambda o: [o.radius, o.length / 2, 0]),
        "box": (mujoco.mjtGeom.mjGEOM_BOX, lambda o: [o.size_x / 2, o.size_y / 2, o.size_z / 2]),
        "capsule": (mujoco.mjtGeom.mjGEOM_CAPSULE, lambda o: [o.radius, o.length / 2, 0]),
        "ellipsoid": (mujoco.mjtGeom.mjGEOM_ELLIPSOID, lambda o: list(o.semi_axes)),
    }
    if obj.kind in ("mesh", "superquadric"):
        return _mesh_geom(spec, body, obj)
    if obj.kind not in kinds:
        raise SimulationError(
            f"object type {obj.kind!r} cannot be simulated; supported: {sorted(kinds)}"
        )
    kind, size = kinds[obj.kind]
    return body.add_geom(
        name=OBJECT_BODY, type=kind, size=size(obj), mass=OBJECT_MASS, rgba=[0.3, 0.5, 0.9, 1]
    )


def _mesh_geom(spec, body, obj):
    """A mesh object (or a superquadric's sampled surface) as a MuJoCo mesh geom: MuJoCo
    collides with its convex hull (no convex decomposition is made: a finger cannot enter
    the hull's concave parts here, as in the NLP's separating planes)."""
    if spec is None:
        raise SimulationError(f"a {obj.kind} object needs the MjSpec to add its mesh to")
    if obj.kind == "superquadric":  # its sampled surface (MuJoCo takes the hull anyway)
        mesh = trimesh.convex.convex_hull(obj.surface_points((48, 96)))
    else:
        mesh = obj.surface.mesh
    name = f"{OBJECT_BODY}_mesh"
    spec.add_mesh(name=name, uservert=np.asarray(mesh.vertices).ravel().tolist(),
        userface=np.asarray(mesh.faces).ravel().tolist())  # fmt: skip
    return body.add_geom(name=OBJECT_BODY, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name,
                         mass=OBJECT_MASS, rgba=[0.3, 0.5, 0.9, 1])  # fmt: skip


def build_spec(result, hand: Hand, urdf: Path, obj: GraspObject, kp: float = KP):
    """The scene as an (uncompiled) :class:`mujoco.MjSpec` (see the module docstring)."""
    try:
        spec = mujoco.MjSpec.from_file(str(urdf))
    except Exception as exc:  # mujoco raises ValueError / RuntimeError with its message
        raise HandFileError(urdf, f"MuJoCo cannot load it: {exc}") from None
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = True
    spec.option.timestep = TIMESTEP
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = IMPRATIO
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    roots = [b for b in spec.worldbody.bodies]
    if len(roots) != 1:
        raise HandFileError(urdf, f"expected one root link, MuJoCo found {len(roots)}")
    base = roots[0]
    q = np.asarray(result.q_final, dtype=float)
    base.pos = q[:3]
    base.quat = wxyz(q[3:7])
    for body in spec.bodies:
        if body.name != "world" and body.mass <= 0 and not body.explicitinertial:
            body.mass = HELPER_MASS
            body.inertia = [HELPER_INERTIA] * 3
            body.explicitinertial = True
    for g in spec.geoms:
        g.contype, g.conaffinity = HAND_BITS
        g.friction = [FRICTION, 0.0, 0.0]
        g.condim = CONDIM
        g.solref = list(SOLREF)
    for name in hand.joint_names:
        joint = spec.joint(name)
        if joint is None:  # pragma: no cover - MuJoCo reads every URDF joint
            raise SimulationError(f"{urdf}: MuJoCo has no joint {name!r}")
        joint.armature = ARMATURE
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp, dampratio=DAMPRATIO)
        act.ctrlrange = list(joint.range)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    body = spec.worldbody.add_body(
        name=OBJECT_BODY, pos=obj.position, quat=quat_from_matrix(obj.rotation)
    )
    body.add_freejoint(name=OBJECT_BODY)
    g = object_geom(body, obj, spec)
    g.contype, g.conaffinity = OBJECT_BITS
    g.friction = [FRICTION, 0.0, 0.0]
    g.condim = CONDIM
    g.solref = list(SOLREF)
    return spec


def build_model(result, *, kp: float = KP) -> SimModel:
    """The MuJoCo scene of a grasp result (see the module docstring)."""
    urdf, obj = check_result(result)
    hand = Hand(urdf)
    q = np.asarray(result.q_final, dtype=float)
    if q.size != hand.model.nq:
        raise SimulationError(
            f"the result's q_final has {q.size} entries; the hand {urdf} has nq = {hand.model.nq}"
        )
    spec = build_spec(result, hand, urdf, obj, kp)
    try:
        model = spec.compile()
    except Exception as exc:
        raise SimulationError(f"{urdf}: MuJoCo cannot compile the scene: {exc}") from None
    n = hand.n_joints
    qadr, act = np.zeros(n, dtype=int), np.zeros(n, dtype=int)
    for name in hand.joint_names:
        k = hand.v_index(name)
        qadr[k] = model.jnt_qposadr[model.joint(name).id]
        act[k] = model.actuator(name).id
    obj_joint = model.joint(OBJECT_BODY)
    obj_body = model.body(OBJECT_BODY).id
    bodies = {b: model.body(b).name for b in range(1, model.nbody) if b != obj_body}
    return SimModel(
        model=model,
        hand=hand,
        obj=obj,
        wrist_pos=q[:3].copy(),
        wrist_quat=wxyz(q[3:7]),
        qpos_address=qadr,
        actuator=act,
        object_qpos=int(model.jnt_qposadr[obj_joint.id]),
        object_dof=int(model.jnt_dofadr[obj_joint.id]),
        object_body=obj_body,
        hand_bodies=bodies,
    )
