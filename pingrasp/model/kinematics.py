"""Symbolic forward kinematics and Lie-group integration in CasADi, from a Pinocchio model.

The PyPI ``pin`` wheel ships no ``pinocchio.casadi`` (stack-of-tasks/pinocchio#2759),
so the expressions are generated here from the model itself: parents, joint
placements, joint types and axes.  The same code works on ``casadi.SX`` and
``casadi.MX`` symbols and on numbers (``casadi.DM``), and every expression has
exact derivatives by CasADi's algorithmic differentiation.

Placements are pairs ``(R, p)``: rotation (3x3) and translation (3,) [m] of a
frame in the world, as Pinocchio's ``oMi`` / ``oMf``.

Integration is Pinocchio's: ``q' = q (+) v`` with the free-flyer integrated on
SE(3) in the local frame (``M' = M exp6(v)``), continuous joints on SO(2) and
every other joint by addition.  The trigonometric coefficients of exp are
evaluated as power series in theta^2 below a switch and in closed form above
it, with the closed-form argument clamped above the switch, so that values and
derivatives of every order are exact and finite at v = 0 (where the NLP starts).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import casadi as ca
import numpy as np
import pinocchio as pin

from ..exceptions import UnsupportedJointError

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
SUPPORTED = (
    "JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
    "JointModelRUBX", "JointModelRUBY", "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
    "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned",
    "JointModelFreeFlyer", "JointModelSpherical", "JointModelTranslation",
)  # fmt: skip


def joint_kind(jmodel) -> tuple[str, np.ndarray | None]:
    """(kind, axis): revolute, continuous, prismatic, freeflyer, spherical or translation."""
    short = jmodel.shortname()
    if short in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return "revolute", np.array(_AXES[short[-1]])
    if short == "JointModelRevoluteUnaligned":
        return "revolute", np.array(jmodel.extract().axis, dtype=float)
    if short in ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ"):
        return "continuous", np.array(_AXES[short[-1]])
    if short == "JointModelRevoluteUnboundedUnaligned":
        # the bindings expose no .axis for this joint; its motion subspace S is [0; axis]
        return "continuous", np.array(jmodel.createData().S, dtype=float).ravel()[3:6]
    if short in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        return "prismatic", np.array(_AXES[short[-1]])
    if short == "JointModelPrismaticUnaligned":
        return "prismatic", np.array(jmodel.extract().axis, dtype=float)
    if short == "JointModelFreeFlyer":
        return "freeflyer", None
    if short == "JointModelSpherical":
        return "spherical", None
    if short == "JointModelTranslation":
        return "translation", None
    raise KeyError(short)


def check_supported(model: pin.Model) -> None:
    """Raise :class:`UnsupportedJointError` naming the first joint the module cannot express."""
    for i in range(1, model.njoints):
        short = model.joints[i].shortname()
        if short not in SUPPORTED:
            kind = short.replace("JointModel", "")
            raise UnsupportedJointError(model.names[i], kind, [s[10:] for s in SUPPORTED])


# --- small SO(3) / SE(3) helpers, valid for SX, MX and DM -----------------------------------


def skew(w):
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0)
    )


def _series(t, coeffs):
    acc = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = acc * t + c
    return acc


def _coeff_fn(k0: int, scale: float = 1.0) -> Callable:
    """f(t) = sum_k (-1)^k (scale t)^k / (2k + k0)!, t = theta^2, as series or closed form."""
    series = [(-1) ** k * scale**k / math.factorial(2 * k + k0) for k in range(12)]
    return lambda t: _series(t, series)


# switch between series and closed form: theta^2 < 0.25 (|theta| < 0.5 rad); 12 terms keep
# the series error below 1e-25 there, and the closed forms lose < 1e-14 above it
_SWITCH = 0.25
_sinc_s, _cosc_s, _sinc3_s = _coeff_fn(1), _coeff_fn(2), _coeff_fn(3)
_half_sinc_s = _coeff_fn(1, 0.25)  # sin(theta/2) / (theta/2)
_half_cos_s = _coeff_fn(0, 0.25)  # cos(theta/2)


def _switch(t, series, exact):
    te = ca.fmax(t, _SWITCH)
    return ca.if_else(t < _SWITCH, series(t), exact(te, ca.sqrt(te)))


def exp_coefficients(t):
    """A = sin(th)/th, B = (1 - cos th)/th^2, C = (th - sin th)/th^3 for t = th^2."""
    a = _switch(t, _sinc_s, lambda t, th: ca.sin(th) / th)
    b = _switch(t, _cosc_s, lambda t, th: 2.0 * ca.sin(th / 2) ** 2 / t)
    c = _switch(t, _sinc3_s, lambda t, th: (th - ca.sin(th)) / (t * th))
    return a, b, c


def exp3(w):
    """Rotation matrix exp([w]x) (Rodrigues), exact and smooth at w = 0."""
    t = ca.dot(w, w)
    a, b, _ = exp_coefficients(t)
    W = skew(w)
    return ca.DM.eye(3) + a * W + b * (W @ W)


def exp6(v):
    """SE(3) exponential of a twist v = [linear; angular] (Pinocchio's ``exp6``): (R, p)."""
    u, w = v[0:3], v[3:6]
    t = ca.dot(w, w)
    a, b, c = exp_coefficients(t)
    W = skew(w)
    W2 = W @ W
    R = ca.DM.eye(3) + a * W + b * W2
    V = ca.DM.eye(3) + b * W + c * W2
    return R, V @ u


def quat_exp(w):
    """Unit quaternion (x, y, z, w) of the rotation exp([w]x)."""
    t = ca.dot(w, w)
    s = 0.5 * _switch(t, _half_sinc_s, lambda t, th: ca.sin(th / 2) / (th / 2))
    c = _switch(t, _half_cos_s, lambda t, th: ca.cos(th / 2))
    return ca.vertcat(s * w[0], s * w[1], s * w[2], c)


def quat_mul(a, b):
    """Hamilton product of quaternions stored (x, y, z, w)."""
    ax, ay, az, aw = a[0], a[1], a[2], a[3]
    bx, by, bz, bw = b[0], b[1], b[2], b[3]
    return ca.vertcat(
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def quat_to_matrix(qt):
    """Rotation matrix of a unit quaternion (x, y, z, w) (Eigen's formula)."""
    x, y, z, w = qt[0], qt[1], qt[2], qt[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        ca.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        ca.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def axis_rotation(axis: np.ndarray, c, s):
    """Rotation about a fixed unit axis by the angle with cosine c and sine s."""
    k = np.asarray(axis, dtype=float)
    K = ca.DM(np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]]))
    return ca.DM.eye(3) + s * K + (1 - c) * (K @ K)


