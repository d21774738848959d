"""GraspProblem: the reaching-phase NLP of the paper, built once from blocks, solved many times.

The NLP is the list of blocks of :meth:`GraspProblem.blocks` (:mod:`pingrasp.nlp.blocks`),
each one concept with its equation: the F_d chain over N nodes (paper Eqs. (1)-(3)),
with joint limits and increment bounds; the full model's finger coordination; the
contact points on the contact links; where a contact point may be; the tangent and
separating planes of non-interpenetration; J1 (Eq. 4) and J2 (Eq. 5).  Their
unknowns and rows lie where the problem's layouts (:attr:`GraspProblem.x_layout`,
:attr:`GraspProblem.g_layout`) say.

Objective J = J1 or J1 + J2 at the final node q_N, minimised as w1 J1 + w2 J2 with
the weights parameters: (1, 0) for J1 alone and (1 / l^2, 1) for J1 + J2, l =
``SolverOptions.closure_length``.  The paper does not say in which unit it measures
J1 [length^2], and the sum J1 + J2 depends on it: l is that unit.  Both terms are 0
at a grasp, so l does not change which postures are grasps, only the path IPOPT
takes to one; results report J1 in m^2.

One NLP per structure (hand, object type, contacts, N, synergy or full model, nodes
that carry planes) serves every solve of it: the object's pose and size, q_0 and the
objective's weights are parameters; n_z, the objective and the nodes with planes are
a :class:`~pingrasp.nlp.blocks.base.Selection` of bounds made at each solve.  A
built problem is not changed by a solve: :meth:`GraspProblem.solution` returns the
result with that solve's multipliers and IPOPT statistics, and one problem may be
solved from several threads at once (each solve checks out its own IPOPT instance).
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace

import casadi as ca
import numpy as np

from ..exceptions import ScenarioError
from ..model.hand import Hand
from ..model.kinematics import SymbolicKinematics
from ..model.objects import GraspObject
from ..modes import Grasp, HandModel, Objective, Planes, node_count, whole_number
from ..result import GraspResult
from . import start
from .blocks.base import Bounds, Construction, Selection
from .blocks.chain import ReachChain
from .blocks.closure import Closure
from .blocks.contacts import ContactPoints
from .blocks.coordination import Coordination
from .blocks.hold import HoldForces, PadCones, contact_forces, pad_angles
from .blocks.limits import (
    configuration_bounds,
    increment_bounds,
    joint_q_indices,
    residual_bound,
)
from .blocks.planes import SeparatingPlanes, SeparationConstraints, TangentPlanes
from .blocks.region import CORE_FRACTION, ContactRegion
from .blocks.tangency import Tangency
from .compiled import compiled_derivatives
from .layout import Layout
from .options import HoldOptions, ReachBounds, SolverOptions
from .threads import limit_solver_threads

# what "converged" means (paper Tables 1-2 reach ~1e-12)
J1_TOL = 1e-12  # m^2
J2_TOL = 1e-10
CONSTRAINT_TOL = 1e-8  # largest violation of any row (chain [rad, m], coordination, planes)
#: the objective terms in the order of their weights in the parameter vector
TERMS = ("J1", "J2")
#: how far above the verdict's thresholds a solve that stopped short is restarted
NEAR = 1e3


def near_verdict(r: GraspResult) -> bool:
    """Whether ``r`` stopped within :data:`NEAR` times every threshold of the verdict."""
    j2_ok = r.objective != Objective.J1_J2.value or abs(r.J2) <= NEAR * J2_TOL
    return r.J1 <= NEAR * J1_TOL and j2_ok and r.constraint_violation <= NEAR * CONSTRAINT_TOL


def ipopt_solver(name: str, nlp: dict, ipopt: dict, casadi_options=None) -> ca.Function:
    """CasADi's IPOPT solver of ``nlp`` with IPOPT's options ``ipopt`` (and CasADi's own
    ``casadi_options``), its BLAS on one thread
    (:func:`~pingrasp.nlp.threads.limit_solver_threads`).

    A trial point IPOPT rejects may evaluate to NaN (a contact deep inside the object:
    J2's direction 0 / 0); IPOPT then shortens its step, which the result's status
    records, so CasADi's warning about it is off: it would only flood the terminal.
    """
    limit_solver_threads()
    opts = {"ipopt": ipopt, "print_time": False, "show_eval_warnings": False,
            **(casadi_options or {})}  # fmt: skip
    return ca.nlpsol(name, "ipopt", nlp, opts)


@dataclass(frozen=True)
class Solution:
    """One solve of a built problem: its result and the data only this solve has.

    ``stats``: IPOPT's statistics of every stage, in order; ``multipliers``: IPOPT's
    (lam_g, lam_x) of the last stage as it returns them, read as numpy arrays through
    :attr:`lam_g` (n_constraints,) and :attr:`lam_x` (n_variables,) (converted only
    when read: most solves never read them).
    """

    result: GraspResult
    stats: tuple[dict, ...]
    multipliers: tuple

    @property
    def lam_g(self) -> np.ndarray:
        return np.array(self.multipliers[0]).ravel()

    @property
    def lam_x(self) -> np.ndarray:
        return np.array(self.multipliers[1]).ravel()


@dataclass(frozen=True, eq=False)
class Formulation:
    """One NLP a problem solves: its CasADi expressions (``nlp``: x, p, f, g), the bounds
    as built and the layouts of x and g.

    ``x_index``, ``g_index``: where its unknowns and rows lie in the problem's whole
    NLP, for the closing NLP (:meth:`without`); None for the whole NLP itself.
    """

    nlp: dict
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    x_layout: Layout
    g_layout: Layout
    x_index: np.ndarray | None = None
    g_index: np.ndarray | None = None

    def without(self, opening: dict) -> Formulation | None:
        """The NLP without the pieces at the layout positions ``opening["x"]`` and
        ``opening["g"]`` (:attr:`Construction.opening`); None when there are none."""
        if not opening["x"] and not opening["g"]:
            return None
        xl, xi = self.x_layout.subset(set(range(len(self.x_layout))) - opening["x"])
        gl, gi = self.g_layout.subset(set(range(len(self.g_layout))) - opening["g"])
        nlp = {**self.nlp, "x": self.nlp["x"][xi.tolist()], "g": self.nlp["g"][gi.tolist()]}
        return Formulation(nlp, self.lbx[xi], self.ubx[xi], self.lbg[gi], self.ubg[gi],
                           xl, gl, xi, gi)  # fmt: skip

    def own(self, v, index) -> np.ndarray:
        """The entries of a whole-NLP vector ``v`` that this NLP has (``index``: its
        ``x_index`` or ``g_index``)."""
        v = np.asarray(v, dtype=float).ravel()
        return v if index is None else v[index]

    def whole(self, v, index, base) -> np.ndarray:
        """A whole-NLP vector: ``base`` (a vector of the whole NLP's size) with this
        NLP's entries ``v`` written where ``index`` says."""
        v = np.asarray(v, dtype=float).ravel()
        if index is None:
            return v
        out = np.array(base, dtype=float).ravel()
        out[index] = v
        return out


def own_stage(result: GraspResult, prior, stage: str) -> dict:
    """The summary of ``result``'s last IPOPT run as a stage named ``stage``: its
    iterations and time without those of the stages ``prior`` it includes."""
    iterations = result.iterations - sum(st["iterations"] for st in prior)
    seconds = result.solve_time - sum(st["solve_time_s"] for st in prior)
    return dict(result.summary(), stage=stage, iterations=iterations, solve_time_s=seconds)


class _IpoptPool:
    """The IPOPT instances of one NLP and one option set: a solve checks one out.

    An IPOPT instance must not run two solves at once; the pool makes another
    (sharing the first's derivative functions) when every instance is busy.  A
    ``lazy`` pool makes its first instance at its first checkout.
    """

    def __init__(self, make, lazy: bool = False):
        self._make = make
        self._free = [] if lazy else [make()]
        self._lock = threading.Lock()

    @contextmanager
    def checkout(self):
        with self._lock:
            solver = self._free.pop() if self._free else None
        if solver is None:
            solver = self._make()
        try:
            yield solver
        finally:
            with self._lock:
                self._free.append(solver)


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
        grasp: str = "touch",
        hold: HoldOptions | None = None,
    ):
        """``n_z``, ``objective``, ``non_penetration``: defaults of :meth:`solve`.

        ``planes`` ("off", "final", "all"): the nodes that carry separating planes,
        by default those that ``non_penetration`` needs.  ``grasp``: "touch" (the
        paper's problem) or "hold" (pads, forces that resist ``hold``'s disturbances;
        non-interpenetration must be on, and every contact link needs a pad).
        """
        t0 = time.perf_counter()
        self.hand = hand
        self.object_type = object_type
        self.objective = Objective.parse(objective)
        self.nodes = node_count(nodes, "nodes (N)")
        if not contacts:
            raise ScenarioError("at least one contact link is needed")
        self.contact_links = hand.contact_links(list(contacts))
        self.contact_names = list(contacts)
        self.surfaces = tuple(hand.surface(c) for c in contacts)
        self.bounds = bounds or ReachBounds()
        self.options = options or SolverOptions()
        self.synergies = synergies
        self.S = None if synergies is None else np.asarray(synergies.S, dtype=float)
        self.model_kind = HandModel.FULL if self.S is None else HandModel.SYNERGY
        self.n_a = hand.n_joints if self.S is None else self.S.shape[1]
        if self.S is None and n_z is not None:
            raise ScenarioError("n_z was given but no synergy matrix: give one, or drop n_z")
        self.n_z = None if self.S is None else self._check_n_z(n_z)
        self.non_penetration = Planes.parse(non_penetration)
        self.planes = self.non_penetration if planes is None else Planes.parse(planes, "planes")
        self.grasp = Grasp.parse(grasp)
        self.hold = (hold or HoldOptions()) if self.grasp is Grasp.HOLD else None
        self.pads = self._check_hold() if self.hold is not None else None
        self.separation = (
            None if self.planes is Planes.OFF else SeparationConstraints(hand, object_type)
        )
        self.kin = SymbolicKinematics(hand.model)
        self.q_bounds = configuration_bounds(hand)
        self.blocks = self.default_blocks()
        self._build()
        # the 1-node problem whose grasp starts a solve over N > 1 nodes (see solve)
        self.coarse = None
        if self.nodes > 1 and self.options.coarse_start:
            coarse_planes = Planes.OFF if self.planes is Planes.OFF else Planes.FINAL
            self.coarse = GraspProblem(
                hand, object_type, contacts, synergies=synergies, n_z=n_z, nodes=1,
                objective=objective, bounds=self.bounds, options=self.options,
                non_penetration=coarse_planes, planes=coarse_planes, grasp=self.grasp,
                hold=self.hold,
            )  # fmt: skip
        self.build_time = time.perf_counter() - t0

    def _check_n_z(self, n_z) -> int:
        try:
            return whole_number(n_z, "n_z", 1, self.n_a)
        except ScenarioError:
            raise ScenarioError(
                f"n_z must be in 1 ... {self.n_a} (the matrix's columns), got {n_z!r}"
            ) from None

    def _check_hold(self) -> tuple:
        """The contacts' pads of a hold problem; ScenarioError if one is missing or the
        planes are off."""
        if self.non_penetration is Planes.OFF:
            raise ScenarioError(
                "grasp 'hold' keeps the hand out of the object: non_penetration must be "
                "'final' or 'all', got 'off'"
            )
        missing = [s.link for s in self.surfaces if s.pad is None]
        if missing:
            raise ScenarioError(
                f"grasp 'hold' needs a pad for every contact link: {', '.join(missing)} "
                f"{'has' if len(missing) == 1 else 'have'} none (the hand spec's [pads])"
            )
        return tuple(s.pad for s in self.surfaces)

    # -- structure --------------------------------------------------------------------------
    def default_blocks(self) -> tuple:
        """The NLP's blocks, in the order of their unknowns and rows."""
        w_step, a_step = increment_bounds(self.bounds, self.nodes, self.S is not None)
        r_step = residual_bound(self.bounds, self.nodes, self.S is not None, self.hand.joint_names)
        out = [ReachChain(self.S, self.n_a, w_step, a_step, *self.q_bounds, r_step)]
        if self.S is None:
            out.append(Coordination(self.hand, joint_q_indices(self.hand)))
        out += [ContactPoints(self.surfaces), ContactRegion()]
        if self.separation is not None:
            tangent = bool(self.object_type.tangent_at_closure)
            skip = frozenset(s.geometry for s in self.surfaces)
            out += [
                TangentPlanes(self.separation.tolerance, tangent),
                SeparatingPlanes(self.separation, self.planes, skip),
            ]
        if self.hold is not None:
            out += [PadCones(self.pads), HoldForces(self.pads, self.hold)]
        return tuple(out + [Closure(), Tangency()])

    def _build(self) -> None:
        nq, n_obj = self.hand.model.nq, self.object_type.n_params()
        P = ca.SX.sym("p", n_obj + nq + len(TERMS))
        weights = {name: P[n_obj + nq + k] for k, name in enumerate(TERMS)}
        c = Construction(self.hand, self.kin, self.object_type, self.nodes,
                         P[:n_obj], P[n_obj : n_obj + nq], weights)  # fmt: skip
        xs, gs = c.assemble(self.blocks)
        x, lbx, ubx, self.x_layout = xs
        g, lbg, ubg, self.g_layout = gs
        f = sum(weights[name] * c.terms[name] for name in TERMS)
        self.whole = Formulation({"x": x, "p": P, "f": f, "g": g}, lbx, ubx, lbg, ubg,
                                 self.x_layout, self.g_layout)  # fmt: skip
        #: the NLP of the stages without planes and forces (:meth:`solves_closing`):
        #: the whole one without the blocks that are off there (Block.closing), whose
        #: fixed unknowns and relaxed rows made IPOPT's linear systems and CasADi's
        #: derivatives larger.  None when no block is off there or the problem solves
        #: those stages on the whole NLP.
        self.closing = self.whole.without(c.opening) if self.solves_closing() else None
        self._outputs = tuple(c.outputs)
        self._evaluate = ca.Function(
            "evaluate", [x, P], [c.terms["J1"], c.terms["J2"], ca.horzcat(*c.points),
                                 ca.horzcat(*c.normals), *c.outputs.values()],
        )  # fmt: skip
        self._make_solvers()
        self.chain_jacobian = None
        if self.nodes > 1 and self.options.warm_central:
            # d integrate(q, v) / dq: carries the final node's costate back along the chain
            m = self.hand.model
            qs, vs = ca.SX.sym("q", m.nq), ca.SX.sym("v", m.nv)
            self.chain_jacobian = ca.Function(
                "chain_jacobian", [qs, vs], [ca.jacobian(self.kin.integrate(qs, vs), qs)]
            )

    def solves_closing(self) -> bool:
        """Whether the stages without planes solve the :attr:`closing` NLP
        (``SolverOptions.closing_nlp``)."""
        return self.options.closing_nlp

    def formulation(self, planes: bool) -> Formulation:
        """The NLP a stage solves: the closing NLP without planes (where there is one),
        else the whole NLP."""
        return self.closing if not planes and self.closing is not None else self.whole

    def _make_solvers(self) -> None:
        """One pool of IPOPT instances per (planes on, warm start) this problem can meet.

        The instances of one NLP differ in IPOPT options only and share the first's
        derivative functions (generating them is most of a build); the warm ones serve
        the N-node stage after a 1-node grasp, which a 1-node problem has not.
        """
        derivatives: dict = {}
        self._pools = {}

        def pool(form, planes, warm, lazy=False):
            shared = derivatives.setdefault(id(form), {})
            return _IpoptPool(lambda: self._nlpsol(form, planes, warm, shared), lazy=lazy)

        warms = [False, True] if self.nodes > 1 and self.options.coarse_start else [False]
        for planes in [False, True] if self.separation is not None else [False]:
            for warm in warms:
                self._pools[planes, warm] = pool(self.formulation(planes), planes, warm)
        if self.closing is not None:  # the fallback of a closing stage (made when needed)
            for warm in warms:
                self._pools["whole", warm] = pool(self.whole, False, warm, lazy=True)

    def ipopt_options(self, planes: bool, warm: bool) -> dict:
        """IPOPT's options of a stage (:meth:`SolverOptions.ipopt`); a hold problem's
        stages stop after :attr:`HoldOptions.max_iter` iterations and after
        :attr:`HoldOptions.acceptable_iter` acceptable ones (unless ``[solver]``'s extra
        IPOPT options say otherwise)."""
        opts = self.options.ipopt(planes=planes, warm=warm)
        if self.hold is not None:
            opts["max_iter"] = min(opts["max_iter"], self.hold.max_iter)
            if "acceptable_iter" not in self.options.extra:
                opts["acceptable_iter"] = self.hold.acceptable_iter
        return opts

    def _nlpsol(self, form: Formulation, planes: bool, warm: bool, derivatives: dict):
        """An IPOPT instance of ``form``'s NLP; the first one's derivative functions go
        into ``derivatives`` for the others (compiled first with
        ``SolverOptions.compile``, and the first instance made again with them:
        :mod:`pingrasp.nlp.compiled`)."""
        opts = self.ipopt_options(planes, warm)
        solver = ipopt_solver("grasp", form.nlp, opts, derivatives)
        if not derivatives:
            made = {}
            for key, name in (("grad_f", "nlp_grad_f"), ("jac_g", "nlp_jac_g"),
                              ("hess_lag", "nlp_hess_l")):  # fmt: skip
                try:
                    made[key] = solver.get_function(name)
                except RuntimeError:  # not made, e.g. no Hessian with limited-memory
                    pass
            if self.options.compile:
                derivatives.update(compiled_derivatives(made))
                return ipopt_solver("grasp", form.nlp, opts, derivatives)
            derivatives.update(made)
        return solver

    # -- public views of the structure -----------------------------------------------------
    @property
    def n_variables(self) -> int:
        return self.x_layout.size

    @property
    def n_constraints(self) -> int:
        return self.g_layout.size

    @property
    def contact_slice(self) -> slice:
        """Where the contacts' surface coordinates xi (two per contact) lie in x."""
        return self.x_layout.slice("contacts")

    @property
    def variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of x as built (before a solve fixes amplitudes or planes)."""
        return self.whole.lbx.copy(), self.whole.ubx.copy()

    @property
    def configuration_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of q in Pinocchio's layout (+-inf where q is not limited)."""
        return self.q_bounds[0].copy(), self.q_bounds[1].copy()

    @property
    def symbolic(self) -> dict:
        """The NLP as CasADi expressions: ``x``, ``p``, ``f`` and ``g`` (a new dict)."""
        return dict(self.whole.nlp)

    def evaluate(self, x: np.ndarray, p: np.ndarray) -> dict:
        """J1 [m^2], J2 [-], contact points (k, 3) [m] and finger normals (k, 3) at x,
        and the blocks' further outputs by name (a hold problem's ``cone_edges``)."""
        J1, J2, pts, nrm, *more = (np.array(v) for v in self._evaluate(x, p))
        return {"J1": float(J1.item()), "J2": float(J2.item()), "points": pts.T,
                "normals": nrm.T, **dict(zip(self._outputs, more, strict=True))}  # fmt: skip

    def parameters(self, obj: GraspObject, q0: np.ndarray, objective: str) -> np.ndarray:
        """The NLP's parameter vector: the object's, q_0 and the weights (w1, w2) of J1, J2."""
        if Objective.parse(objective) is Objective.J1:
            weights = [1.0, 0.0]
        else:
            weights = [self.options.closure_length**-2, 1.0]
        return np.concatenate([obj.params(), q0, weights])

    def solve_bounds(self, sel: Selection, x0: np.ndarray, form: Formulation | None = None):
        """Variable and row :class:`Bounds` of one solve of the NLP ``form`` (by default
        the whole one; ``x0`` of that NLP): each block's selection applied in turn (a
        block the NLP has not finds none of its unknowns and rows in its layouts)."""
        f = form or self.whole
        bounds = Bounds(f.lbx.copy(), f.ubx.copy(), f.lbg.copy(), f.ubg.copy())
        for block in self.blocks:
            block.select(sel, bounds, f.x_layout, f.g_layout, x0)
        return bounds

    def selection(self, n_z=None, objective=None, non_penetration=None) -> Selection:
        """The solve-time choices, checked: the constructor's defaults where None."""
        objective = Objective.parse(objective or self.objective)
        mode = Planes.parse(non_penetration or self.non_penetration)
        if not self.planes.covers(mode):
            raise ScenarioError(
                f"non_penetration {mode.value!r} needs planes this NLP was not built with "
                f"(planes={self.planes.value!r}); build it with planes={mode.value!r}"
            )
        if self.hold is not None and mode is Planes.OFF:
            raise ScenarioError("grasp 'hold' needs non_penetration 'final' or 'all', got 'off'")
        if self.S is not None:
            n_z = self._check_n_z(self.n_z if n_z is None else n_z)
        elif n_z is not None:
            raise ScenarioError("n_z was given but this is the full-joint model")
        return Selection(n_z, objective, mode, self.hold is not None)

    def check_object(self, obj: GraspObject) -> None:
        """ScenarioError unless ``obj`` is of the object type this problem was built for."""
        if not isinstance(obj, self.object_type):
            raise ScenarioError(
                f"this problem was built for a {self.object_type.kind}, got a {obj.kind}"
            )

    def check_q0(self, q0: np.ndarray) -> np.ndarray:
        """q_0 as a float vector of nq entries, finite and within the joint limits."""
        q0 = np.asarray(q0, dtype=float).ravel()
        nq = self.hand.model.nq
        if q0.shape != (nq,):
            raise ScenarioError(f"initial configuration must have {nq} entries, got {q0.shape}")
        if not np.all(np.isfinite(q0)):
            raise ScenarioError("initial configuration has NaN or inf entries")
        lo, hi = self.q_bounds
        bad = np.where((q0 < lo - 1e-12) | (q0 > hi + 1e-12))[0]
        if len(bad):
            k = bad[0]
            raise ScenarioError(
                f"initial posture violates the limits of joint {self._q_names()[k]!r}: "
                f"{q0[k]:.4f} not in [{lo[k]:.4f}, {hi[k]:.4f}] rad"
            )
        return q0

    def _q_names(self) -> list[str]:
        names = [""] * self.hand.model.nq
        jq = joint_q_indices(self.hand)
        for k, name in enumerate(self.hand.joint_names):
            if jq[k] >= 0:
                names[jq[k]] = name
        return names

    def initial_guess(self, obj: GraspObject, q0: np.ndarray, trajectory=None) -> np.ndarray:
        """Cold start: no motion (u = 0, q_n = q_0), contacts facing the object, planes at q_0."""
        return start.cold_start(self, obj, q0, trajectory)

    # -- solving ----------------------------------------------------------------------------
    def solve(self, obj: GraspObject, q0: np.ndarray, x0: np.ndarray | None = None, *,
              n_z: int | None = None, objective: str | None = None,
              non_penetration: str | None = None) -> GraspResult:  # fmt: skip
        """Solve for one object and initial configuration; :meth:`solution`'s result."""
        return self.solution(
            obj, q0, x0, n_z=n_z, objective=objective, non_penetration=non_penetration
        ).result

    def solution(self, obj: GraspObject, q0: np.ndarray, x0: np.ndarray | None = None, *,
                 n_z: int | None = None, objective: str | None = None,
                 non_penetration: str | None = None) -> Solution:  # fmt: skip
        """Solve for one object and initial configuration; ``x0`` warm-starts the unknowns.

        ``n_z``, ``objective`` and ``non_penetration`` default to the constructor's.
        Without ``x0`` the start is built, by the same rule for every solve:

        * N > 1 nodes (and ``SolverOptions.coarse_start``): first the 1-node
          problem (the same grasp with one step), then the N-node problem from
          that grasp spread evenly over the nodes (:func:`~pingrasp.nlp.start.lift`),
          which already is a solution when the planes are off or at the final node
          only, so IPOPT starts with a small barrier parameter and only verifies it.
          If the 1-node grasp does not converge, a cold start follows.
        * a cold start (N = 1, or the fallback): no motion, contacts facing the
          object.  With non-interpenetration it has two stages: the grasp without
          the planes (which converges reliably from a cold start), then with
          them, from that grasp and planes placed along its trajectory.  A cold
          start with the planes wanders (the planes of a reaching hand are far
          from those of the grasp) and failed on half of the paper's rows.  A
          hold problem's first stage is also without the forces, which the second
          starts at :func:`~pingrasp.nlp.start.guess_forces`.  With
          ``SolverOptions.closing_nlp`` a stage without planes solves the
          :attr:`closing` NLP: without the planes' and the forces' unknowns and
          rows, which only switched off there still enter IPOPT's linear systems
          and its least-squares start of the multipliers (:meth:`_run`).

        A solve whose last stage stops short of pingrasp's verdict, near it, is run
        once more from where it stopped (:meth:`_restarted`).

        The result's ``iterations`` and ``solve_time`` are the sums over the
        stages; ``info["stages"]`` has a summary of each earlier stage and
        ``info["start"]`` says how the last one started ("1 node", "cold",
        "given", "restart").
        """
        self.check_object(obj)
        sel = self.selection(n_z, objective, non_penetration)
        q0 = self.check_q0(q0)
        if x0 is not None:
            x0 = np.asarray(x0, dtype=float).ravel()
            if x0.shape != (self.n_variables,):
                raise ScenarioError(
                    f"x0 must have {self.n_variables} entries (this NLP's unknowns), got {x0.shape}"
                )
            return self._restarted(obj, q0, sel, self._run(obj, q0, x0, sel, "given", ()))
        return self._restarted(obj, q0, sel, self._started(obj, q0, sel))

    def _restarted(self, obj, q0, sel: Selection, sol: Solution) -> Solution:
        """``sol``, or, when it stops short of the verdict, one more IPOPT run from its end.

        IPOPT may stop near a grasp it cannot finish (a failed restoration phase,
        a step too small, its iteration limit): measured, the Dex3 cylinder grasp at
        N = 1 ended at J1 = 4.6e-13 m^2, J2 = 5.3e-9 ("Restoration_Failed") and a run
        from that point, with IPOPT's barrier and multipliers started afresh, closed
        it in 28 iterations.  Only a solve near the verdict is restarted
        (:func:`near_verdict`: a restart from far away failed as the first run did, and
        doubled the cost of a plan's failing attempts).  A converged solve is returned
        as it is, so every grasp that converged before converges the same way.  When
        the run from the end does not converge either, the first solve's result is
        returned, its iterations and time with the restart's added and
        ``info["restart"]`` the restart's summary.
        """
        r = sol.result
        if r.converged or not np.all(np.isfinite(r.x)) or not near_verdict(r):
            return sol
        prior = r.info["stages"]
        own = own_stage(r, prior, f"before the restart (start: {r.info['start']})")
        again = self._run(obj, q0, r.x.copy(), sel, "restart", prior + [own], sol.stats)
        if again.result.converged:
            return again
        result = replace(r, iterations=again.result.iterations,
                         solve_time=again.result.solve_time,
                         info={**r.info, "restart": again.result.summary()})  # fmt: skip
        return Solution(result, again.stats, sol.multipliers)

    def _started(self, obj, q0, sel: Selection) -> Solution:
        """A solve without a given start, by the rule of :meth:`solution`."""
        stages, stats = [], []
        if self.coarse is not None:
            first = Planes.OFF if sel.planes is Planes.OFF else Planes.FINAL
            coarse = self.coarse.solution(
                obj, q0, n_z=sel.n_z, objective=sel.objective, non_penetration=first
            )
            r = coarse.result
            stages += r.info["stages"] + [own_stage(r, r.info["stages"], "1 node")]
            stats += coarse.stats
            if r.converged:
                x0 = start.lift(self, r, obj, q0)
                lam = start.lift_multipliers(self, coarse, x0) if first is Planes.OFF else None
                return self._run(obj, q0, x0, sel, "1 node", stages, stats, lam)
            # the 1-node grasp did not converge: a cold start (its time still counts)
        # a cold start with the planes first closes the grasp without them (a hold
        # problem: without the forces too), then starts the planes from that grasp
        if sel.planes is not Planes.OFF:
            x0, closing, closing_stats = self._planes_from_closing(obj, q0, sel)
            stages += closing
            stats += closing_stats
        else:
            x0 = start.cold_start(self, obj, q0, planes=self.closing is None)
        if self.hold is not None:
            start.guess_forces(self, x0, self.parameters(obj, q0, sel.objective))
        return self._run(obj, q0, x0, sel, "cold", stages, stats)

    def _planes_from_closing(self, obj, q0, sel: Selection, pre: Solution | None = None):
        """(x0, stages, stats): the closing stage's grasp (``pre``, else solved here) with
        the planes placed along its trajectory, the start of a cold stage with the planes."""
        if pre is None:
            pre = self.closing_solution(obj, q0, n_z=sel.n_z, objective=sel.objective)
        r = pre.result
        x0 = r.x.copy()
        start.guess_planes(self, x0, obj, r.trajectory)
        return x0, [dict(r.summary(), stage="without planes")], list(pre.stats)

    def unforced_solution(self, obj: GraspObject, q0: np.ndarray, *, n_z: int | None = None,
                          objective: str | None = None,
                          closing: Solution | None = None) -> Solution:  # fmt: skip
        """A hold problem's cold start without its forces: the closing stage, then the
        planes from that grasp, the forces still off (the pads on).

        Whether the pads and non-interpenetration together close the grasp, before any
        force is asked of it: what the forces' stage of :meth:`solution` starts from
        (:func:`~pingrasp.analysis.binding.what_binds`).  ``closing``: the closing stage
        already solved with the same ``q0``, ``n_z`` and ``objective`` (:meth:`closing_solution`),
        else solved here.
        ScenarioError for a problem that is not a hold one.
        """
        if self.hold is None:
            raise ScenarioError("unforced_solution is the stage of a hold problem (grasp 'hold')")
        self.check_object(obj)
        sel = self.selection(n_z, objective)
        q0 = self.check_q0(q0)
        x0, stages, stats = self._planes_from_closing(obj, q0, sel, closing)
        unforced = Selection(sel.n_z, sel.objective, sel.planes, False)
        return self._run(obj, q0, x0, unforced, "cold", stages, stats)

    def closing_solution(self, obj: GraspObject, q0: np.ndarray, *, n_z: int | None = None,
                         objective: str | None = None) -> Solution:  # fmt: skip
        """The first stage of a cold start alone: the grasp without the planes (and, in a
        hold problem, without the forces; the pads stay), from no motion.

        What a solve with non-interpenetration starts its planes from (:meth:`solution`);
        on its own it says whether the contacts close on their pads at all, and where
        the hand then lies inside the object (``docs/make_hold_probe.py``).
        """
        self.check_object(obj)
        sel = self.selection(n_z, objective, Planes.FINAL if self.hold is not None else None)
        sel = Selection(sel.n_z, sel.objective, Planes.OFF, False)
        q0 = self.check_q0(q0)
        x0 = start.cold_start(self, obj, q0, planes=self.closing is None)
        return self._run(obj, q0, x0, sel, "cold", ())

    def _run(self, obj, q0, x0, sel: Selection, how: str, stages, stats=(), multipliers=None):
        """One IPOPT solve from x0; ``stages``/``stats``: those of the solves before it.

        ``multipliers``: (lam_g, lam_x) of the start, for a solve whose IPOPT options
        take them (the warm, central N-node stage); otherwise IPOPT makes its own.

        A stage without the planes solves the :attr:`closing` NLP where there is one
        (``SolverOptions.closing_nlp``); when that does not reach the verdict, the
        stage is solved again from the same start on the whole NLP (its rows of
        planes and forces relaxed), the closing run recorded as a stage: IPOPT's path
        differs between the two (its least-squares multiplier start and its linear
        systems see the relaxed rows), and on some starts only the whole NLP's path
        closes the grasp (measured: the Dex3 bottle and jar from their plan-chosen
        starts).
        """
        sol = self._solved(obj, q0, x0, sel, how, stages, stats, multipliers)
        if sol.result.converged or sel.planes is not Planes.OFF or self.closing is None:
            return sol
        own = own_stage(sol.result, stages, f"closing NLP (start: {how})")
        return self._solved(obj, q0, x0, sel, how, list(stages) + [own], sol.stats,
                            multipliers, whole=True)  # fmt: skip

    def _solved(self, obj, q0, x0, sel, how, stages, stats, multipliers, whole=False):
        """One IPOPT run of :meth:`_run` (``whole``: on the whole NLP without planes)."""
        p = self.parameters(obj, q0, sel.objective)
        # a start that already is a grasp (the spread 1-node one) needs no large
        # initial barrier parameter; "all" adds planes at nodes the 1-node grasp
        # knows nothing of, so it starts those like a cold start
        warm = how == "1 node" and sel.planes is not Planes.ALL
        planes = sel.planes is not Planes.OFF
        form = self.whole if whole else self.formulation(planes)
        xs = form.own(x0, form.x_index)
        b = self.solve_bounds(sel, xs, form)
        given = {}
        if multipliers is not None:
            given = {"lam_g0": form.own(multipliers[0], form.g_index),
                     "lam_x0": form.own(multipliers[1], form.x_index)}  # fmt: skip
        with self._pools["whole" if whole else planes, warm].checkout() as solver:
            t0 = time.perf_counter()
            sol = solver(x0=xs, p=p, lbx=b.lbx, ubx=b.ubx, lbg=b.lbg, ubg=b.ubg, **given)
            wall = time.perf_counter() - t0 + sum(st["solve_time_s"] for st in stages)
            ipopt_stats = solver.stats()
        # the unknowns the closing NLP has not keep their start (fixed there); its
        # multipliers are those of the whole NLP's rows and unknowns it has (0 elsewhere)
        x = form.whole(sol["x"], form.x_index, x0)
        g = np.array(sol["g"]).ravel()
        violation = np.maximum(b.lbg - g, 0) + np.maximum(g - b.ubg, 0)
        lam = (sol["lam_g"], sol["lam_x"])
        if form.x_index is not None:
            lam = (form.whole(lam[0], form.g_index, np.zeros(self.n_constraints)),
                   form.whole(lam[1], form.x_index, np.zeros(self.n_variables)))  # fmt: skip
        info = {
            "bounds": asdict(self.bounds),
            "solver": self.ipopt_options(planes, warm),
            "non_penetration": sel.planes.value,
            "start": how,
            "stages": list(stages),
        }
        result = self._result(obj, q0, x, p, sel, ipopt_stats, wall, violation, info)
        return Solution(result, tuple(stats) + (ipopt_stats,), lam)

    def residual_summary(self, total: np.ndarray) -> dict:
        """The final posture's residual off the synergies (``total``: each joint's sum of
        the nodes' residuals [rad], the hand's joint order): bound, values, largest."""
        k = int(np.argmax(np.abs(total)))
        free = residual_bound(self.bounds, 1, True, self.hand.joint_names) > 0
        return {"bound_rad": self.bounds.residual, "rad": np.asarray(total).tolist(),
                "max_rad": float(abs(total[k])), "max_joint": self.hand.joint_names[k],
                "joints": [n for n, f in zip(self.hand.joint_names, free, strict=True) if f],
                "patterns": list(self.bounds.residual_joints)}  # fmt: skip

    def _result(self, obj, q0, x, p, sel, stats, wall, violation, info) -> GraspResult:
        """The GraspResult of a solution x (the verdict by J1_TOL, J2_TOL, CONSTRAINT_TOL)."""
        ev = self.evaluate(x, p)
        J1, J2 = ev["J1"], ev["J2"]
        lay = self.x_layout
        traj = np.vstack([q0] + [x[b.slice] for b in lay.select("configuration")])
        amps = np.vstack([x[b.slice] for b in lay.select("increment")])
        wrist = np.vstack([x[b.slice] for b in lay.select("wrist")])
        worst = float(violation.max()) if len(violation) else 0.0
        uses_j2 = sel.objective is Objective.J1_J2
        converged = J1 <= J1_TOL and (not uses_j2 or abs(J2) <= J2_TOL) and worst <= CONSTRAINT_TOL
        prior = sum(st["iterations"] for st in info["stages"])
        if self.hold is not None:
            lam = np.vstack([x[b.slice] for b in lay.select("forces")])
            hold = contact_forces(lam, ev["cone_edges"], self.hold)
            hold.update(pad_angles(ev["pad_cosines"], self.pads))
            info = {**info, "grasp": self.grasp.value, "hold": hold}
        joints = amps if self.S is None else amps @ self.S.T
        if residual_blocks := lay.select("residual"):
            residual = np.vstack([x[b.slice] for b in residual_blocks])
            joints = joints + residual
            info = {**info, "residual": self.residual_summary(residual.sum(axis=0))}
        return GraspResult(
            hand=self.hand.name, urdf=str(self.hand.source), object=obj.to_dict(),
            contacts=self.contact_names, contact_links=self.contact_links,
            model=self.model_kind.value, n_z=sel.n_z, nodes=self.nodes,
            objective=sel.objective.value, status=stats.get("return_status", "unknown"),
            solver_success=bool(stats.get("success", False)), converged=bool(converged),
            iterations=int(stats.get("iter_count", -1)) + prior, solve_time=wall,
            build_time=self.build_time, J=J1 + J2 if uses_j2 else J1, J1=J1, J2=J2,
            constraint_violation=worst, q_final=traj[-1], trajectory=traj,
            wrist_increments=wrist,
            joint_increments=joints,
            synergy_amplitudes=None if self.S is None else amps[:, : sel.n_z],
            contact_coordinates=x[self.contact_slice].reshape(-1, 2),
            contact_points=ev["points"], contact_normals=ev["normals"], x=x, info=info,
        )  # fmt: skip


__all__ = [
    "CORE_FRACTION",
    "Formulation",
    "GraspProblem",
    "HoldOptions",
    "ReachBounds",
    "Solution",
    "ipopt_solver",
    "SolverOptions",
]
