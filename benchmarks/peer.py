"""The peer a user would otherwise write: SciPy SLSQP on Pinocchio's numeric kinematics.

The problem is pingrasp's synergy problem (paper Eqs. (3)-(5)) in single-shooting
form, so that SLSQP sees the same unknowns as pingrasp minus the node postures
q_n, which here are computed rather than optimised:

* unknowns x = [w_1 ... w_N, z_1 ... z_N, xi]: wrist twists w_n (6 per node:
  translation [m], rotation [rad]), synergy amplitudes z_n (n_z per node) and the
  two surface coordinates xi_i of each contact point;
* q_n = q_{n-1} (+) [w_n; S z_n] by ``pin.integrate`` (Eq. (3)), the contact
  placements at q_N by ``pin.forwardKinematics`` + ``pin.updateFramePlacements``;
* objective J1 + J2 (Eqs. (4)-(5)) at q_N, the same bounds as pingrasp's NLP (per-node
  increments, surface coordinates) and the same constraints (joint limits of every
  q_n, contact points outside the object's core) as inequalities;
* gradients and constraint Jacobians by SciPy's default two-point finite
  differences.  The last evaluations are memoised so that the objective and the
  constraints at one point share one kinematics pass (what a careful user does).

Only spheres (the tripod grasp) are written out here, in NumPy.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from pingrasp.model.objects import Sphere
from pingrasp.nlp.blocks.region import CORE_FRACTION
from pingrasp.nlp.problem import GraspProblem


def surface_point(surface, xi) -> tuple[np.ndarray, np.ndarray]:
    """(rho, n) on a contact primitive, in its link frame: ``contacts.surface_point`` in NumPy."""
    a, b = float(xi[0]), float(xi[1])
    r, h = surface.radius, surface.half_length
    c, s = np.cos(a), np.sin(a)
    if surface.kind == "cylinder":
        n = np.array([c, s, 0.0])
        x = np.array([r * c, r * s, b])
    elif surface.kind == "sphere":
        n = np.array([np.cos(b) * c, np.cos(b) * s, np.sin(b)])
        x = r * n
    elif surface.kind == "capsule":
        phi = max(abs(b) - h, 0.0) / r
        n = np.array([np.cos(phi) * c, np.cos(phi) * s, np.sign(b) * np.sin(phi)])
        x = np.array([0.0, 0.0, min(max(b, -h), h)]) + r * n
    else:  # pragma: no cover
        raise ValueError(f"unsupported contact surface {surface.kind!r}")
    T = surface.placement
    return T[:3, 3] + T[:3, :3] @ x, T[:3, :3] @ n


@dataclass
class PeerResult:
    """What SLSQP reached: objectives, worst constraint violation, its work and its time [s]."""

    J: float
    J1: float
    J2: float
    violation: float
    success: bool
    message: str
    iterations: int
    evaluations: int
    time: float


class SlsqpPeer:
    """The synergy problem of a :class:`GraspProblem` (sphere, synergy model) for SLSQP."""

    def __init__(self, prob: GraspProblem, obj: Sphere, q0: np.ndarray, n_z: int):
        if prob.S is None or not isinstance(obj, Sphere):
            raise ValueError("the SLSQP peer is written for the synergy model on a sphere")
        self.model = prob.hand.model
        self.data = self.model.createData()
        self.N, self.n_z = prob.nodes, int(n_z)
        self.S = np.asarray(prob.S[:, : self.n_z], dtype=float)
        self.q0 = np.asarray(q0, dtype=float)
        self.surfaces = prob.surfaces
        self.centre, self.radius = obj.position.copy(), float(obj.radius)
        self.core = CORE_FRACTION * self.radius
        # the NLP's own bounds: per-node increments, joint limits, surface coordinates
        B, N = prob.bounds, self.N
        w_step = np.r_[np.full(3, B.translation / N), np.full(3, B.rotation / N)]
        a_step = B.synergy / N
        xi = prob.contact_slice
        x0 = prob.initial_guess(obj, self.q0)
        lbx, ubx = prob.variable_bounds
        self.x0 = np.r_[np.zeros(N * (6 + self.n_z)), x0[xi]]
        lo = np.r_[np.tile(-w_step, N), np.full(N * self.n_z, -a_step), lbx[xi]]
        hi = np.r_[np.tile(w_step, N), np.full(N * self.n_z, a_step), ubx[xi]]
        self.bounds = list(zip(lo, hi, strict=True))
        q_lo, q_hi = prob.configuration_bounds
        finite = np.isfinite(q_lo) & np.isfinite(q_hi)
        self.q_idx = np.where(finite)[0]
        self.q_lo, self.q_hi = q_lo[self.q_idx], q_hi[self.q_idx]
        self._memo: OrderedDict[bytes, tuple] = OrderedDict()
        self.evaluations = 0

    # -- the model --------------------------------------------------------------------------
    def _unpack(self, x):
        N, k = self.N, self.n_z
        W = x[: 6 * N].reshape(N, 6)
        Z = x[6 * N : 6 * N + k * N].reshape(N, k)
        return W, Z, x[(6 + k) * N :]

    def _evaluate(self, x) -> tuple:
        """(J1, J2, constraints >= 0) at x; one integration chain and one FK per point."""
        key = x.tobytes()
        if key in self._memo:
            return self._memo[key]
        self.evaluations += 1
        W, Z, xi = self._unpack(x)
        q, limits = self.q0, []
        for n in range(self.N):
            q = pin.integrate(self.model, q, np.r_[W[n], self.S @ Z[n]])
            qj = q[self.q_idx]
            limits += [qj - self.q_lo, self.q_hi - qj]
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J1 = J2 = 0.0
        core = []
        for k, s in enumerate(self.surfaces):
            oMf = self.data.oMf[s.frame_id]
            rho, nrm = surface_point(s, xi[2 * k : 2 * k + 2])
            p = oMf.translation + oMf.rotation @ rho
            n = oMf.rotation @ nrm
            d = p - self.centre
            dn = np.linalg.norm(d)
            g = (self.radius / dn - 1.0) * d  # Eq. (4): to the closest surface point
            J1 += g @ g
            J2 += 1.0 + d @ n / (dn * np.linalg.norm(n))  # Eq. (5)
            core.append(d @ d - self.core**2)
        out = (J1, J2, np.concatenate([*limits, core]))
        self._memo[key] = out
        if len(self._memo) > 512:
            self._memo.popitem(last=False)
        return out

    def objective(self, x) -> float:
        J1, J2, _ = self._evaluate(x)
        return J1 + J2

    def constraints(self, x) -> np.ndarray:
        return self._evaluate(x)[2]

    # -- solving ------------------------------------------------------------------------------
    def solve(self, *, ftol: float = 1e-6, maxiter: int = 1000) -> PeerResult:
        """SLSQP from the same start as pingrasp (no motion, contacts facing the object)."""
        self._memo.clear()
        self.evaluations = 0
        t0 = time.perf_counter()
        res = minimize(
            self.objective,
            self.x0,
            method="SLSQP",
            bounds=self.bounds,
            constraints=[{"type": "ineq", "fun": self.constraints}],
            options={"ftol": ftol, "maxiter": maxiter},
        )
        wall = time.perf_counter() - t0
        J1, J2, c = self._evaluate(res.x)
        lo, hi = np.array(self.bounds).T
        violation = max(
            float(np.max(np.maximum(-c, 0), initial=0)),
            float(np.max(np.maximum(lo - res.x, 0), initial=0)),
            float(np.max(np.maximum(res.x - hi, 0), initial=0)),
        )
        return PeerResult(
            J=J1 + J2, J1=J1, J2=J2, violation=violation, success=bool(res.success),
            message=str(res.message), iterations=int(res.nit), evaluations=self.evaluations,
            time=wall,
        )  # fmt: skip

    def pingrasp_point(self, result) -> np.ndarray:
        """pingrasp's solution as a point of this problem (for the cross-check of J)."""
        W = result.wrist_increments
        Z = result.synergy_amplitudes
        return np.r_[W.ravel(), Z.ravel(), result.contact_coordinates.ravel()]
