"""ReachOCP: the reach as an optimal control problem, built from a kinematic GraspProblem.

The kinematic problem (:class:`~pingrasp.nlp.problem.GraspProblem`) closes the
grasp at the final node and says nothing of how the hand gets there.  The optimal
control problem keeps its blocks (coordination, contact points, region, planes) and
replaces the F_d chain by :class:`~pingrasp.nlp.blocks.dynamics.DynamicReach`
(states q, v, the torques as controls, the hand's inverse dynamics, implicit Euler,
zero final velocity), with the grasp closed as terminal rows
(:class:`~pingrasp.nlp.blocks.dynamics.TerminalGrasp`) and the effort as objective
(docs/formulation.md, "The reach as optimal control").

A solve starts (``DynamicsOptions.start``) from the kinematic problem's grasp,
retimed (:func:`~pingrasp.nlp.start.dynamic_start`), or cold.  The kinematic
problem's own start (1-node grasp, lift) is reused as it is.
"""

from __future__ import annotations

import threading
import time

import casadi as ca
import numpy as np

from ..exceptions import ScenarioError
from ..model.dynamics import SymbolicDynamics
from ..modes import Objective, Planes
from ..result import GraspResult
from . import start
from .blocks.base import Bounds, Construction, Selection
from .blocks.chain import ReachChain
from .blocks.dynamics import DynamicReach, TerminalContacts, TerminalGrasp
from .options import RESIDUAL_WITH_DYNAMICS, DynamicsOptions
from .problem import CONSTRAINT_TOL, J1_TOL, J2_TOL, GraspProblem, ipopt_solver

#: URDF effort limits at or above this [N m] are "none given" (Pinocchio reads a
#: missing limit as the largest double)
NO_LIMIT = 1e10
#: IPOPT's tolerances of an OCP solve (optimality of the effort; the grasp's rows are held
#: to 1e-10 by constr_viol_tol): measured on the tripod at N = 10 (full model), tol 1e-10
#: ran into 1000 iterations on the degenerate grasp rows' multipliers, 1e-8 took 257 and
#: 1e-6 157, to the same effort (4 digits) and a converged grasp
OCP_TOL = 1e-6
#: half-width of the box about the start of every free separating plane's unknowns [-, m]
PLANE_BOX = 1.0
OCP_ACCEPTABLE_TOL = 1e-4


def torque_limits(hand, default: float) -> np.ndarray:
    """|tau_j| bound [N m] of every joint (v order): the URDF's effort limit, else ``default``."""
    lim = np.array(hand.model.effortLimit[6:], dtype=float)
    missing = ~np.isfinite(lim) | (lim <= 0) | (lim >= NO_LIMIT)
    lim[missing] = default
    return lim


