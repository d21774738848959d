"""The settings of the grasp NLP: the reach's increment bounds and IPOPT's options."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..exceptions import ScenarioError
from ..modes import whole_number

# IPOPT's barrier parameter, and its push of the start into the interior, for an N-node
# stage without planes that starts at a KKT point (SolverOptions.warm_central)
CENTRAL_MU_INIT = 1e-16


#: why a residual off the synergies and the optimal control problem do not go together
RESIDUAL_WITH_DYNAMICS = (
    "dynamics = true is not available with [bounds] residual > 0 (yet): the optimal "
    "control problem drives the joints by the synergies alone"
)


@dataclass
class ReachBounds:
    """Bounds of the per-node increments, as totals over the N nodes (per node: total / N).

    translation [m] and rotation [rad] per wrist component, ``synergy`` per
    synergy amplitude, ``joint`` [rad] per joint increment of the full model.

    ``residual`` [rad]: how far each joint of the synergy model's final posture may lie
    off the n_z synergies, in total over the nodes (0, the default: on them, the
    paper's model q = q_m + S z).  With ``residual`` r > 0 every node's joint increment
    is S z_n + r_n with |r_n| <= r / N per joint (the hold probe measures which r each
    hold row needs, docs/results/hold/residual.md); the full model has no residual.
    ``residual_joints``: the joints that residual is allowed on, as names or shell
    patterns of the hand's joints (``["thumb_*"]``: the thumb off the synergies, the
    fingers on them; empty, the default: every joint).
    """

    translation: float = 0.4
    rotation: float = 3.0
    synergy: float = 4.0
    joint: float = math.pi
    residual: float = 0.0
    residual_joints: tuple[str, ...] = ()

    #: the settings that may be 0 (every other one must be positive)
    NONNEGATIVE = ("residual",)

    def __post_init__(self) -> None:
        names = self.residual_joints
        if (
            isinstance(names, str)
            or not isinstance(names, (list, tuple))
            or not all(isinstance(n, str) and n for n in names)
        ):
            raise ScenarioError(
                f"[bounds] residual_joints must be a list of joint names or patterns, got {names!r}"
            )
        self.residual_joints = tuple(names)
        r = self.residual
        if names and (isinstance(r, bool) or not isinstance(r, (int, float)) or not r > 0):
            raise ScenarioError(
                "[bounds] residual_joints names the joints a residual is allowed on, but "
                f"residual is {self.residual!r}: give residual > 0 (rad)"
            )


@dataclass
class HoldOptions:
    """What a hold grasp must resist (``grasp = "hold"``; scenario section ``[hold]``).

    ``mu``: Coulomb friction coefficient [-] of the contacts; ``edges``: the edges of
    each linearised friction cone; ``mass`` [kg] and ``gravity`` [m/s^2]: the object's
    weight W = mass * gravity [N], the disturbance force along +-x, +-y, +-z, and
    W * L [N m] the disturbance torque about each axis through the object's centre (L
    its characteristic length, the grasp analysis's); ``max_force`` [N]: the bound on
    the sum of the contacts' normal forces that resists each disturbance (10 N: the grip
    the physics check squeezes with, ``pingrasp.sim.forces.F_GRIP``, so that the forces
    a hold grasp counts on are forces the simulated hand applies; with 20 N the
    synthesis kept grasps that need twice the simulated grip, and 3 of 10 capsule
    grasps held in MuJoCo against 8 of 10 with 10 N); ``max_iter``:
    IPOPT's iterations per stage of a hold solve (converged hold grasps of the committed
    sweep take at most a few hundred over all stages; a failing one ran into
    SolverOptions.max_iter (1000) in each of its up to six stages); ``acceptable_iter``:
    IPOPT's consecutive iterations at ``acceptable_tol`` before it stops there (its
    default, 15, spent 15 to 35 iterations of a hold stage at a grasp already found:
    the planes' tol = 1e-14 is below what the forces' rows reach).  In the
    analysis's normalised wrench space (unit total normal force, torques over L) the
    twelve disturbances are +-W / max_force along each axis, so that the grasp's
    Ferrari-Canny epsilon L1 is at least W / max_force / sqrt(6) (0.0408 with the
    defaults; docs/formulation.md, "Hold").
    """

    mu: float = 0.5
    edges: int = 8
    mass: float = 0.1
    gravity: float = 10.0
    max_force: float = 10.0
    max_iter: int = 300
    acceptable_iter: int = 2

    def __post_init__(self) -> None:
        for name in ("mu", "mass", "gravity", "max_force"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ScenarioError(f"[hold] {name} must be a number, got {v!r}")
            if v <= 0:
                raise ScenarioError(f"[hold] {name} must be > 0, got {v!r}")
            setattr(self, name, float(v))
        self.edges = whole_number(self.edges, "[hold] edges", 3, 64)
        self.max_iter = whole_number(self.max_iter, "[hold] max_iter", 1)
        self.acceptable_iter = whole_number(self.acceptable_iter, "[hold] acceptable_iter", 0)
        if self.weight >= self.max_force:
            raise ScenarioError(
                f"[hold] the object's weight {self.weight:g} N (mass {self.mass:g} kg x "
                f"gravity {self.gravity:g} m/s^2) must be below max_force {self.max_force:g} N"
            )

    @property
    def weight(self) -> float:
        """The object's weight [N]: the disturbance force."""
        return self.mass * self.gravity

    @property
    def margin(self) -> float:
        """The disturbances' size in the normalised wrench space: weight / max_force [-]."""
        return self.weight / self.max_force

    @property
    def epsilon_bound(self) -> float:
        """The Ferrari-Canny epsilon L1 a hold grasp has by construction: margin / sqrt(6)
        [-] (the ball inside the cross-polytope of the twelve disturbances)."""
        return self.margin / math.sqrt(6.0)

    @property
    def inset_mu(self) -> float:
        """The friction coefficient of the NLP's cones: mu cos(pi / edges).

        The NLP's cone edges turn with the contact's own tangent basis, the analysis's
        with another (any polygon of ``edges`` edges inscribed in the circle of radius
        mu contains the circle of radius mu cos(pi / edges)): the inset cone lies inside
        every rotation of the analysis's, so a hold grasp is in force closure by the
        analysis too.
        """
        return self.mu * math.cos(math.pi / self.edges)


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
    the N nodes (see :meth:`pingrasp.nlp.problem.GraspProblem.solution`);
    ``warm_mu_init`` is IPOPT's initial barrier parameter for a solve from such a start with planes.
    Without planes (``warm_central``) the start also carries the 1-node
    solve's multipliers over (:func:`pingrasp.nlp.start.lift_multipliers`), which
    makes it a KKT point of the N-node problem to the 1-node solve's accuracy,
    and IPOPT takes it as given (mu = 1e-16, no push into the interior): it
    stops without an iteration.  ``closure_length`` [m]: the unit of length of J1
    in the objective J1 + J2 (see :mod:`pingrasp.nlp.problem`).  In metres J1's
    curvature (~1 per m^2 of contact gap) is three orders below J2's (~1 / r^2
    for a contact point moving on an object of radius r), and IPOPT's Hessian
    regularisation, set by J2, damps the closing steps; 0.06 m is a finger's
    lever arm between a joint and its contact (docs/benchmarks.md,
    "Optimisations", measures it); for a hand of another size, scale it with
    the hand.  ``compile``: IPOPT evaluates the NLP's derivatives as compiled C, the
    same numbers faster, after a compile of tens of seconds the first time a machine
    builds an NLP (:mod:`pingrasp.nlp.compiled`; needs a C compiler).
    ``closing_nlp``: a stage without planes (the first stage of a cold start with
    non-interpenetration, and of a hold grasp) solves an NLP without the planes' and
    the forces' unknowns and rows instead of the whole one with them switched off:
    faster, on another IPOPT path (other grasps; docs/formulation.md, "The closing
    NLP", measures both).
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
    compile: bool = False
    closing_nlp: bool = False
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
            # the estimate helped; docs/benchmarks.md, "Optimisations")
            opts["mu_init"] = self.warm_mu_init
            if not planes:
                opts["constr_mult_init_max"] = 0.0
            if not planes and self.warm_central:
                # the start is a KKT point: the 1-node grasp with its multipliers carried
                # over (pingrasp.nlp.start.lift_multipliers); IPOPT takes it as given (tiny mu,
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


@dataclass
class DynamicsOptions:
    """The reach as optimal control (issue 18; docs/formulation.md, "The reach as optimal
    control"): scenario keys ``dynamics = true`` and ``duration``.

    ``duration`` T [s] of the reach, dt = T / N; the effort is

        E = sum_n dt (|tau_n / torque_scale|^2 + |a_w,n / wrist_scale|^2
                      + |wrist_length alpha_w,n / wrist_scale|^2)   [s]

    with tau_n the joint torques [N m] (full model: the controls; synergy model:
    S tau_z), a_w, alpha_w the wrist's linear [m/s^2] and angular [rad/s^2]
    acceleration (its own control, in the wrist frame).  ``torque_limit`` [N m]:
    the bound |tau_j| of every joint whose URDF gives no effort limit (the hands'
    URDFs give 10 N m).  ``start``: "kinematic" (solve the kinematic problem, retime
    its reach to the minimum-jerk profile, torques by inverse dynamics) or "cold"
    (the kinematic problem's cold start: no motion, gravity torques).
    ``translation_speed`` [m/s], ``rotation_speed`` [rad/s], ``joint_speed``
    [rad/s] and ``synergy_speed`` [1/s]: the velocity bounds (per component).
    ``terminal``: how the grasp is closed at the final node, "bounds" (rows J1 <= J1_TOL
    / 10, J2 <= J2_TOL / 10: :class:`~pingrasp.nlp.blocks.dynamics.TerminalGrasp`) or
    "contacts" (a gap and a facing row per contact:
    :class:`~pingrasp.nlp.blocks.dynamics.TerminalContacts`); docs/formulation.md has
    the measurements of both.
    ``rows``: the dynamics rows of the transcription, "inverse" (RNEA_j - tau = 0) or
    "forward" (dot r_j = M_jj^-1 (tau - h_j), full model only).
    ``wrist_scale`` 0.1 m/s^2 weighs the wrist's path more than 1 m/s^2 did, and the
    tripod's full OCP at N = 10 solved in half the time (11 s instead of 22 s, 979 and
    937 iterations at the tolerances then; docs/formulation.md).
    """

    duration: float = 0.8
    torque_scale: float = 0.01
    wrist_scale: float = 0.1
    wrist_length: float = 0.1
    joint_acceleration_scale: float | None = None
    torque_limit: float = 5.0
    translation_speed: float = 2.0
    rotation_speed: float = 20.0
    joint_speed: float = 20.0
    synergy_speed: float = 40.0
    start: str = "kinematic"
    terminal: str = "bounds"
    rows: str = "inverse"

    def __post_init__(self) -> None:
        names = ("duration", "torque_scale", "wrist_scale", "wrist_length", "torque_limit",
                 "translation_speed", "rotation_speed", "joint_speed", "synergy_speed")  # fmt: skip
        for name in names:
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            if not ok or v <= 0:
                raise ScenarioError(f"dynamics {name} must be a positive number, got {v!r}")
            setattr(self, name, float(v))
        a = self.joint_acceleration_scale
        if a is not None:
            ok = isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a)
            if not ok or a <= 0:
                raise ScenarioError(
                    f"dynamics joint_acceleration_scale must be a positive number, got {a!r}"
                )
            self.joint_acceleration_scale = float(a)
        if self.start not in ("kinematic", "cold"):
            raise ScenarioError(f"dynamics start must be 'kinematic' or 'cold', got {self.start!r}")
        if self.rows not in ("inverse", "forward"):
            raise ScenarioError(f"dynamics rows must be 'inverse' or 'forward', got {self.rows!r}")
        if self.terminal not in ("bounds", "contacts"):
            raise ScenarioError(
                f"dynamics terminal must be 'bounds' or 'contacts', got {self.terminal!r}"
            )