def _se3_dm(M: pin.SE3):
    return ca.DM(M.rotation), ca.DM(M.translation)


class SymbolicKinematics:
    """Forward kinematics of a Pinocchio model as CasADi expressions.

    ``placements(q)`` gives ``oMi`` of every joint (index 0 = universe) for a
    configuration ``q`` in Pinocchio's layout; ``frame_placement(q, fid)`` gives
    ``oMf``.  ``integrate(q, v)`` is Pinocchio's ``integrate``.  ``q`` and ``v``
    may be SX, MX or DM (or numpy arrays).
    """

    def __init__(self, model: pin.Model):
        check_supported(model)
        self.model = model
        self.kinds = [None] + [joint_kind(model.joints[i]) for i in range(1, model.njoints)]
        self._jpl = [_se3_dm(model.jointPlacements[i]) for i in range(model.njoints)]
        self._fpl = [_se3_dm(f.placement) for f in model.frames]
        self._functions: dict[str, ca.Function] = {}

    # -- joint motion -------------------------------------------------------------------
    def joint_transform(self, i: int, q):
        """(R, p) of joint i's child frame in its parent frame (Pinocchio's ``jMi``)."""
        kind, axis = self.kinds[i]
        j = self.model.joints[i]
        qi = q[j.idx_q : j.idx_q + j.nq]
        zero = ca.DM.zeros(3)
        if kind == "revolute":
            return axis_rotation(axis, ca.cos(qi[0]), ca.sin(qi[0])), zero
        if kind == "continuous":
            return axis_rotation(axis, qi[0], qi[1]), zero
        if kind == "prismatic":
            return ca.DM.eye(3), ca.DM(axis) * qi[0]
        if kind == "translation":
            return ca.DM.eye(3), qi[0:3]
        if kind == "spherical":
            return quat_to_matrix(qi[0:4]), zero
        # free-flyer: position then quaternion
        return quat_to_matrix(qi[3:7]), qi[0:3]

    def placements(self, q) -> list[tuple]:
        """oMi for every joint, in model order (0 = universe)."""
        q = _as_casadi(q)
        out = [(ca.DM.eye(3), ca.DM.zeros(3))]
        for i in range(1, self.model.njoints):
            Rp, pp = out[self.model.parents[i]]
            Rj, pj = self._jpl[i]
            Rq, pq = self.joint_transform(i, q)
            R0 = Rp @ Rj
            out.append((R0 @ Rq, pp + Rp @ pj + R0 @ pq))
        return out

    def frame_placement(self, q, frame_id: int, oMi: list | None = None):
        """oMf of one frame (Pinocchio's ``updateFramePlacement``)."""
        oMi = self.placements(q) if oMi is None else oMi
        f = self.model.frames[frame_id]
        R, p = oMi[f.parentJoint]
        Rf, pf = self._fpl[frame_id]
        return R @ Rf, p + R @ pf

    def frame_placements(self, q) -> list[tuple]:
        oMi = self.placements(q)
        return [self.frame_placement(q, k, oMi) for k in range(len(self.model.frames))]

    # -- integration --------------------------------------------------------------------
    def integrate(self, q, v):
        """Pinocchio's ``integrate(model, q, v)`` as an expression."""
        q, v = _as_casadi(q), _as_casadi(v)
        parts = []
        for i in range(1, self.model.njoints):
            kind, _ = self.kinds[i]
            j = self.model.joints[i]
            qi = q[j.idx_q : j.idx_q + j.nq]
            vi = v[j.idx_v : j.idx_v + j.nv]
            if kind == "freeflyer":
                dR, dp = exp6(vi)
                R = quat_to_matrix(qi[3:7])
                parts += [qi[0:3] + R @ dp, quat_mul(qi[3:7], quat_exp(vi[3:6]))]
            elif kind == "spherical":
                parts.append(quat_mul(qi, quat_exp(vi)))
            elif kind == "continuous":
                c, s = ca.cos(vi[0]), ca.sin(vi[0])
                parts.append(ca.vertcat(qi[0] * c - qi[1] * s, qi[1] * c + qi[0] * s))
            else:
                parts.append(qi + vi)
        # Pinocchio stores joints in q in model order, so concatenation keeps the layout
        return ca.vertcat(*parts)

    # -- casadi.Functions ---------------------------------------------------------------
    def function(self, name: str) -> ca.Function:
        """Cached SX functions: 'joints' (q -> [R_i, p_i]...), 'frames', 'integrate'."""
        if name in self._functions:
            return self._functions[name]
        q = ca.SX.sym("q", self.model.nq)
        if name == "joints":
            outs = [m for Rp in self.placements(q)[1:] for m in Rp]
            names = [f"{k}_{self.model.names[i]}" for i in range(1, self.model.njoints)
                     for k in ("R", "p")]  # fmt: skip
            fn = ca.Function("fk_joints", [q], outs, ["q"], names)
        elif name == "frames":
            outs = [m for Rp in self.frame_placements(q) for m in Rp]
            fn = ca.Function("fk_frames", [q], outs)
        elif name == "integrate":
            v = ca.SX.sym("v", self.model.nv)
            fn = ca.Function("integrate", [q, v], [self.integrate(q, v)], ["q", "v"], ["q_next"])
        else:
            raise KeyError(f"unknown function {name!r}: use 'joints', 'frames' or 'integrate'")
        self._functions[name] = fn
        return fn

    def point_function(self, frame_id: int, point_in_frame) -> ca.Function:
        """q -> world position of a point fixed in a frame, and its Jacobian w.r.t. v.

        The Jacobian is d/dv p(q (+) v) at v = 0, i.e. with respect to Pinocchio's
        velocity (LOCAL free-flyer twist): it equals
        ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)[:3]`` shifted to the point.
        """
        q = ca.SX.sym("q", self.model.nq)
        v = ca.SX.sym("v", self.model.nv)
        R, p = self.frame_placement(self.integrate(q, v), frame_id)
        x = p + R @ ca.DM(np.asarray(point_in_frame, float))
        J = ca.substitute(ca.jacobian(x, v), v, ca.DM.zeros(self.model.nv))
        x0 = ca.substitute(x, v, ca.DM.zeros(self.model.nv))
        return ca.Function("point", [q], [x0, J], ["q"], ["x", "J"])

    # -- numeric convenience --------------------------------------------------------------
    def joint_placements_numeric(self, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        out = self.function("joints")(np.asarray(q, dtype=float))
        out = out if isinstance(out, (list, tuple)) else [out]
        return [
            (np.array(out[2 * k]), np.array(out[2 * k + 1]).ravel()) for k in range(len(out) // 2)
        ]


def _as_casadi(x):
    if isinstance(x, (ca.SX, ca.MX, ca.DM)):
        return x
    return ca.DM(np.asarray(x, dtype=float))