class ReachOCP:
    """The optimal control problem of one kinematic problem's structure (see the module)."""

    def __init__(self, kinematic: GraspProblem, dynamics: DynamicsOptions | None = None):
        t0 = time.perf_counter()
        if kinematic.hold is not None:
            raise ScenarioError("dynamics = true is not available with grasp 'hold' (yet)")
        if kinematic.S is not None and kinematic.bounds.residual > 0:
            raise ScenarioError(RESIDUAL_WITH_DYNAMICS)
        if kinematic.nodes < 2:
            raise ScenarioError(
                f"dynamics needs nodes >= 2 (the last node is at rest), got {kinematic.nodes}"
            )
        self.kinematic = kinematic
        self.dynamics = dynamics or DynamicsOptions()
        if self.dynamics.rows == "forward" and kinematic.S is not None:
            raise ScenarioError(
                "dynamics rows 'forward' are for the full model only (a synergy model's "
                "forward dynamics would couple the amplitudes beyond n_z): use 'inverse'"
            )
        k = kinematic
        self.hand, self.kin, self.surfaces, self.S = k.hand, k.kin, k.surfaces, k.S
        self.separation, self.hold, self.pads = k.separation, None, None
        self.contact_links, self.contact_names = k.contact_links, k.contact_names
        self.nodes, self.object_type, self.options = k.nodes, k.object_type, k.options
        self.synergies, self.model_kind, self.n_a = k.synergies, k.model_kind, k.n_a
        self.dt = self.dynamics.duration / self.nodes
        self.dyn = SymbolicDynamics(self.hand.model, self.kin)
        self.torque_limit = torque_limits(self.hand, self.dynamics.torque_limit)
        self.blocks = self.default_blocks()
        self._build()
        self._solvers: dict[bool, ca.Function] = {}
        self._lock = threading.Lock()
        self.build_time = time.perf_counter() - t0

    def default_blocks(self) -> tuple:
        """DynamicReach, the kinematic problem's blocks but its chain, TerminalGrasp."""
        o, dt = self.dynamics, self.dt
        w_step = np.r_[np.full(3, o.translation_speed * dt), np.full(3, o.rotation_speed * dt)]
        a_step = (o.joint_speed if self.S is None else o.synergy_speed) * dt
        q_lo, q_hi = self.kinematic.configuration_bounds
        reach = DynamicReach(self.S, self.n_a, self.dyn, dt, w_step, a_step, q_lo, q_hi,
                             self.torque_limit, o)  # fmt: skip
        rest = [b for b in self.kinematic.blocks if not isinstance(b, ReachChain)]
        if self.dynamics.terminal == "contacts":
            closed = TerminalContacts()
        else:
            closed = TerminalGrasp(J1_TOL / 10, J2_TOL / 10, self.options.closure_length)
        return (reach, *rest, closed)

    def _build(self) -> None:
        nq, n_obj = self.hand.model.nq, self.object_type.n_params()
        P = ca.SX.sym("p", n_obj + nq)
        c = Construction(self.hand, self.kin, self.object_type, self.nodes,
                         P[:n_obj], P[n_obj:], {})  # fmt: skip
        xs, gs = c.assemble(self.blocks)
        x, self._lbx, self._ubx, self.x_layout = xs
        g, self._lbg, self._ubg, self.g_layout = gs
        self._nlp = {"x": x, "p": P, "f": c.terms["effort"], "g": g}
        torques = ca.horzcat(*[c.outputs[f"joint_torques_{n}"] for n in range(1, self.nodes + 1)])
        self._evaluate = ca.Function(
            "evaluate", [x, P], [c.terms["J1"], c.terms["J2"], ca.horzcat(*c.points),
                                 ca.horzcat(*c.normals), c.terms["effort"], torques],
        )  # fmt: skip

    @property
    def n_variables(self) -> int:
        return self.x_layout.size

    @property
    def n_constraints(self) -> int:
        return self.g_layout.size

    def evaluate(self, x, p) -> dict:
        """J1 [m^2], J2, contact points and normals (k, 3), effort [s], joint torques (N, n_j)."""
        J1, J2, pts, nrm, effort, tau = (np.array(v) for v in self._evaluate(x, p))
        return {"J1": float(J1.item()), "J2": float(J2.item()), "points": pts.T,
                "normals": nrm.T, "effort": float(effort.item()), "torques": tau.T}  # fmt: skip

    def parameters(self, obj, q0) -> np.ndarray:
        return np.concatenate([obj.params(), q0])

    def solve_bounds(self, sel, x0) -> Bounds:
        """Each block's selection, then the free separating planes [n; b] boxed to
        PLANE_BOX about the start (they are unbounded in the kinematic problem; here
        IPOPT's restoration phase took a step of 2e6 in them on the tripod, full model,
        N = 10, and stalled)."""
        bounds = Bounds(self._lbx.copy(), self._ubx.copy(), self._lbg.copy(), self._ubg.copy())
        for block in self.blocks:
            block.select(sel, bounds, self.x_layout, self.g_layout, x0)
        for b in self.x_layout.select("plane"):
            s = b.slice
            free = bounds.lbx[s] < bounds.ubx[s]
            lo, hi = bounds.lbx[s], bounds.ubx[s]
            lo[free] = np.maximum(lo[free], x0[s][free] - PLANE_BOX)
            hi[free] = np.minimum(hi[free], x0[s][free] + PLANE_BOX)
        return bounds

    def ipopt_options(self) -> dict:
        """IPOPT's options: the kinematic problem's (tolerances: OCP_TOL) with a
        small initial barrier parameter (the start is feasible, and the grasp rows'
        slacks are 1e-12 wide, which a large barrier parameter pushes apart with a huge
        step), IPOPT's adaptive barrier update (measured: the monotone one from 1e-9
        stalled on the tripod at N = 10, 1000 iterations; adaptive: 185), unrelaxed
        bounds and a row tolerance of 1e-10 (see
        :class:`~pingrasp.nlp.blocks.dynamics.TerminalGrasp`)."""
        opts = self.options.ipopt(planes=True, warm=True)
        opts.update(tol=OCP_TOL, acceptable_tol=OCP_ACCEPTABLE_TOL, bound_relax_factor=0.0,
                    mu_strategy="adaptive", constr_viol_tol=1e-10,
                    acceptable_constr_viol_tol=1e-10)  # fmt: skip
        opts.update(self.options.extra)
        return opts

    def _solver(self, planes: bool) -> ca.Function:
        if planes not in self._solvers:
            self._solvers[planes] = ipopt_solver("reach_ocp", self._nlp, self.ipopt_options())
        return self._solvers[planes]

    # -- solving ----------------------------------------------------------------------------
    def solve(self, obj, q0, x0=None, *, n_z=None, objective=None,
              non_penetration=None) -> GraspResult:  # fmt: skip
        """Solve for one object and q_0; ``objective`` is accepted for the Solver's call
        and must be the kinematic one's (J1 + J2: it starts the OCP)."""
        self.kinematic.check_object(obj)
        sel = self.kinematic.selection(n_z, Objective.J1_J2, non_penetration)
        q0 = self.kinematic.check_q0(q0)
        stages, how = [], "given"
        if x0 is None and self.dynamics.start == "kinematic":
            kin = self.kinematic.solve(obj, q0, n_z=sel.n_z, objective=Objective.J1_J2,
                                       non_penetration=sel.planes)  # fmt: skip
            stages.append(dict(kin.summary(), stage="kinematic"))
            x0, how = (
                start.dynamic_start(self, kin.x, self.kinematic.x_layout, obj, q0, sel),
                "kinematic",
            )
        elif x0 is None:
            cold = self.kinematic.initial_guess(obj, q0)
            x0 = start.dynamic_start(self, cold, self.kinematic.x_layout, obj, q0, sel, False)
            how = "cold"
        else:
            x0 = np.asarray(x0, dtype=float).ravel()
            if x0.shape != (self.n_variables,):
                raise ScenarioError(f"x0 must have {self.n_variables} entries, got {x0.shape}")
        result = self._run(obj, q0, x0, sel, how, stages)
        if result.converged or sel.planes is Planes.OFF or how == "given":
            return result
        stages.append(dict(result.summary(), stage="OCP with planes, failed",
                           iterations=result.info["ocp_iterations"],
                           solve_time_s=result.info["ocp_solve_time"]))  # fmt: skip
        x0 = self._without_planes(obj, q0, x0, sel, stages)
        return self._run(obj, q0, x0, sel, how, stages)

    def _without_planes(self, obj, q0, x0, sel, stages: list) -> np.ndarray:
        """The fallback of a solve with planes that failed: the OCP without the planes
        (a stage of ``stages``; the planes keep the start's values), whose solution
        starts the solve with them.  Measured, planes at the final node (tripod):
        full model, N = 10: one stage 815 iterations (29 s), two stages 259 (7 s);
        synergy n_z = 5: one stage 96 iterations at N = 10 and converged at N = 5,
        two stages ran into 1000 at N = 5.  Placing the planes along the first
        stage's reach (start.guess_planes) took 295 iterations instead of 259."""
        free = Selection(sel.n_z, sel.objective, Planes.OFF, False)
        first = self._run(obj, q0, x0, free, "without planes", [])
        stages.append(dict(first.summary(), stage="OCP without planes",
                           iterations=first.info["ocp_iterations"],
                           solve_time_s=first.info["ocp_solve_time"]))  # fmt: skip
        return first.x.copy()

    def _run(self, obj, q0, x0, sel, how: str, stages: list) -> GraspResult:
        p = self.parameters(obj, q0)
        b = self.solve_bounds(sel, x0)
        with self._lock:
            solver = self._solver(sel.planes is not Planes.OFF)
            t0 = time.perf_counter()
            sol = solver(x0=x0, p=p, lbx=b.lbx, ubx=b.ubx, lbg=b.lbg, ubg=b.ubg)
            wall = time.perf_counter() - t0
            stats = solver.stats()
        x, g = np.array(sol["x"]).ravel(), np.array(sol["g"]).ravel()
        violation = np.maximum(b.lbg - g, 0) + np.maximum(g - b.ubg, 0)
        info = {"non_penetration": sel.planes.value, "start": how, "stages": stages,
                "solver": self.ipopt_options(),
                "ocp_iterations": int(stats.get("iter_count", -1)),
                "ocp_solve_time": wall}  # fmt: skip
        return self._result(obj, q0, x, p, sel, stats, wall, violation, info)

    def _result(self, obj, q0, x, p, sel, stats, wall, violation, info) -> GraspResult:
        ev = self.evaluate(x, p)
        lay, N = self.x_layout, self.nodes
        traj = np.vstack([q0] + [x[b.slice] for b in lay.select("configuration")])
        amps = np.vstack([x[b.slice] for b in lay.select("increment")])
        wrist = np.vstack([x[b.slice] for b in lay.select("wrist")])
        joints = amps if self.S is None else amps @ self.S.T
        velocities = np.vstack([np.zeros(self.hand.model.nv), np.hstack([wrist, joints]) / self.dt])
        worst = float(violation.max()) if len(violation) else 0.0
        J1, J2 = ev["J1"], ev["J2"]
        converged = J1 <= J1_TOL and abs(J2) <= J2_TOL and worst <= CONSTRAINT_TOL
        info["dynamics"] = {"duration_s": self.dynamics.duration, "dt_s": self.dt,
                            "effort": ev["effort"],
                            "transcription": "implicit Euler, inverse dynamics",
                            "max_torque_Nm": float(np.abs(ev["torques"]).max())}  # fmt: skip
        stages = info["stages"]
        prior = sum(st["iterations"] for st in stages)
        return GraspResult(
            hand=self.hand.name, urdf=str(self.hand.urdf_path), object=obj.to_dict(),
            contacts=self.contact_names, contact_links=self.contact_links,
            model=self.model_kind.value, n_z=sel.n_z, nodes=N, objective="effort",
            status=stats.get("return_status", "unknown"),
            solver_success=bool(stats.get("success", False)), converged=bool(converged),
            iterations=int(stats.get("iter_count", -1)) + prior,
            solve_time=wall + sum(st["solve_time_s"] for st in stages),
            build_time=self.build_time, J=J1 + J2, J1=J1, J2=J2, constraint_violation=worst,
            q_final=traj[-1], trajectory=traj, wrist_increments=wrist, joint_increments=joints,
            synergy_amplitudes=None if self.S is None else amps[:, : sel.n_z],
            contact_coordinates=x[lay.slice("contacts")].reshape(-1, 2),
            contact_points=ev["points"], contact_normals=ev["normals"], x=x, info=info,
            times=self.dt * np.arange(N + 1), velocities=velocities, torques=ev["torques"],
        )  # fmt: skip


__all__ = ["NO_LIMIT", "ReachOCP", "torque_limits"]
