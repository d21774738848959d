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

Objective J = J1 (Eq. 4) or J1 + J2 (Eq. 5) at the final node q_N, minimised as
w1 J1 + w2 J2 with the weights parameters: (1, 0) for J1 alone and
(1 / l^2, 1) for J1 + J2, l = ``SolverOptions.closure_length``.  The paper does
not say in which unit it measures J1 [length^2], and the sum J1 + J2 depends
on it: l is that unit.  Both terms are 0 at a grasp, so l does not change which
postures are grasps, only the path IPOPT takes to one; results report J1 in m^2.
Constraints: joint limits at every node (bounds on q_n), per-node increment
bounds (so the motion is a reach, not a jump), for the full model the finger
coordination of the hand's spec at every node, and optionally separating planes
between the hand and the object (:mod:`pingrasp.collision`).

One NLP per structure (hand, object type, contacts, N, synergy or full model,
nodes that carry planes) serves every solve of it: the object's pose and size,
q_0 and the J2 weight are parameters; n_z selects amplitudes by their bounds (the
others are fixed at 0, which IPOPT removes from the problem); planes are switched
off by relaxing their rows and fixing their variables.  A whole synergy sweep of
a grasp (n_z = 15 ... 1, both objectives) is one build.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin

from ..exceptions import ScenarioError
from ..model.contacts import facing_angle, surface_bounds, surface_point
from ..model.hand import Hand
from ..model.kinematics import SymbolicKinematics
from ..model.objects import GraspObject
from ..result import GraspResult
from .collision import MODES, SeparationConstraints
from .objectives import check_objective, contact_closure, tangential_contact

