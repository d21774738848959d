"""Director formulation of a URDF hand: an independent reference for the Pinocchio kinematics.

The model is built from the URDF as parsed by yourdfpy (never from Pinocchio),
with numpy only, following paper section 2.1 and its reference [7]
(Leyendecker, Ober-Bloebaum, Marsden & Ortiz, "Discrete mechanics and optimal
control for constrained systems"; Betsch & Leyendecker (2006), "The discrete
null space method for the energy consistent integration of constrained
mechanical systems, part II: multibody dynamics").  See :class:`DirectorModel`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from ..exceptions import HandFileError, UnsupportedJointError

#: URDF joint types the director model expresses (``floating`` and ``planar`` are not).
SUPPORTED = ("revolute", "continuous", "prismatic", "fixed")
#: Tolerance of the cardan test: axes orthogonal and intersecting to within this [-, m].
CARDAN_TOL = 1e-12
#: Below this |a1 x a2| the two axes of a massless link count as parallel: no 2-axis joint.
PARALLEL_TOL = 1e-9
#: Wrist-increment conventions of :meth:`DirectorModel.F_d` and :meth:`DirectorModel.null_space`.
WRIST_FRAMES = ("world", "local")
_INTERNAL_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


# --- small SO(3) helpers --------------------------------------------------------------------


def hat(w: np.ndarray) -> np.ndarray:
    """The skew matrix of w: ``hat(w) @ x == cross(w, x)``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def exp_so3(theta: np.ndarray) -> np.ndarray:
    """Rotation matrix exp(hat(theta)) of a rotation vector theta [rad] (Rodrigues)."""
    theta = np.asarray(theta, dtype=float)
    t2 = float(theta @ theta)
    W = hat(theta)
    if t2 < 1e-12:  # series: the next terms are below 1e-25
        a, b = 1.0 - t2 / 6.0, 0.5 - t2 / 24.0
    else:
        t = math.sqrt(t2)
        a, b = math.sin(t) / t, 2.0 * math.sin(0.5 * t) ** 2 / t2
    return np.eye(3) + a * W + b * (W @ W)


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about the unit vector ``axis``."""
    return exp_so3(float(angle) * np.asarray(axis, dtype=float))


def left_jacobian_so3(theta: np.ndarray) -> np.ndarray:
    """V(theta) of SE(3)'s exponential: exp6([v, theta]) = (exp(hat(theta)), V(theta) v)."""
    theta = np.asarray(theta, dtype=float)
    t2 = float(theta @ theta)
    W = hat(theta)
    if t2 < 1e-8:
        b, c = 0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0
    else:
        t = math.sqrt(t2)
        b, c = 2.0 * math.sin(0.5 * t) ** 2 / t2, (t - math.sin(t)) / (t2 * t)
    return np.eye(3) + b * W + c * (W @ W)


def _unit(v, path, joint: str) -> np.ndarray:
    v = np.asarray((1.0, 0.0, 0.0) if v is None else v, dtype=float)  # URDF default: x
    n = float(np.linalg.norm(v))
    if not n > 0.0:
        raise HandFileError(path, f"joint {joint!r} has a zero-length axis")
    return v / n


def _orthonormal_pair(a: np.ndarray) -> np.ndarray:
    """Two unit vectors (rows) orthogonal to the unit vector a and to each other."""
    e = np.zeros(3)
    e[int(np.argmin(np.abs(a)))] = 1.0
    b1 = e - (e @ a) * a
    b1 /= np.linalg.norm(b1)
    return np.array([b1, np.cross(a, b1)])


def _E(x: np.ndarray, origin: bool = True) -> np.ndarray:
    """3x12 matrix with ``_E(x) @ q_B == phi + R x`` (``origin=False``: ``R x``)."""
    return np.hstack([np.eye(3) if origin else np.zeros((3, 3)), np.kron(x[None, :], np.eye(3))])


