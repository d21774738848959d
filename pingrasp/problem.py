"""GraspProblem: the reaching-phase NLP of the paper, built once, solved many times.

Unknowns (multiple shooting over N time nodes, n = 1 ... N):

* u_n = [w_n; a_n]: the wrist increment w_n (twist: translation [m], rotation
  [rad], in the wrist frame) and the joint part a_n: either the full joint
  increments (full model, paper Eq. (1)) or the synergy amplitudes z_n with
  joint increments S z_n (synergy model, Eqs. (2)-(3));
* q_n, the configuration at node n (Pinocchio's layout), tied to the previous
  node by q_n = F_d(u_n, q_{n-1}) = q_{n-1} (+) [w_n; S a_n] (Lie-group
  integration: SE(3) for the wrist, addition for the joints);
* xi_i, two surface coordinates of each contact point rho_i on its contact
  link (see :mod:`pingrasp.contacts`).

Objective J = J1 (Eq. 4) or J1 + J2 (Eq. 5) at the final node q_N.
Constraints: joint limits at every node (bounds on q_n), per-node increment
bounds (so the motion is a reach, not a jump), and for the full model the finger
coordination of the hand's spec at every node.

Parameters (change without rebuilding): the object's pose and dimensions and
the initial configuration q_0.  The structure (hand, object type, contacts,
n_z, N, objective) fixes the NLP.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin

from .collision import MODES, SeparationConstraints
from .contacts import facing_angle, surface_bounds, surface_point
from .exceptions import ScenarioError
from .hand import Hand
from .kinematics import SymbolicKinematics
from .objectives import check_objective, contact_closure, tangential_contact
from .objects import GraspObject
from .result import GraspResult

# what "converged" means in the tables and tests (paper Tables 1-2 reach ~1e-12)
J1_TOL = 1e-12  # m^2
J2_TOL = 1e-10
CONSTRAINT_TOL = 1e-8  # largest violation of any constraint (chain [rad, m], coordination, planes)
# contact points stay outside this fraction of the object's core radius (see _build)
CORE_FRACTION = 0.5


@dataclass
class ReachBounds:
    """Bounds of the per-node increments, as totals over the N nodes (per node: total / N).

    translation [m] and rotation [rad] per wrist component, ``synergy`` per
    synergy amplitude, ``joint`` [rad] per joint increment of the full model.
    """

    translation: float = 0.4
    rotation: float = 3.0
    synergy: float = 4.0
    joint: float = math.pi


@dataclass
class SolverOptions:
    """IPOPT settings: one configuration for every solve of a sweep."""

    tol: float = 1e-14
    acceptable_tol: float = 1e-10
    max_iter: int = 1000
    print_level: int = 0
    linear_solver: str = "mumps"
    extra: dict = field(default_factory=dict)

    def ipopt(self) -> dict:
        opts = {
            "tol": self.tol,
            "acceptable_tol": self.acceptable_tol,
            "max_iter": self.max_iter,
            "print_level": self.print_level,
            "linear_solver": self.linear_solver,
            "sb": "yes",
        }
        opts.update(self.extra)
        return opts


class GraspProblem:
    """The NLP for one structure; :meth:`solve` takes an object and an initial posture."""

    def __init__(
        self,
        hand: Hand,
        object_type: type[GraspObject],
        contacts: list[str],
        *,
        synergies=None,
        n_z: int | None = None,
        nodes: int = 10,
        objective: str = "j1+j2",
        bounds: ReachBounds | None = None,
        options: SolverOptions | None = None,
        non_penetration: str = "off",
    ):
        t0 = time.perf_counter()
        self.hand = hand
        self.object_type = object_type
        self.objective = check_objective(objective)
        if not isinstance(nodes, (int, np.integer)) or nodes < 1:
            raise ScenarioError(f"nodes (N) must be a whole number >= 1, got {nodes!r}")
        self.nodes = int(nodes)
        if not contacts:
            raise ScenarioError("at least one contact link is needed")
        self.contact_links = hand.contact_links(list(contacts))
        self.contact_names = list(contacts)
        self.surfaces = [hand.surface(c) for c in contacts]
        self.bounds = bounds or ReachBounds()
        self.options = options or SolverOptions()
        self.synergies = synergies
        if synergies is None:
            if n_z is not None:
                raise ScenarioError("n_z was given but no synergy matrix: give one, or drop n_z")
            self.model_kind = "full"
            self.S = None
            self.n_a = hand.n_joints
        else:
            k = synergies.S.shape[1]
            if n_z is None or not (1 <= int(n_z) <= k):
                raise ScenarioError(f"n_z must be in 1 ... {k} (the matrix's columns), got {n_z!r}")
            self.model_kind = "synergy"
            self.S = np.asarray(synergies.select(int(n_z)), dtype=float)
            self.n_a = int(n_z)
        self.n_z = None if self.S is None else self.n_a
        if non_penetration not in MODES:
            raise ScenarioError(
                f"non_penetration must be one of {list(MODES)}, got {non_penetration!r}"
            )
        self.non_penetration = non_penetration
        # With J1 + J2 the contact digits need no planes of their own: at J1 = J2 = 0 a
        # digit and the object touch with opposite normals, and two convex bodies that
        # do are separated by their common tangent plane.  Their planes would be active
        # at the solution with zero multipliers (no strict complementarity), which
        # stalls the interior-point method; with J1 alone they are needed.
        exclude = tuple(self.contact_links) if self.objective == "j1+j2" else ()
        self.separation = (
            None
            if non_penetration == "off"
            else SeparationConstraints(hand, object_type, exclude=exclude)
        )
        self.kin = SymbolicKinematics(hand.model)
        self._qidx = self._joint_q_indices()
        self._build()
        # with non-interpenetration, the first stage is the same NLP without it (see solve)
        self._free = None
        if self.separation is not None:
            self._free = GraspProblem(
                hand, object_type, contacts, synergies=synergies, n_z=n_z, nodes=nodes,
                objective=objective, bounds=bounds, options=options,
            )  # fmt: skip
        self.build_time = time.perf_counter() - t0

    # -- structure --------------------------------------------------------------------------
    def _joint_q_indices(self) -> np.ndarray:
        """q index of each joint coordinate (-1 for joints whose q is not the coordinate)."""
        out = -np.ones(self.hand.n_joints, dtype=int)
        m = self.hand.model
        for name in self.hand.joint_names:
            j = m.joints[m.getJointId(name)]
            if j.nq == j.nv:
                out[j.idx_v - 6 : j.idx_v - 6 + j.nv] = range(j.idx_q, j.idx_q + j.nq)
        return out

    @property
    def n_variables(self) -> int:
        return self._nx

    @property
    def n_constraints(self) -> int:
        return self._ng

    def _build(self) -> None:
        m = self.hand.model
        nq, N, na = m.nq, self.nodes, self.n_a
        n_obj = self.object_type.n_params()
        P = ca.SX.sym("p", n_obj + nq)
        P_obj, q0 = P[:n_obj], P[n_obj:]
        xs, lbx, ubx = [], [], []
        gs, lbg, ubg = [], [], []
        B = self.bounds
        w_step = np.r_[np.full(3, B.translation / N), np.full(3, B.rotation / N)]
        a_step = np.full(na, (B.synergy if self.S is not None else B.joint) / N)
        q_lo, q_hi = np.full(nq, -np.inf), np.full(nq, np.inf)
        jq = self._qidx
        valid = jq >= 0
        q_lo[jq[valid]] = self.hand.lower[valid]
        q_hi[jq[valid]] = self.hand.upper[valid]
        self._q_lo, self._q_hi = q_lo, q_hi
        S = None if self.S is None else ca.DM(self.S)
        q_prev = q0
        q_nodes = []
        self._layout = []  # (offset of w_n, offset of a_n, offset of q_n)
        off = 0
        for _ in range(N):
            w = ca.SX.sym("w", 6)
            a = ca.SX.sym("a", na)
            q = ca.SX.sym("q", nq)
            self._layout.append((off, off + 6, off + 6 + na))
            off += 6 + na + nq
            xs += [w, a, q]
            lbx += [-w_step, -a_step, q_lo]
            ubx += [w_step, a_step, q_hi]
            dq_joints = a if S is None else S @ a
            v = ca.vertcat(w, dq_joints)
            gs.append(q - self.kin.integrate(q_prev, v))
            lbg.append(np.zeros(nq))
            ubg.append(np.zeros(nq))
            if S is None:
                self._coordination(q, gs, lbg, ubg)
            q_nodes.append(q)
            q_prev = q
        xi = ca.SX.sym("xi", 2 * len(self.surfaces))
        self._xi_offset = off
        xs.append(xi)
        for s in self.surfaces:
            lo, hi = surface_bounds(s)
            lbx.append(lo)
            ubx.append(hi)
        # contact points and normals at the final node
        oMi = self.kin.placements(q_prev)
        points, normals = [], []
        for k, s in enumerate(self.surfaces):
            R, p = self.kin.frame_placement(q_prev, s.frame_id, oMi)
            rho, n = surface_point(s, xi[2 * k : 2 * k + 2])
            points.append(p + R @ rho)
            normals.append(R @ n)
        # Eq. (5) is undefined where d_i = 0 (rho_i at the centre / on the axis), and an
        # iterate that pushes a digit through the centre flips the sign of its J2 term;
        # keep rho_i outside an inner core of the object (inactive wherever J1 = 0)
        core = CORE_FRACTION * self.object_type.core_radius(P_obj)
        for x in points:
            d = self.object_type.centre_direction(x, P_obj)
            for expr in [ca.dot(d, d) - core**2, *self.object_type.contact_region(x, P_obj)]:
                gs.append(expr)
                lbg.append(np.zeros(1))
                ubg.append(np.full(1, np.inf))
        # non-interpenetration: separating planes at the final node or at every node
        self._sep_offset = off + xi.numel()
        self._sep_nodes = []
        if self.separation is not None:
            nodes = q_nodes if self.non_penetration == "all" else q_nodes[-1:]
            for k, qn in enumerate(nodes):
                oMn = oMi if qn is q_prev else self.kin.placements(qn)
                v = self.separation.build(oMn, P_obj, gs, lbg, ubg)
                xs.append(v)
                lbx.append(np.r_[np.full(v.numel(), -np.inf)])
                ubx.append(np.r_[np.full(v.numel(), np.inf)])
                self._sep_nodes.append(N - len(nodes) + k + 1)
        J1 = contact_closure(self.object_type, points, P_obj)
        J2 = tangential_contact(self.object_type, points, normals, P_obj)
        J = J1 if self.objective == "j1" else J1 + J2
        x = ca.vertcat(*xs)
        g = ca.vertcat(*gs)
        self._nx, self._ng = int(x.numel()), int(g.numel())
        self._lbx, self._ubx = np.concatenate(lbx), np.concatenate(ubx)
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)
        nlp = {"x": x, "p": P, "f": J, "g": g}
        opts = {"ipopt": self.options.ipopt(), "print_time": False}
        self.solver = ca.nlpsol("grasp", "ipopt", nlp, opts)
        self._evaluate = ca.Function(
            "evaluate", [x, P], [J1, J2, ca.horzcat(*points), ca.horzcat(*normals)]
        )

    def _coordination(self, q, gs, lbg, ubg) -> None:
        """Finger coordination of the full model (spec [coordination]) at one node."""
        spec, h, jq = self.hand.spec, self.hand, self._qidx
        for r in spec.ratios:
            a, b = jq[h.v_index(r.joint)], jq[h.v_index(r.reference)]
            gs.append(q[a] - r.ratio * q[b])
            lbg.append(np.zeros(1))
            ubg.append(np.zeros(1))
        for band in spec.bands:
            a, b = jq[h.v_index(band.a)], jq[h.v_index(band.b)]
            gs.append(q[a] - q[b])
            lbg.append(np.array([-band.max_difference]))
            ubg.append(np.array([band.max_difference]))

    # -- solving ----------------------------------------------------------------------------
    def initial_guess(self, obj: GraspObject, q0: np.ndarray) -> np.ndarray:
        """Cold start: no motion (u = 0, q_n = q_0), contacts facing the object."""
        x0 = np.zeros(self._nx)
        for _, _, oq in self._layout:
            x0[oq : oq + len(q0)] = q0
        m = self.hand.model
        d = m.createData()
        pin.forwardKinematics(m, d, q0)
        pin.updateFramePlacements(m, d)
        for k, s in enumerate(self.surfaces):
            oMf = d.oMf[s.frame_id]
            to_obj = oMf.rotation.T @ (obj.position - oMf.translation)
            x0[self._xi_offset + 2 * k] = facing_angle(s, to_obj)
        if self.separation is not None:
            guess = self.separation.initial_guess(q0, obj)
            for k in range(len(self._sep_nodes)):
                o = self._sep_offset + k * len(guess)
                x0[o : o + len(guess)] = guess
        return x0

    def check_q0(self, q0: np.ndarray) -> np.ndarray:
        q0 = np.asarray(q0, dtype=float).ravel()
        nq = self.hand.model.nq
        if q0.shape != (nq,):
            raise ScenarioError(f"initial configuration must have {nq} entries, got {q0.shape}")
        if not np.all(np.isfinite(q0)):
            raise ScenarioError("initial configuration has NaN or inf entries")
        lo, hi = self._q_lo, self._q_hi
        bad = np.where((q0 < lo - 1e-12) | (q0 > hi + 1e-12))[0]
        if len(bad):
            names = self._q_names()
            k = bad[0]
            raise ScenarioError(
                f"initial posture violates the limits of joint {names[k]!r}: "
                f"{q0[k]:.4f} not in [{lo[k]:.4f}, {hi[k]:.4f}] rad"
            )
        return q0

    def _q_names(self) -> list[str]:
        names = [""] * self.hand.model.nq
        for k, name in enumerate(self.hand.joint_names):
            if self._qidx[k] >= 0:
                names[self._qidx[k]] = name
        return names

    def solve(self, obj: GraspObject, q0: np.ndarray, x0: np.ndarray | None = None) -> GraspResult:
        """Solve for one object and initial configuration; ``x0`` warm-starts the unknowns."""
        if not isinstance(obj, self.object_type):
            raise ScenarioError(
                f"this problem was built for a {self.object_type.kind}, got a {obj.kind}"
            )
        q0 = self.check_q0(q0)
        p = np.concatenate([obj.params(), q0])
        stages = []
        if x0 is None:
            x0 = self.initial_guess(obj, q0)
            if self._free is not None:
                # Two stages, the same rule for every solve: the grasp without
                # non-interpenetration (which converges reliably from a cold start),
                # then with it, from that grasp and planes placed at its posture.  A
                # cold start with the planes wanders (the planes of a reaching hand
                # are far from those of the grasp) and fails on half the paper's rows.
                first = self._free.solve(obj, q0)
                x0[: len(first.x)] = first.x
                for k, node in enumerate(self._sep_nodes):
                    guess = self.separation.initial_guess(first.trajectory[node], obj)
                    o = self._sep_offset + k * len(guess)
                    x0[o : o + len(guess)] = guess
                stages.append(first.summary())
        t0 = time.perf_counter()
        sol = self.solver(x0=x0, p=p, lbx=self._lbx, ubx=self._ubx, lbg=self._lbg, ubg=self._ubg)
        wall = time.perf_counter() - t0 + sum(st["solve_time_s"] for st in stages)
        stats = self.solver.stats()
        x = np.array(sol["x"]).ravel()
        J1, J2, pts, nrm = (np.array(v) for v in self._evaluate(x, p))
        J1, J2 = float(J1.item()), float(J2.item())
        traj = np.vstack([q0] + [x[oq : oq + len(q0)] for _, _, oq in self._layout])
        amps = np.vstack([x[oa : oa + self.n_a] for _, oa, _ in self._layout])
        wrist = np.vstack([x[ow : ow + 6] for ow, _, _ in self._layout])
        g = np.array(sol["g"]).ravel()
        viol = np.maximum(self._lbg - g, 0) + np.maximum(g - self._ubg, 0)
        xi = x[self._xi_offset : self._xi_offset + 2 * len(self.surfaces)].reshape(-1, 2)
        J = J1 if self.objective == "j1" else J1 + J2
        violation = float(viol.max()) if len(viol) else 0.0
        converged = (
            J1 <= J1_TOL
            and (self.objective == "j1" or abs(J2) <= J2_TOL)
            and violation <= CONSTRAINT_TOL
        )
        status = stats.get("return_status", "unknown")
        return GraspResult(
            hand=self.hand.name,
            urdf=str(self.hand.urdf_path),
            object=obj.to_dict(),
            contacts=self.contact_names,
            contact_links=self.contact_links,
            model=self.model_kind,
            n_z=self.n_z,
            nodes=self.nodes,
            objective=self.objective,
            status=status,
            solver_success=bool(stats.get("success", False)),
            converged=bool(converged),
            iterations=int(stats.get("iter_count", -1)) + sum(st["iterations"] for st in stages),
            solve_time=wall,
            build_time=self.build_time,
            J=J,
            J1=J1,
            J2=J2,
            constraint_violation=violation,
            q_final=traj[-1],
            trajectory=traj,
            wrist_increments=wrist,
            joint_increments=amps if self.S is None else amps @ self.S.T,
            synergy_amplitudes=None if self.S is None else amps,
            contact_coordinates=xi,
            contact_points=pts.T,
            contact_normals=nrm.T,
            x=x,
            info={
                "bounds": asdict(self.bounds),
                "solver": self.options.ipopt(),
                "non_penetration": self.non_penetration,
                "stages": stages,
            },
        )