# what "converged" means in the tables and tests (paper Tables 1-2 reach ~1e-12)
J1_TOL = 1e-12  # m^2
J2_TOL = 1e-10
CONSTRAINT_TOL = 1e-8  # largest violation of any constraint (chain [rad, m], coordination, planes)
# contact points stay outside this fraction of the object's core radius (see _build)
CORE_FRACTION = 0.5
# IPOPT's barrier parameter, and its push of the start into the interior, for an N-node
# stage without planes that starts at a KKT point (SolverOptions.warm_central)
CENTRAL_MU_INIT = 1e-16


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
    """IPOPT settings: one configuration for every solve of a sweep.

    Besides the tolerances, four IPOPT options that benchmarks/run.py measured
    on this problem (docs/benchmarks.md, "Optimisations"): how far IPOPT moves
    the start (and the slacks of the inequality rows) into the interior of the
    bounds (``bound_push``, ``bound_frac``; 1e-6 instead of IPOPT's 1e-2), barrier
    subproblems solved loosely (``barrier_tol_factor``; the objective reaches 0
    on a manifold of grasps, where a barrier subproblem converges only
    linearly), and MUMPS with the AMD ordering (``mumps_pivot_order = 0``; its
    default ordering doubles the factor of the synergy NLP at n_z = 10).
    ``coarse_start``: a problem with N > 1 nodes and no given start first
    solves the 1-node problem and starts from that grasp, spread evenly over
    the N nodes (see :meth:`GraspProblem.solve`); ``warm_mu_init`` is IPOPT's
    initial barrier parameter for a solve from such a start with planes.
    Without planes (``warm_central``) the start also carries the 1-node
    solve's multipliers over (:meth:`GraspProblem._lift_multipliers`), which
    makes it a KKT point of the N-node problem to the 1-node solve's accuracy,
    and IPOPT takes it as given (mu = 1e-16, no push into the interior): it
    stops without an iteration.  ``closure_length`` [m]: the unit of length of J1
    in the objective J1 + J2 (see the module docstring).  In metres J1's
    curvature (~1 per m^2 of contact gap) is three orders below J2's (~1 / r^2
    for a contact point moving on an object of radius r), and IPOPT's Hessian
    regularisation, set by J2, damped the closing steps: 0.06 m (a finger's
    lever arm between a joint and its contact) halved the iterations of the
    paper's sweep (docs/benchmarks.md, "Optimisations"); for a hand of another
    size, scale it with the hand.
    """

    tol: float = 1e-10
    acceptable_tol: float = 1e-8
    # with non-interpenetration the contacts close against constraints, and at
    # tol = 1e-10 IPOPT stops with J1 ~ 3e-11 m^2: those solves use a tighter tol
    tol_planes: float = 1e-14
    acceptable_tol_planes: float = 1e-10
    max_iter: int = 1000
    print_level: int = 0
    linear_solver: str = "mumps"
    bound_push: float = 1e-6
    bound_frac: float = 1e-6
    barrier_tol_factor: float = 1000.0
    mumps_pivot_order: int = 0
    coarse_start: bool = True
    warm_mu_init: float = 1e-9
    warm_central: bool = True
    closure_length: float = 0.06
    extra: dict = field(default_factory=dict)

    def ipopt(self, planes: bool = False, warm: bool = False) -> dict:
        opts = {
            "tol": self.tol_planes if planes else self.tol,
            "acceptable_tol": self.acceptable_tol_planes if planes else self.acceptable_tol,
            "max_iter": self.max_iter,
            "print_level": self.print_level,
            "linear_solver": self.linear_solver,
            "bound_push": self.bound_push,
            "bound_frac": self.bound_frac,
            "barrier_tol_factor": self.barrier_tol_factor,
            "sb": "yes",
        }
        if self.linear_solver == "mumps":
            opts["mumps_pivot_order"] = self.mumps_pivot_order
        if warm:
            # the start is a grasp (J = 0): a small barrier parameter; without planes
            # every multiplier is 0 there, and IPOPT's least-squares estimate of them
            # is noise that kept it iterating on its dual infeasibility (with planes
            # the estimate helped: 63 vs 62 of the paper's rows converge)
            opts["mu_init"] = self.warm_mu_init
            if not planes:
                opts["constr_mult_init_max"] = 0.0
            if not planes and self.warm_central:
                # the start is a KKT point: the 1-node grasp with its multipliers carried
                # over (GraspProblem._lift_multipliers); IPOPT takes it as given (tiny mu,
                # no push of x or of the multipliers into the interior) and stops at
                # once.  With planes the N-node stage has real work to do (the planes'
                # multipliers are estimated), and a tiny mu lost the box's full-model grasp
                opts["mu_init"] = CENTRAL_MU_INIT
                opts["warm_start_init_point"] = "yes"
                for key in ("bound_push", "bound_frac", "slack_bound_push",
                            "slack_bound_frac", "mult_bound_push"):  # fmt: skip
                    opts[f"warm_start_{key}"] = CENTRAL_MU_INIT
        opts.update(self.extra)
        return opts