def _row(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """12-row: the gradient of ``y . (R x)`` with respect to the body's q_B (y held fixed)."""
    return np.concatenate([np.zeros(3), np.kron(x, y)])


# --- the model -----------------------------------------------------------------------------


@dataclass(eq=False)
class Connection:
    """How body ``child`` (B) hangs from body ``parent`` (A): one joint of the director model.

    Vectors with suffix ``_A`` are fixed in A's frame, ``_B`` in B's, ``_I`` in the
    intermediate link's.  B's frame is the frame of the (last) URDF joint, so the
    joint point of that joint is B's origin.

    kind       "revolute" (also URDF "continuous"), "prismatic", "cardan" or "nino".
    name       URDF joint name (1 axis) or intermediate link name (2 axes).
    parent, child   body indices of A and B; ``child_link`` B's link name.
    joints     URDF joint names from A to B; ``coords`` their indices in the joint angles.
    point_A    joint point of the first joint in A [m]; ``rest_A`` its frame's rotation in A.
    axis_A     first joint axis in A (unit); ``axis_B`` last joint axis in B (unit).
    normals    revolute: two unit directions in B orthogonal to axis_B;
               prismatic: two unit directions in A orthogonal to axis_A.
    2-axis only: ``axis1_I``, ``axis2_I`` (both axes in the intermediate frame), ``cos_angle`` =
    a1 . a2, ``offset_I`` = c (joint point 2 - joint point 1, in the intermediate
    frame) and ``offset_coeffs`` = (alpha, beta', gamma) with
    c = alpha a1 + beta' a2 + gamma (a1 x a2); ``rest_I`` the rotation of joint 2's
    frame in the intermediate frame; ``basis_inv`` = [a1, a2, a1 x a2]^-1 (intermediate).
    """

    kind: str
    name: str
    parent: int
    child: int
    child_link: str
    joints: tuple[str, ...]
    coords: tuple[int, ...]
    point_A: np.ndarray
    rest_A: np.ndarray
    axis_A: np.ndarray
    axis_B: np.ndarray
    normals: np.ndarray | None = None
    intermediate: str | None = None
    axis1_I: np.ndarray | None = None
    axis2_I: np.ndarray | None = None
    cos_angle: float = 0.0
    offset_I: np.ndarray | None = None
    offset_coeffs: np.ndarray | None = None
    rest_I: np.ndarray | None = None
    basis_inv: np.ndarray | None = None

    @property
    def n_constraints(self) -> int:
        return 4 if self.kind in ("cardan", "nino") else 5


class DirectorModel:
    r"""A URDF hand in the director formulation (paper Sec. 2.1, ref. [7]).  Units: m, rad.

    **Bodies.**  Every URDF link is a rigid body except

    * a *massless intermediate link* (no ``<inertial>`` or zero mass, no visual or
      collision geometry, exactly one child joint, entered and left through
      revolute/continuous joints whose axes are not parallel): the link and its two
      joints form one 2-DoF joint between the bodies before and after it, a
      "cardan" when the two axes intersect and are orthogonal (to 1e-12), a "nino"
      otherwise (the paper's non-intersecting, non-orthogonal axes);
    * a link attached by a ``fixed`` joint: a frame of its parent body
      (:attr:`fixed_frames`), whose placement :meth:`placements` also returns.

    The root link is the wrist body, free in space (6 DoF).  Bodies are numbered
    depth-first from the root, children in the order of the URDF's joints
    (:attr:`body_names`), so a parent always precedes its children.

    **Configuration.**  Body B has :math:`q_B = [\varphi, d_1, d_2, d_3] \in R^{12}`:
    :math:`\varphi` is the origin of the body frame, i.e. of the URDF *link frame*
    (not the centre of mass, unlike the paper, so that it compares with Pinocchio's
    frame placement), and :math:`d_I` are the columns of the body's rotation
    matrix :math:`R_B = [d_1\ d_2\ d_3]` (world components).  The hand's redundant
    configuration ``q`` concatenates the bodies' :math:`q_B` (``12 n_bodies``).

    **Constraints** :math:`g(q) = 0` (:meth:`constraints`), first the internal
    ones of every body, then one block per :attr:`connections` entry, in body order:

    * internal (6 per body): :math:`d_I \cdot d_J - \delta_{IJ} = 0`, I <= J;
    * revolute A -> B, joint point :math:`s_A` and axis :math:`a_A` fixed in A,
      axis :math:`a_B` and two unit directions :math:`b_1, b_2 \perp a_B` fixed in
      B (5): :math:`\varphi_A + R_A s_A - \varphi_B = 0` (3: the joint point seen
      from A and from B, which is B's origin) and
      :math:`(R_A a_A) \cdot (R_B b_k) = 0`, k = 1, 2;
    * prismatic (5): :math:`(R_A E_i) \cdot (R_B e_j) = 0` for (i, j) = (2, 3),
      (3, 1), (1, 2) with E the rest rotation of the joint frame in A (relative
      rotation locked), and :math:`(R_A n_k) \cdot (\varphi_B - \varphi_A - R_A s_A)
      = 0` with :math:`n_k \perp a_A` (translation along the axis only);
    * 2-axis (cardan / nino) A -> (axis :math:`a_1` fixed in A through
      :math:`p_1`) -> intermediate -> (axis :math:`a_2` fixed in B through
      :math:`p_2`, B's origin) -> B (4): :math:`a_{1w} \cdot a_{2w} = \cos\beta`
      and :math:`\varphi_B - \varphi_A - R_A p_1 - c_w = 0`, where the offset of
      the joint points, fixed in the intermediate frame, is decomposed as
      :math:`c = \alpha a_1 + \beta' a_2 + \gamma (a_1 \times a_2)` so that
      :math:`c_w = \alpha a_{1w} + \beta' a_{2w} + \gamma (a_{1w} \times a_{2w})`
      with :math:`a_{1w} = R_A a_{1A}`, :math:`a_{2w} = R_B a_{2B}` uses A's and
      B's directors only (valid as a1 and a2 are not parallel);
    * a fixed joint adds neither a body nor a constraint.

    :meth:`constraint_jacobian` is :math:`G = \partial g / \partial q` (analytic).

    **Minimal coordinates**: the wrist pose :math:`(R_0, \varphi_0)` and the joint
    angles (prismatic: displacements [m]) in the order of the URDF's non-fixed
    joints (:attr:`joint_names`, :attr:`joint_index` maps names to positions).
    Minimal velocities / increments are ``[v (3), omega (3), joint rates]``
    (:attr:`n_dof` = 6 + number of joints).

    **Null space** :meth:`null_space` :math:`P(q)` (``12 n_bodies x n_dof``),
    :math:`G P = 0`, is the Jacobian of the redundant velocities with respect to
    the minimal velocities, built body by body along the tree (discrete null space
    method): :math:`\dot\varphi_B = \dot\varphi_A + \omega_A \times (\varphi_B -
    \varphi_A) [+ \dot\theta_1 a_{1w} \times c_w]`, :math:`\omega_B = \omega_A + \sum
    \dot\theta_k a_{kw}`, :math:`\dot d_I = \omega_B \times d_I`.

    **Discrete nodal reparametrisation, paper Eq. (1)**: :meth:`F_d`
    :math:`q_{n+1} = F_d(u_{n+1}, q_n)` from the increments
    ``u = [du (3), theta (3), joint increments]`` and :math:`q_n` alone (no stored
    angles).  Wrist, ``wrist_frame="world"`` (default, as in [7]):
    :math:`\varphi' = \varphi + du`, :math:`d_I' = \exp(\hat\theta) d_I` (du and
    theta in world components); ``wrist_frame="local"``: Pinocchio's free-flyer
    integration :math:`M' = M \exp_6([du, \theta])` (du, theta in the wrist frame):
    :math:`R' = R \exp(\hat\theta)`, :math:`\varphi' = \varphi + R V(\theta) du`.
    Revolute B of A: :math:`R_B' = R_A' Rot(a_A, \Delta\theta) R_A^T R_B`,
    :math:`\varphi_B' = \varphi_A' + R_A' s_A`; prismatic:
    :math:`R_B' = R_A' R_A^T R_B`, :math:`\varphi_B' = \varphi_A' + R_A'(R_A^T
    (\varphi_B - \varphi_A) + a_A \Delta x)`; 2-axis:
    :math:`R_B' = R_A' Rot(a_{1A}, \Delta\theta_1) R_A^T R_B Rot(a_{2B},
    \Delta\theta_2)`, :math:`\varphi_B' = \varphi_A' + R_A' p_1 + c_w'`.
    These rotations are evaluated in the equivalent world form
    :math:`R_B' = Q_B R_B` with :math:`Q_B = Q_A \exp(\Delta\theta\, \hat a_{w})`
    (2-axis: :math:`Q_A \exp(\Delta\theta_1 \hat a_{1w}) \exp(\Delta\theta_2 \hat
    a_{2w})`), :math:`a_w` read from :math:`q_n`, which is the director update
    :math:`d_I' = Q_B d_I` of [7] and keeps round-off from growing along a chain.

    **Attributes**: :attr:`body_names`, :attr:`joint_names`, :attr:`joint_index`,
    :attr:`connections` (:class:`Connection`, one per non-root body), :attr:`kinds`,
    :attr:`fixed_frames`, :attr:`n_bodies`, :attr:`n_joints`, :attr:`n_dof`,
    :attr:`n_q` (= 12 n_bodies), :attr:`n_constraints`.
    """

    def __init__(self, path: str | Path):
        path = Path(path)
        if not path.is_file():
            raise HandFileError(path, "URDF file not found")
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:  # yourdfpy would silently recover from it
            raise HandFileError(path, f"malformed XML: {exc}") from None
        if root.tag != "robot":
            raise HandFileError(path, f"not a URDF: root element is <{root.tag}>")
        try:
            urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
        except Exception as exc:  # lxml, KeyError, ValueError...: all mean a bad file
            raise HandFileError(path, f"yourdfpy could not parse it: {exc}") from None
        self.path = path
        self.name = str(urdf.robot.name)
        self._build(urdf.robot)

    # -- construction ------------------------------------------------------------------------
    def _build(self, robot) -> None:
        links = {link.name: link for link in robot.links}
        joints = list(robot.joints)
        for j in joints:
            if j.type not in SUPPORTED:
                raise UnsupportedJointError(j.name, str(j.type), SUPPORTED)
            if j.mimic is not None:
                raise UnsupportedJointError(j.name, f"{j.type} with <mimic>", SUPPORTED)
        parent_joint: dict[str, object] = {}
        children: dict[str, list] = {name: [] for name in links}
        for j in joints:
            for end in (j.parent, j.child):
                if end not in links:
                    raise HandFileError(self.path, f"joint {j.name!r} names unknown link {end!r}")
            if j.child in parent_joint:
                raise HandFileError(self.path, f"link {j.child!r} has two parent joints")
            parent_joint[j.child] = j
            children[j.parent].append(j)
        roots = [name for name in links if name not in parent_joint]
        if len(roots) != 1:
            raise HandFileError(self.path, f"expected one root link, found {roots}")

        #: URDF names of the minimal joint coordinates, in URDF order.
        self.joint_names: list[str] = [j.name for j in joints if j.type != "fixed"]
        self.joint_index: dict[str, int] = {n: k for k, n in enumerate(self.joint_names)}
        self.joint_types: dict[str, str] = {j.name: j.type for j in joints}
        self.body_names: list[str] = [roots[0]]
        self.connections: list[Connection] = []
        #: fixed-joint link -> (body index, rotation in the body, position in the body [m])
        self.fixed_frames: dict[str, tuple[int, np.ndarray, np.ndarray]] = {}

        def origin(j) -> np.ndarray:
            return np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)

        def is_intermediate(name: str) -> bool:
            link = links[name]
            massless = link.inertial is None or not link.inertial.mass
            kids = children[name]
            return (
                massless
                and not link.visuals
                and not link.collisions
                and len(kids) == 1
                and kids[0].type in ("revolute", "continuous")
            )

        reached = set()

        def visit(link_name: str, body: int, T_BL: np.ndarray) -> None:
            """Depth first from a link of body ``body`` (placement T_BL in it), URDF order."""
            reached.add(link_name)
            for j in children[link_name]:
                T_AJ = T_BL @ origin(j)
                if j.type == "fixed":
                    self.fixed_frames[j.child] = (body, T_AJ[:3, :3].copy(), T_AJ[:3, 3].copy())
                    visit(j.child, body, T_AJ)
                    continue
                conn, child = None, len(self.body_names)
                if j.type in ("revolute", "continuous") and is_intermediate(j.child):
                    conn = self._two_axis(body, child, T_AJ, j, children[j.child][0], origin)
                    reached.add(j.child)
                if conn is None:
                    conn = self._one_axis(body, child, T_AJ, j)
                self.body_names.append(conn.child_link)
                self.connections.append(conn)
                visit(conn.child_link, child, np.eye(4))

        visit(roots[0], 0, np.eye(4))
        if len(reached) != len(links):  # only a cycle can hide links from the single root
            lost = sorted(set(links) - reached)
            raise HandFileError(self.path, f"links not connected to root {roots[0]!r}: {lost}")
        self._body_index = {n: b for b, n in enumerate(self.body_names)}
        self.n_bodies = len(self.body_names)
        self.n_joints = len(self.joint_names)
        self.n_dof = 6 + self.n_joints
        self.n_constraints = 6 * self.n_bodies + sum(c.n_constraints for c in self.connections)

    def _one_axis(self, body: int, child: int, T_AJ: np.ndarray, j) -> Connection:
        axis = _unit(j.axis, self.path, j.name)
        rest = T_AJ[:3, :3].copy()
        axis_A = rest @ axis
        kind = "prismatic" if j.type == "prismatic" else "revolute"
        normals = _orthonormal_pair(axis_A if kind == "prismatic" else axis)
        return Connection(
            kind, j.name, body, child, j.child, (j.name,), (self.joint_index[j.name],),
            T_AJ[:3, 3].copy(), rest, axis_A, axis, normals,
        )  # fmt: skip

    def _two_axis(self, body: int, child: int, T_AJ, j1, j2, origin) -> Connection | None:
        a1 = _unit(j1.axis, self.path, j1.name)  # in the intermediate frame (= joint 1 frame)
        a2 = _unit(j2.axis, self.path, j2.name)  # in B's frame (= joint 2 frame)
        O2 = origin(j2)
        a2_I = O2[:3, :3] @ a2
        cross = np.cross(a1, a2_I)
        if np.linalg.norm(cross) < PARALLEL_TOL:
            return None  # parallel axes: the link stays a body
        basis = np.column_stack([a1, a2_I, cross])
        c_I = O2[:3, 3].copy()
        coeffs = np.linalg.solve(basis, c_I)
        cos_angle = float(a1 @ a2_I)
        distance = abs(float(c_I @ cross)) / float(np.linalg.norm(cross))
        kind = "cardan" if abs(cos_angle) <= CARDAN_TOL and distance <= CARDAN_TOL else "nino"
        rest = T_AJ[:3, :3].copy()
        return Connection(
            kind, j1.child, body, child, j2.child, (j1.name, j2.name),
            (self.joint_index[j1.name], self.joint_index[j2.name]),
            T_AJ[:3, 3].copy(), rest, rest @ a1, a2,
            intermediate=j1.child, axis1_I=a1, axis2_I=a2_I, cos_angle=cos_angle, offset_I=c_I,
            offset_coeffs=coeffs, rest_I=O2[:3, :3].copy(), basis_inv=np.linalg.inv(basis),
        )  # fmt: skip

    # -- layout ------------------------------------------------------------------------------
    @property
    def n_q(self) -> int:
        """Length of the redundant configuration: 12 n_bodies."""
        return 12 * self.n_bodies

    @property
    def kinds(self) -> dict[str, str]:
        """Connection name (URDF joint, or intermediate link of a 2-axis joint) -> kind."""
        return {c.name: c.kind for c in self.connections}

    def body_index(self, name: str) -> int:
        return self._body_index[name]

    def body_slice(self, name: str) -> slice:
        """Where body ``name``'s q_B = [phi, d1, d2, d3] sits in q."""
        b = self._body_index[name]
        return slice(12 * b, 12 * b + 12)

    def split(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(phi (n_bodies, 3) [m], R (n_bodies, 3, 3) with columns d_1, d_2, d_3)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_q,):
            raise ValueError(f"expected a configuration of {self.n_q} entries, got {q.shape}")
        Q = q.reshape(self.n_bodies, 12)
        return Q[:, :3].copy(), Q[:, 3:].reshape(self.n_bodies, 3, 3).transpose(0, 2, 1).copy()

    def assemble(self, phi: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`split`."""
        Q = np.empty((self.n_bodies, 12))
        Q[:, :3] = phi
        Q[:, 3:] = np.asarray(R).transpose(0, 2, 1).reshape(self.n_bodies, 9)
        return Q.ravel()

    def _check_u(self, u) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n_dof,):
            raise ValueError(f"expected {self.n_dof} increments, got {u.shape}")
        return u

    # -- minimal coordinates -> redundant configuration ----------------------------------------
    def from_minimal(self, wrist_R, wrist_p, joint_angles) -> np.ndarray:
        """q from the wrist pose (R [-], p [m]) and the joint angles (order :attr:`joint_names`)."""
        x = np.asarray(joint_angles, dtype=float)
        if x.shape != (self.n_joints,):
            raise ValueError(f"expected {self.n_joints} joint angles, got {x.shape}")
        phi = np.zeros((self.n_bodies, 3))
        R = np.zeros((self.n_bodies, 3, 3))
        R[0], phi[0] = np.asarray(wrist_R, dtype=float), np.asarray(wrist_p, dtype=float)
        for c in self.connections:
            RA, pA = R[c.parent], phi[c.parent]
            RJ = RA @ c.rest_A  # first joint frame at zero angle
            if c.kind == "revolute":
                R[c.child] = RJ @ rotation(c.axis_B, x[c.coords[0]])
                phi[c.child] = pA + RA @ c.point_A
            elif c.kind == "prismatic":
                R[c.child] = RJ
                phi[c.child] = pA + RA @ (c.point_A + c.axis_A * x[c.coords[0]])
            else:
                RI = RJ @ rotation(c.axis1_I, x[c.coords[0]])
                R[c.child] = RI @ c.rest_I @ rotation(c.axis_B, x[c.coords[1]])
                phi[c.child] = pA + RA @ c.point_A + RI @ c.offset_I
        return self.assemble(phi, R)

    # -- Eq. (1): the discrete nodal reparametrisation ----------------------------------------
    def F_d(self, u, q_n, wrist_frame: str = "world") -> np.ndarray:
        """Paper Eq. (1): q_{n+1} = F_d(u_{n+1}, q_n), from q_n alone (see the class docstring).

        ``u = [du (3) [m], theta (3) [rad], joint increments (order joint_names)]``;
        ``wrist_frame="world"``: du and theta in world components,
        phi' = phi + du, d_I' = exp(hat(theta)) d_I; ``"local"``: Pinocchio's
        free-flyer integration M' = M exp6([du, theta]) with du, theta in the wrist frame.
        """
        u = self._check_u(u)
        phi, R = self.split(q_n)
        du, theta, dx = u[:3], u[3:6], u[6:]
        # Q[b] = R_b' R_b^T, the world increment of rotation of body b, kept as a product
        # of exact exponentials: R_A' Rot(a_A, dth) R_A^T R_B == Q_A exp(dth hat(R_A a_A)) R_B
        # for orthonormal R_A, and this form does not amplify the round-off of q_n (the
        # literal product would, by about n^depth after n steps)
        Q = np.empty_like(R)
        phi1, R1 = np.empty_like(phi), np.empty_like(R)
        if wrist_frame == "world":
            Q[0], phi1[0] = exp_so3(theta), phi[0] + du
        elif wrist_frame == "local":  # R0 exp(theta) == exp(hat(R0 theta)) R0
            Q[0], phi1[0] = exp_so3(R[0] @ theta), phi[0] + R[0] @ (left_jacobian_so3(theta) @ du)
        else:
            raise ValueError(f"wrist_frame must be one of {WRIST_FRAMES}, got {wrist_frame!r}")
        R1[0] = Q[0] @ R[0]
        for c in self.connections:
            a, b = c.parent, c.child
            a_w = R[a] @ c.axis_A  # first axis in the world, from q_n
            if c.kind == "revolute":
                Q[b] = Q[a] @ exp_so3(dx[c.coords[0]] * a_w)
                phi1[b] = phi1[a] + R1[a] @ c.point_A
            elif c.kind == "prismatic":
                Q[b] = Q[a]
                phi1[b] = phi1[a] + Q[a] @ (phi[b] - phi[a] + a_w * dx[c.coords[0]])
            else:  # ... R_A^T R_B Rot(a2_B, dth2) == exp(dth2 hat(R_B a2_B)) R_B
                a2_w = R[b] @ c.axis_B
                Q[b] = Q[a] @ exp_so3(dx[c.coords[0]] * a_w) @ exp_so3(dx[c.coords[1]] * a2_w)
            R1[b] = Q[b] @ R[b]
            if c.kind in ("cardan", "nino"):
                phi1[b] = phi1[a] + R1[a] @ c.point_A + self._offset_w(c, R1[a], R1[b])
        return self.assemble(phi1, R1)

    @staticmethod
    def _offset_w(c: Connection, RA: np.ndarray, RB: np.ndarray) -> np.ndarray:
        """c_w = alpha a1w + beta' a2w + gamma a1w x a2w from A's and B's directors."""
        a1w, a2w = RA @ c.axis_A, RB @ c.axis_B
        k = c.offset_coeffs
        return k[0] * a1w + k[1] * a2w + k[2] * np.cross(a1w, a2w)

    # -- placements ----------------------------------------------------------------------------
    def placements(self, q) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """World (R, p) [m] of every body, fixed-joint frame and intermediate link, by link name.

        Bodies: (R_B, phi_B) as stored in q.  Fixed frames: from their body.
        Intermediate links (valid on the constraint manifold): R_I maps the
        intermediate basis [a1, a2, a1 x a2] onto the world one [a1w, a2w, a1w x a2w],
        and their origin is the first joint point.
        """
        phi, R = self.split(q)
        out = {name: (R[b], phi[b]) for b, name in enumerate(self.body_names)}
        for name, (b, Rf, pf) in self.fixed_frames.items():
            out[name] = (R[b] @ Rf, phi[b] + R[b] @ pf)
        for c in self.connections:
            if c.intermediate is not None:
                a1w, a2w = R[c.parent] @ c.axis_A, R[c.child] @ c.axis_B
                RI = np.column_stack([a1w, a2w, np.cross(a1w, a2w)]) @ c.basis_inv
                out[c.intermediate] = (RI, phi[c.parent] + R[c.parent] @ c.point_A)
        return out

    # -- constraints and their Jacobian --------------------------------------------------------
    def _connection_rows(self, c: Connection, pA, RA, pB, RB, jacobian: bool = True):
        """Residuals g (r,) of one connection, and dg/dq_A, dg/dq_B (r, 12) if ``jacobian``."""
        if c.kind == "revolute":
            aw = RA @ c.axis_A
            bw = [RB @ n for n in c.normals]
            g = np.concatenate([pA + RA @ c.point_A - pB, [aw @ bw[0], aw @ bw[1]]])
            if not jacobian:
                return g, None, None
            JA = np.vstack([_E(c.point_A), [_row(c.axis_A, w) for w in bw]])
            JB = np.vstack([-_E(np.zeros(3)), [_row(n, aw) for n in c.normals]])
        elif c.kind == "prismatic":
            locked = ((1, 2), (2, 0), (0, 1))  # (R_A E_i) . (R_B e_k): relative rotation fixed
            Ew = [RA @ c.rest_A[:, i] for i, _ in locked]
            r = pB - pA - RA @ c.point_A
            nw = [RA @ n for n in c.normals]  # no motion across the axis
            g = np.array(
                [Ew[m] @ RB[:, k] for m, (_, k) in enumerate(locked)] + [w @ r for w in nw]
            )
            if not jacobian:
                return g, None, None
            JA = np.array(
                [_row(c.rest_A[:, i], RB[:, k]) for i, k in locked]
                + [_row(n, r) - w @ _E(c.point_A) for n, w in zip(c.normals, nw, strict=True)]
            )
            JB = np.array(
                [_row(np.eye(3)[k], Ew[m]) for m, (_, k) in enumerate(locked)]
                + [w @ _E(np.zeros(3)) for w in nw]
            )
        else:  # cardan / nino
            a1w, a2w = RA @ c.axis_A, RB @ c.axis_B
            k = c.offset_coeffs
            cw = k[0] * a1w + k[1] * a2w + k[2] * np.cross(a1w, a2w)
            g = np.concatenate([[a1w @ a2w - c.cos_angle], pB - pA - RA @ c.point_A - cw])
            if not jacobian:
                return g, None, None
            # d(a1w x a2w) = -hat(a2w) da1w + hat(a1w) da2w
            EdA, EdB = _E(c.axis_A, origin=False), _E(c.axis_B, origin=False)
            JA = np.vstack(
                [_row(c.axis_A, a2w), -_E(c.point_A) - k[0] * EdA + k[2] * hat(a2w) @ EdA]
            )
            JB = np.vstack(
                [_row(c.axis_B, a1w), _E(np.zeros(3)) - k[1] * EdB - k[2] * hat(a1w) @ EdB]
            )
        return g, JA, JB

    def constraints(self, q) -> np.ndarray:
        """g(q) (n_constraints,): internal (6 per body, I <= J), then each connection."""
        phi, R = self.split(q)
        RtR = np.einsum("bki,bkj->bij", R, R)
        i, j = np.array(_INTERNAL_PAIRS).T
        internal = (RtR[:, i, j] - (i == j)).ravel()
        joints = [
            self._connection_rows(c, phi[c.parent], R[c.parent], phi[c.child], R[c.child], False)[0]
            for c in self.connections
        ]
        return np.concatenate([internal, *joints])

    def constraint_jacobian(self, q) -> np.ndarray:
        """G(q) = dg/dq (n_constraints x 12 n_bodies), analytic, rows as :meth:`constraints`."""
        phi, R = self.split(q)
        G = np.zeros((self.n_constraints, self.n_q))
        row = 0
        for b in range(self.n_bodies):
            base = 12 * b + 3
            for i, j in _INTERNAL_PAIRS:  # d(d_i . d_j) = d_j . dd_i + d_i . dd_j
                G[row, base + 3 * i : base + 3 * i + 3] += R[b][:, j]
                G[row, base + 3 * j : base + 3 * j + 3] += R[b][:, i]
                row += 1
        for c in self.connections:
            a, b = c.parent, c.child
            _, JA, JB = self._connection_rows(c, phi[a], R[a], phi[b], R[b])
            r = JA.shape[0]
            G[row : row + r, 12 * a : 12 * a + 12] = JA
            G[row : row + r, 12 * b : 12 * b + 12] = JB
            row += r
        return G

    def null_space(self, q, wrist_frame: str = "world") -> np.ndarray:
        """P(q) (12 n_bodies x n_dof) with G P = 0: dq/d(minimal velocities), along the tree.

        Columns: wrist [v, omega] in the convention of :meth:`F_d` (``"world"``:
        world components; ``"local"``: wrist-frame components), then joint rates
        in :attr:`joint_names` order.  P = dF_d/du at u = 0.
        """
        phi, R = self.split(q)
        n = self.n_dof
        Jv = np.zeros((self.n_bodies, 3, n))  # d phi_B / d(minimal velocities)
        Jw = np.zeros((self.n_bodies, 3, n))  # world angular velocity of B
        if wrist_frame == "world":
            Jv[0][:, 0:3], Jw[0][:, 3:6] = np.eye(3), np.eye(3)
        elif wrist_frame == "local":
            Jv[0][:, 0:3], Jw[0][:, 3:6] = R[0], R[0]
        else:
            raise ValueError(f"wrist_frame must be one of {WRIST_FRAMES}, got {wrist_frame!r}")
        for c in self.connections:
            a, b = c.parent, c.child
            Jw[b] = Jw[a]
            Jv[b] = Jv[a] - hat(phi[b] - phi[a]) @ Jw[a]  # rigid motion of A carries B
            k1 = 6 + c.coords[0]
            if c.kind == "revolute":
                Jw[b][:, k1] += R[a] @ c.axis_A
            elif c.kind == "prismatic":
                Jv[b][:, k1] += R[a] @ c.axis_A
            else:
                a1w, a2w = R[a] @ c.axis_A, R[b] @ c.axis_B
                Jw[b][:, k1] += a1w
                Jw[b][:, 6 + c.coords[1]] += a2w
                Jv[b][:, k1] += np.cross(a1w, self._offset_w(c, R[a], R[b]))
        P = np.zeros((self.n_q, n))
        for b in range(self.n_bodies):
            P[12 * b : 12 * b + 3] = Jv[b]
            for i in range(3):  # dd_I = omega x d_I = -hat(d_I) omega
                P[12 * b + 3 + 3 * i : 12 * b + 6 + 3 * i] = -hat(R[b][:, i]) @ Jw[b]
        return P

    def __repr__(self) -> str:
        counts = {}
        for c in self.connections:
            counts[c.kind] = counts.get(c.kind, 0) + 1
        return (
            f"DirectorModel({self.name!r}, n_bodies={self.n_bodies}, n_dof={self.n_dof}, "
            f"n_constraints={self.n_constraints}, joints={counts})"
        )