class GraspProblem:
    """The NLP for one structure; :meth:`solve` takes an object, q_0, n_z and the objective."""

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
        planes: str | None = None,
    ):
        """``n_z``, ``objective``, ``non_penetration``: defaults of :meth:`solve`.

        ``planes`` ("off", "final", "all"): the nodes that carry separating planes,
        by default those that ``non_penetration`` needs.
        """
        t0 = time.perf_counter()
        self.hand = hand
        self.object_type = object_type
        self.objective = check_objective(objective)
        if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)) or nodes < 1:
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
            self.model_kind = "synergy"
            self.S = np.asarray(synergies.S, dtype=float)
            self.n_a = self.S.shape[1]
            self._check_n_z(n_z)
        self.n_z = None if self.S is None else int(n_z)
        for name, value in (("non_penetration", non_penetration), ("planes", planes)):
            if value is not None and value not in MODES:
                raise ScenarioError(f"{name} must be one of {list(MODES)}, got {value!r}")
        self.non_penetration = non_penetration
        self.planes = planes if planes is not None else non_penetration
        self.separation = None if self.planes == "off" else SeparationConstraints(hand, object_type)
        self.kin = SymbolicKinematics(hand.model)
        self._qidx = self._joint_q_indices()
        self._build()
        # IPOPT's statistics of every stage of the last solve (solver.stats()), in order
        self.solve_stats: list[dict] = []
        # the 1-node problem whose grasp starts a solve over N > 1 nodes (see solve)
        self._coarse = None
        # IPOPT's (lam_g, lam_x) of the last solve (a 1-node problem's start the N-node stage)
        self._multipliers = None
        if self.nodes > 1 and self.options.coarse_start:
            coarse_planes = "off" if self.planes == "off" else "final"
            self._coarse = GraspProblem(
                hand, object_type, contacts, synergies=synergies, n_z=n_z, nodes=1,
                objective=objective, bounds=self.bounds, options=self.options,
                non_penetration=coarse_planes, planes=coarse_planes,
            )  # fmt: skip
        self.build_time = time.perf_counter() - t0

    def _check_n_z(self, n_z) -> int:
        k = self.n_a
        if isinstance(n_z, bool) or not isinstance(n_z, (int, np.integer)) or not 1 <= n_z <= k:
            raise ScenarioError(f"n_z must be in 1 ... {k} (the matrix's columns), got {n_z!r}")
        return int(n_z)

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

    @property
    def contact_slice(self) -> slice:
        """Where the contacts' surface coordinates xi (two per contact) lie in x."""
        return slice(self._xi_offset, self._xi_offset + 2 * len(self.surfaces))

    @property
    def variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of x as built (before a solve fixes amplitudes or planes)."""
        return self._lbx.copy(), self._ubx.copy()

    @property
    def configuration_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of q in Pinocchio's layout (+-inf where q is not limited)."""
        return self._q_lo.copy(), self._q_hi.copy()

    def _add(self, expr, lower, upper) -> list[int]:
        """Append constraint rows lower <= expr <= upper; return their indices."""
        n = int(expr.numel())
        self._gs.append(expr)
        self._lbg.append(np.broadcast_to(np.asarray(lower, float), (n,)).copy())
        self._ubg.append(np.broadcast_to(np.asarray(upper, float), (n,)).copy())
        rows = list(range(self._row, self._row + n))
        self._row += n
        return rows

    def _var(self, name: str, n: int, lower, upper) -> tuple[ca.SX, int]:
        return self._attach(ca.SX.sym(name, n), lower, upper)

    def _attach(self, v: ca.SX, lower, upper) -> tuple[ca.SX, int]:
        """Register a symbol as unknowns with bounds; return it and its offset in x."""
        n = int(v.numel())
        self._xs.append(v)
        self._lbx.append(np.broadcast_to(np.asarray(lower, float), (n,)).copy())
        self._ubx.append(np.broadcast_to(np.asarray(upper, float), (n,)).copy())
        off = self._col
        self._col += n
        return v, off

    def _build(self) -> None:
        m = self.hand.model
        nq, N, na = m.nq, self.nodes, self.n_a
        n_obj = self.object_type.n_params()
        P = ca.SX.sym("p", n_obj + nq + 2)
        P_obj, q0, w1, w2 = P[:n_obj], P[n_obj : n_obj + nq], P[-2], P[-1]
        self._xs, self._lbx, self._ubx, self._col = [], [], [], 0
        self._gs, self._lbg, self._ubg, self._row = [], [], [], 0
        B = self.bounds
        w_step = np.r_[np.full(3, B.translation / N), np.full(3, B.rotation / N)]
        self._a_step = (B.synergy if self.S is not None else B.joint) / N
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
        self._node_rows = []  # first row of each node's rows (chain, then coordination)
        for _ in range(N):
            w, ow = self._var("w", 6, -w_step, w_step)
            a, oa = self._var("a", na, -self._a_step, self._a_step)
            q, oq = self._var("q", nq, q_lo, q_hi)
            self._layout.append((ow, oa, oq))
            self._node_rows.append(self._row)
            dq_joints = a if S is None else S @ a
            self._add(q - self.kin.integrate(q_prev, ca.vertcat(w, dq_joints)), 0.0, 0.0)
            if S is None:
                self._coordination(q)
            q_nodes.append(q)
            q_prev = q
        self._tail_rows = self._row  # the rows after the nodes' (contacts, planes)
        lo, hi = zip(*(surface_bounds(s) for s in self.surfaces), strict=True)
        xi, self._xi_offset = self._var(
            "xi", 2 * len(self.surfaces), np.concatenate(lo), np.concatenate(hi)
        )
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
                self._add(expr, 0.0, np.inf)
        # non-interpenetration of each contact digit at the final node: the plane
        # tangent to the digit at rho_i (the digit lies behind it, being convex) must
        # have the object in front of it, up to the tolerance.  It needs no unknowns,
        # and a closed tangential contact has slack tolerance / 2 in it (a free plane
        # of the digit would be exactly active there).  Used with J1 alone.
        self._tangent_rows = []
        if self.separation is not None:
            half = self.separation.tolerance / 2
            for x, n in zip(points, normals, strict=True):
                rows = []
                for s_lo in self.object_type.lower_support(n, P_obj):
                    rows += self._add(s_lo - ca.dot(n, x), -half, np.inf)
                self._tangent_rows.append(rows)
        contact_shapes = {s.geometry for s in self.surfaces}
        # separating planes: (node, primitive, variable offset, rows)
        self._planes = []
        if self.separation is not None:
            nodes = range(1, N + 1) if self.planes == "all" else [N]
            for node in nodes:
                qn = q_nodes[node - 1]
                oMn = oMi if node == N else self.kin.placements(qn)
                # at the final node the tangent planes above stand in for the digits'
                skip = contact_shapes if node == N else ()
                for prim, v, rows in self.separation.build(oMn, P_obj, self._add, skip):
                    _, off = self._attach(v, -np.inf, np.inf)
                    self._planes.append((node, prim, off, rows))
        J1 = contact_closure(self.object_type, points, P_obj)
        J2 = tangential_contact(self.object_type, points, normals, P_obj)
        x = ca.vertcat(*self._xs)
        g = ca.vertcat(*self._gs)
        self._nx, self._ng = int(x.numel()), int(g.numel())
        self._lbx, self._ubx = np.concatenate(self._lbx), np.concatenate(self._ubx)
        self._lbg, self._ubg = np.concatenate(self._lbg), np.concatenate(self._ubg)
        del self._xs, self._gs
        self._nlp = {"x": x, "p": P, "f": w1 * J1 + w2 * J2, "g": g}
        self._derivatives = None
        self.solver = self._nlpsol(planes=False)
        # the other solvers differ in IPOPT options only and share the first's
        # derivative functions (generating them is most of a build); the warm ones
        # serve the N-node stage after a 1-node grasp, which a 1-node problem has not
        self._solvers = {(False, False): self.solver}
        warms = [False, True] if self.nodes > 1 and self.options.coarse_start else [False]
        for planes in [False, True] if self.separation is not None else [False]:
            for warm in warms:
                if (planes, warm) not in self._solvers:
                    self._solvers[planes, warm] = self._nlpsol(planes, warm)
        self._evaluate = ca.Function(
            "evaluate", [x, P], [J1, J2, ca.horzcat(*points), ca.horzcat(*normals)]
        )
        if self.nodes > 1 and self.options.warm_central:
            # d integrate(q, v) / dq: carries the final node's costate back along the chain
            qs, vs = ca.SX.sym("q", m.nq), ca.SX.sym("v", m.nv)
            self._chain_jacobian = ca.Function(
                "chain_jacobian", [qs, vs], [ca.jacobian(self.kin.integrate(qs, vs), qs)]
            )

    def _nlpsol(self, planes: bool, warm: bool = False) -> ca.Function:
        opts = {"ipopt": self.options.ipopt(planes, warm), "print_time": False}
        if self._derivatives is not None:
            opts.update(self._derivatives)
        solver = ca.nlpsol("grasp", "ipopt", self._nlp, opts)
        if self._derivatives is None:
            self._derivatives = {}
            for key, name in (
                ("grad_f", "nlp_grad_f"),
                ("jac_g", "nlp_jac_g"),
                ("hess_lag", "nlp_hess_l"),
            ):
                try:
                    self._derivatives[key] = solver.get_function(name)
                except RuntimeError:  # not made, e.g. no Hessian with limited-memory
                    pass
        return solver

    def _coordination(self, q) -> None:
        """Finger coordination of the full model (spec [coordination]) at one node."""
        spec, h, jq = self.hand.spec, self.hand, self._qidx
        for r in spec.ratios:
            a, b = jq[h.v_index(r.joint)], jq[h.v_index(r.reference)]
            self._add(q[a] - r.ratio * q[b], 0.0, 0.0)
        for band in spec.bands:
            a, b = jq[h.v_index(band.a)], jq[h.v_index(band.b)]
            self._add(q[a] - q[b], -band.max_difference, band.max_difference)

    # -- solving ----------------------------------------------------------------------------
    def initial_guess(self, obj: GraspObject, q0: np.ndarray, trajectory=None) -> np.ndarray:
        """Cold start: no motion (u = 0, q_n = q_0), contacts facing the object, planes at q_0."""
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
        self._guess_planes(x0, obj, trajectory)
        return x0

    def _guess_planes(self, x0, obj, trajectory=None) -> None:
        """Planes between each shape and the object at each node's posture."""
        if self.separation is None:
            return
        q0 = self._unpack_q0(x0) if trajectory is None else None
        cache = {}
        for node, prim, off, _ in self._planes:
            if node not in cache:
                q = trajectory[node] if trajectory is not None else q0
                guess = self.separation.initial_guess(q, obj)
                cache[node] = {
                    p.name: guess[4 * i : 4 * i + 4]
                    for i, p in enumerate(self.separation.primitives)
                }
            x0[off : off + 4] = cache[node][prim.name]

    def _unpack_q0(self, x0):
        oq = self._layout[0][2]
        return x0[oq : oq + self.hand.model.nq]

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

    def _bounds_for(self, n_z, objective, non_penetration, x0):
        """Variable and constraint bounds of one solve: n_z, objective and planes selected."""
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        if self.S is not None:
            for _, oa, _ in self._layout:  # amplitudes beyond n_z fixed at 0
                lbx[oa + n_z : oa + self.n_a] = 0.0
                ubx[oa + n_z : oa + self.n_a] = 0.0
        active = {"off": (), "final": (self.nodes,), "all": range(1, self.nodes + 1)}
        for node, _, off, rows in self._planes:
            if node not in active[non_penetration]:
                lbx[off : off + 4] = ubx[off : off + 4] = x0[off : off + 4]
                lbg[rows] = -np.inf
                ubg[rows] = np.inf
        # With J1 + J2 the contact digits need no constraint at the final node: at
        # J1 = J2 = 0 a digit and the object touch with opposite normals, and two
        # convex bodies that do are separated by their common tangent plane.  A
        # constraint there sits at the solution with a zero multiplier (no strict
        # complementarity) and stalled IPOPT on half the rows; with J1 alone the
        # tangent planes are needed and kept.
        if non_penetration == "off" or (
            objective == "j1+j2" and self.object_type.tangent_at_closure
        ):
            for rows in self._tangent_rows:
                lbg[rows] = -np.inf
                ubg[rows] = np.inf
        return lbx, ubx, lbg, ubg

    def solve(
        self,
        obj: GraspObject,
        q0: np.ndarray,
        x0: np.ndarray | None = None,
        *,
        n_z: int | None = None,
        objective: str | None = None,
        non_penetration: str | None = None,
    ) -> GraspResult:
        """Solve for one object and initial configuration; ``x0`` warm-starts the unknowns.

        ``n_z``, ``objective`` and ``non_penetration`` default to the constructor's.
        Without ``x0`` the start is built, by the same rule for every solve:

        * N > 1 nodes (and ``SolverOptions.coarse_start``): first the 1-node
          problem (the same grasp with one step), then the N-node problem from
          that grasp spread evenly over the nodes (:meth:`_lift`), which already
          is a solution when the planes are off or at the final node only, so
          IPOPT starts with a small barrier parameter and only verifies it.  If
          the 1-node grasp does not converge, a cold start follows.
        * a cold start (N = 1, or the fallback): no motion, contacts facing the
          object.  With non-interpenetration it has two stages: the grasp without
          the planes (which converges reliably from a cold start), then with
          them, from that grasp and planes placed along its trajectory.  A cold
          start with the planes wanders (the planes of a reaching hand are far
          from those of the grasp) and failed on half of the paper's rows.

        The result's ``iterations`` and ``solve_time`` are the sums over the
        stages; ``info["stages"]`` has a summary of each earlier stage and
        ``info["start"]`` says how the last one started ("1 node", "cold",
        "given").
        """
        if not isinstance(obj, self.object_type):
            raise ScenarioError(
                f"this problem was built for a {self.object_type.kind}, got a {obj.kind}"
            )
        objective = check_objective(objective or self.objective)
        mode = non_penetration or self.non_penetration
        if mode not in MODES:
            raise ScenarioError(f"non_penetration must be one of {list(MODES)}, got {mode!r}")
        built = {"off": 0, "final": 1, "all": 2}
        if built[mode] > built[self.planes]:
            raise ScenarioError(
                f"non_penetration {mode!r} needs planes this NLP was not built with "
                f"(planes={self.planes!r}); build it with planes={mode!r}"
            )
        if self.S is not None:
            n_z = self._check_n_z(self.n_z if n_z is None else n_z)
        elif n_z is not None:
            raise ScenarioError("n_z was given but this is the full-joint model")
        q0 = self.check_q0(q0)
        self.solve_stats = []
        if x0 is not None:
            x0 = np.asarray(x0, dtype=float).ravel()
            if x0.shape != (self._nx,):
                raise ScenarioError(
                    f"x0 must have {self._nx} entries (this NLP's unknowns), got {x0.shape}"
                )
            return self._run(obj, q0, x0, n_z, objective, mode, "given", [])
        stages = []
        if self._coarse is not None:
            coarse = self._coarse.solve(
                obj, q0, n_z=n_z, objective=objective,
                non_penetration="off" if mode == "off" else "final",
            )  # fmt: skip
            stages += coarse.info["stages"] + [dict(coarse.summary(), stage="1 node")]
            self.solve_stats += self._coarse.solve_stats
            if coarse.converged:
                x0 = self._lift(coarse, obj, q0)
                lam = self._lift_multipliers(coarse, q0, x0) if mode == "off" else None
                return self._run(obj, q0, x0, n_z, objective, mode, "1 node", stages, lam)
            # the 1-node grasp did not converge: a cold start (its time still counts)
        x0 = self.initial_guess(obj, q0)
        if mode != "off":
            first = self._run(obj, q0, x0, n_z, objective, "off", "cold", [])
            x0 = first.x.copy()
            self._guess_planes(x0, obj, first.trajectory)
            stages.append(dict(first.summary(), stage="without planes"))
        return self._run(obj, q0, x0, n_z, objective, mode, "cold", stages)

    def _lift_multipliers(self, coarse: GraspResult, q0: np.ndarray, x0: np.ndarray):
        """The 1-node grasp's multipliers carried over to its spread start x0 (planes off).

        The result is (lam_g, lam_x) for IPOPT, or None where the 1-node problem's
        rows do not map onto this one's, or the warm stage does not take multipliers.
        KKT of the chain q_n = integrate(q_(n-1), u_n) with J at the final node only:
        the final node's chain multiplier (costate) is the 1-node problem's, as are
        the multipliers of its coordination rows and of the rows after the nodes
        (contacts); an earlier node's costate is lambda_n = A_n^T lambda_(n+1), with A_n
        = d integrate(q_n, u_(n+1)) / dq_n along the spread start (the identity for
        the joints); coordination rows of earlier nodes get 0.  Bound multipliers:
        the contacts' and the final posture's are the 1-node problem's, and each
        node's increment bound multipliers are those of the 1-node increment (exact
        for the joints, whose costate is the same at every node).  At this start
        the KKT residual is the 1-node solve's (measured: 5.7e-12 synergy, 7.7e-11
        full, tripod N = 20), so IPOPT stops without an iteration.
        """
        c, N = self._coarse, self.nodes
        per = self._tail_rows - self._node_rows[-1]  # rows of one node
        if (
            not self.options.warm_central
            or c._tail_rows != per
            or c._ng - c._tail_rows != self._ng - self._tail_rows
        ):
            return None
        lg1, lx1 = (np.array(m).ravel() for m in c._multipliers)
        nq = self.hand.model.nq
        lam_g = np.zeros(self._ng)
        lam_g[self._tail_rows :] = lg1[c._tail_rows :]
        lam_g[self._node_rows[-1] : self._tail_rows] = lg1[:per]
        ow, oa, oq = c._layout[0]
        v = self._coarse_increment(coarse) / N
        lam = lg1[:nq]
        for n in range(N - 1, 0, -1):  # node n's costate from node n + 1's
            q_n = x0[self._layout[n - 1][2] : self._layout[n - 1][2] + nq]
            lam = np.array(self._chain_jacobian(q_n, v)).T @ lam
            lam_g[self._node_rows[n - 1] : self._node_rows[n - 1] + nq] = lam
        lam_x = np.zeros(self._nx)
        lam_x[self.contact_slice] = lx1[c.contact_slice]
        for w, a, _ in self._layout:
            lam_x[w : w + 6] = lx1[ow : ow + 6]
            lam_x[a : a + self.n_a] = lx1[oa : oa + self.n_a]
        q_N = self._layout[-1][2]
        lam_x[q_N : q_N + nq] = lx1[oq : oq + nq]
        return lam_g, lam_x

    def _coarse_increment(self, coarse: GraspResult) -> np.ndarray:
        """The 1-node grasp's increment u_1 = [w_1; joint increments] (Pinocchio's v)."""
        ow, oa, _ = self._coarse._layout[0]
        a1 = coarse.x[oa : oa + self.n_a]
        return np.r_[coarse.x[ow : ow + 6], a1 if self.S is None else self.S @ a1]

    def _lift(self, coarse: GraspResult, obj: GraspObject, q0: np.ndarray) -> np.ndarray:
        """The 1-node grasp spread evenly over the N nodes: a start that is already a grasp.

        Node n is q_0 (+) (n / N) u_1 with u_1 the 1-node increment: the wrist
        moves along the screw exp(n w_1 / N), the joints linearly, every step is
        u_1 / N.  This is feasible for the N-node problem whenever u_1 is for the
        1-node one: the step bounds are the totals divided by N, the joint limits
        hold on the segment between two postures within them, and the final
        posture, contacts and final-node planes are those of the 1-node grasp.
        """
        N, na, nq = self.nodes, self.n_a, self.hand.model.nq
        ow, oa, _ = self._coarse._layout[0]
        w1, a1 = coarse.x[ow : ow + 6], coarse.x[oa : oa + na]
        v = self._coarse_increment(coarse)
        x0 = np.zeros(self._nx)
        traj = [q0]
        for n, (ow, oa, oq) in enumerate(self._layout, start=1):
            x0[ow : ow + 6] = w1 / N
            x0[oa : oa + na] = a1 / N
            x0[oq : oq + nq] = pin.integrate(self.hand.model, q0, v * (n / N))
            traj.append(x0[oq : oq + nq])
        x0[self.contact_slice] = coarse.x[self._coarse.contact_slice]
        self._guess_planes(x0, obj, np.vstack(traj))
        final = {prim.name: off for _, prim, off, _ in self._coarse._planes}
        for node, prim, off, _ in self._planes:
            if node == N and prim.name in final:
                x0[off : off + 4] = coarse.x[final[prim.name] : final[prim.name] + 4]
        return x0

    def parameters(self, obj: GraspObject, q0: np.ndarray, objective: str) -> np.ndarray:
        """The NLP's parameter vector: the object's, q_0 and the weights (w1, w2) of J1, J2."""
        if check_objective(objective) == "j1":
            weights = [1.0, 0.0]
        else:
            weights = [self.options.closure_length**-2, 1.0]
        return np.concatenate([obj.params(), q0, weights])

    def _run(
        self, obj, q0, x0, n_z, objective, mode, start, stages, multipliers=None
    ) -> GraspResult:
        """One IPOPT solve from x0; ``stages``: the summaries of the solves before it.

        ``multipliers``: (lam_g, lam_x) of the start, for a solve whose IPOPT options
        take them (the warm, central N-node stage); otherwise IPOPT makes its own.
        """
        p = self.parameters(obj, q0, objective)
        lbx, ubx, lbg, ubg = self._bounds_for(n_z, objective, mode, x0)
        # a start that already is a grasp (the spread 1-node one) needs no large
        # initial barrier parameter; "all" adds planes at nodes the 1-node grasp
        # knows nothing of, so it starts those like a cold start
        warm = start == "1 node" and mode != "all"
        solver = self._solvers[mode != "off", warm]
        given = {} if multipliers is None else {"lam_g0": multipliers[0], "lam_x0": multipliers[1]}
        t0 = time.perf_counter()
        sol = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **given)
        wall = time.perf_counter() - t0 + sum(st["solve_time_s"] for st in stages)
        self._multipliers = (sol["lam_g"], sol["lam_x"])  # read by _lift_multipliers
        stats = solver.stats()
        self.solve_stats.append(stats)
        x = np.array(sol["x"]).ravel()
        J1, J2, pts, nrm = (np.array(v) for v in self._evaluate(x, p))
        J1, J2 = float(J1.item()), float(J2.item())
        traj = np.vstack([q0] + [x[oq : oq + len(q0)] for _, _, oq in self._layout])
        amps = np.vstack([x[oa : oa + self.n_a] for _, oa, _ in self._layout])
        wrist = np.vstack([x[ow : ow + 6] for ow, _, _ in self._layout])
        g = np.array(sol["g"]).ravel()
        viol = np.maximum(lbg - g, 0) + np.maximum(g - ubg, 0)
        xi = x[self.contact_slice].reshape(-1, 2)
        J = J1 if objective == "j1" else J1 + J2
        violation = float(viol.max()) if len(viol) else 0.0
        converged = (
            J1 <= J1_TOL
            and (objective == "j1" or abs(J2) <= J2_TOL)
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
            n_z=n_z,
            nodes=self.nodes,
            objective=objective,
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
            synergy_amplitudes=None if self.S is None else amps[:, :n_z],
            contact_coordinates=xi,
            contact_points=pts.T,
            contact_normals=nrm.T,
            x=x,
            info={
                "bounds": asdict(self.bounds),
                "solver": self.options.ipopt(planes=mode != "off", warm=warm),
                "non_penetration": mode,
                "start": start,
                "stages": stages,
            },
        )
