"""Solver: solves scenarios, building each NLP once per structure; ``solve()`` for one grasp.

A :class:`Solver` keeps the hands, the synergy matrices and the NLPs
(:class:`~pingrasp.nlp.problem.GraspProblem`) it has loaded or built, so that a
sweep of one grasp (n_z = 15 ... 1, both objectives) builds its NLP once.  Every
solve is checked with coal (:func:`~pingrasp.analysis.verify.verify_grasp`) and
returned complete: the result carries coal's verification and the scenario's
settings (``info["scenario"]``).  The synergy matrix a scenario reads is
:meth:`Scenario.synergy_source <pingrasp.study.scenario.Scenario.synergy_source>`,
the one resolution of every entry point.

The verdict (defined here, in :func:`verified`, and nowhere else)
-----------------------------------------------------------------
A result from the :class:`Solver` has ``converged`` = the NLP's verdict (J1 <= 1e-12
m^2, for J1 + J2 also |J2| <= 1e-10, every constraint held to 1e-8) AND, when
non-interpenetration is on (``non_penetration`` "final" or "all"), coal's check of
the final posture: no hand link deeper in the object than
:data:`COAL_PENETRATION_TOL`, no contact link farther from it than
:data:`COAL_GAP_TOL` (plus, for a contact whose NLP surface is fitted to its mesh, the
fit's ``gap_allowance``), every link measured.  With non-interpenetration off (the
paper's problem, whose digits may sink in) ``converged`` is the NLP's verdict and
coal's distances are reported, not judged.  ``info`` says how the verdict was made:

* ``info["nlp_converged"]``: the NLP's verdict alone;
* ``info["coal_check"]``: ``applied`` (constraints on), ``passed`` (None when not
  applied), the two tolerances [m] and ``failures``, one sentence each;
* ``info["unconstrained_links"]`` (constraints on): the links with collision
  geometry that no separating plane keeps out of the object (meshes:
  :func:`~pingrasp.nlp.blocks.planes.skipped_shapes`); coal still measures them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..analysis.grasp import analyse_result
from ..analysis.pads import PAD_TOLERANCE_DEG, pad_angles
from ..analysis.verify import verify_grasp
from ..model.hand import Hand
from ..model.objects import GraspObject
from ..modes import HandModel, Planes
from ..nlp.blocks.planes import PENETRATION_TOLERANCE
from ..nlp.ocp import ReachOCP
from ..nlp.options import DynamicsOptions
from ..nlp.problem import GraspProblem
from ..result import GraspResult
from ..synergies import MappedSynergies
from .approach import approach_wrist
from .cache import ProblemCache
from .scenario import Scenario

#: Deepest penetration [m] coal may find in a grasp solved with non-interpenetration on.
#: The planes let a shape overlap the object by PENETRATION_TOLERANCE (1e-6 m) and bound
#: cylinders by capsules; ten times that is a disagreement between the NLP and coal.
COAL_PENETRATION_TOL = 10 * PENETRATION_TOLERANCE
#: Largest gap [m] coal may find between a contact link and the object (constraints on).
#: J1 <= 1e-12 m^2 puts every contact point within 1e-6 m of the object; coal's
#: distance of the link's own shape agrees with it to far less (the committed sweeps:
#: at most 2.1e-7 m), so a gap above 1e-5 m says the contact is open.
COAL_GAP_TOL = 1e-5


def coal_check(verification: dict, applied: bool) -> dict:
    """Whether coal's ``verification`` passes the constrained grasp's tolerances.

    ``applied`` False (non-interpenetration off): nothing is judged, ``passed`` is None.
    """
    # an object whose coal shape is not the NLP's surface (a mesh) widens both tolerances
    surface = float(verification.get("surface_tolerance_m") or 0.0)
    pen_tol, gap_tol = max(COAL_PENETRATION_TOL, surface), max(COAL_GAP_TOL, surface)
    out = {"applied": bool(applied), "passed": None, "penetration_tol_m": pen_tol,
           "gap_tol_m": gap_tol, "failures": []}  # fmt: skip
    if not applied:
        return out
    failures = out["failures"]
    pen = verification.get("max_penetration")
    if pen is not None and pen > pen_tol:
        failures.append(
            f"penetration {pen:.3e} m > {pen_tol:g} m "
            f"(deepest: {verification.get('min_distance_link')})"
        )
    gap = verification.get("max_contact_distance")
    allow = verification.get("gap_allowance") or {}  # fitted mesh surfaces: their cap gap
    gaps = verification.get("contact_gaps", {})
    opened = sorted(k for k, d in gaps.items() if d > gap_tol + allow.get(k, 0.0))
    if gap is not None and opened:
        extra = f" + the fitted surfaces' allowance {allow}" if allow else ""
        failures.append(f"contact gap {gap:.3e} m > {gap_tol:g} m{extra} ({', '.join(opened)})")
    unmeasured = verification.get("unmeasured_links") or []
    if unmeasured or pen is None:
        failures.append(f"coal could not measure {', '.join(unmeasured) or 'any link'}")
    out["passed"] = not failures
    return out


def hold_check(result: GraspResult, hold, hand: Hand) -> dict:
    """Whether a hold grasp is what its construction promises, by independent analysis.

    The grasp analysis (:func:`~pingrasp.analysis.grasp.analyse_result`, at the hold's
    mu and edges) must find force closure with epsilon L1 >= margin / sqrt(6) (the
    ball inside the cross-polytope of the twelve disturbances,
    :mod:`pingrasp.nlp.blocks.hold`), and every contact normal must lie in its pad,
    measured from the result's surface coordinates on ``hand``'s surfaces
    (:func:`~pingrasp.analysis.pads.pad_angles`), not from the NLP's own expressions.
    """
    q = analyse_result(result, mu=hold.mu, m=hold.edges, compute_linf=False)
    bound = hold.epsilon_bound
    failures = []
    if not q["force_closure"]:
        failures.append("the grasp analysis finds no force closure")
    elif q["epsilon_l1"] < bound * (1 - 1e-6):
        failures.append(f"epsilon L1 {q['epsilon_l1']:.4g} < {bound:.4g} (margin / sqrt(6))")
    pads = pad_angles(hand, result.contact_links, result.contact_coordinates)
    for link in result.contact_links:
        angle, half = pads["angles_deg"][link], pads["half_angles_deg"][link]
        if angle is None:
            failures.append(f"{link} has no pad")
        elif angle > half + PAD_TOLERANCE_DEG:
            failures.append(f"{link}'s contact is {angle:.1f} deg from its pad (> {half:g})")
    return {"passed": not failures, "force_closure": bool(q["force_closure"]),
            "epsilon_l1": q["epsilon_l1"], "epsilon_l1_bound": bound, "mu": hold.mu,
            "edges": hold.edges, "failures": failures}  # fmt: skip


def verified(prob: GraspProblem, result: GraspResult, obj: GraspObject, **info) -> GraspResult:
    """``result`` checked with coal, with the verdict of the module docstring; ``info``
    is added to the result's ``info``.  A hold grasp is also checked by the grasp
    analysis (:func:`hold_check`, ``info["hold_check"]``)."""
    verification = verify_grasp(
        prob.hand, result.q_final, obj, prob.contact_links, prob.contact_names
    )
    planes = Planes.parse(result.info.get("non_penetration", Planes.OFF))
    check = coal_check(verification, planes is not Planes.OFF)
    extra = {"nlp_converged": bool(result.converged), "coal_check": check}
    if check["applied"]:
        sep = prob.separation
        extra["unconstrained_links"] = [] if sep is None else list(sep.unconstrained_links)
    converged = bool(result.converged) and check["passed"] is not False
    if prob.hold is not None:
        extra["hold_check"] = hold_check(result, prob.hold, prob.hand)
        converged = converged and extra["hold_check"]["passed"]
    return dataclasses.replace(
        result, converged=converged, verification=verification,
        info={**result.info, **extra, **info},
    )  # fmt: skip


class Solver:
    """Solves scenarios, reusing one NLP per structure (hand, object type, contacts, model,
    synergy matrix, N, planes, bounds, IPOPT settings).

    Hands and synergy matrices are loaded once per source as well.  This is what the
    command line, the sweep and the examples use.  n_z, the objective, the object's
    pose and size and the start are solve-time choices: they do not rebuild.
    """

    def __init__(self) -> None:
        self._hands: dict[tuple, Hand] = {}
        self._synergies: dict[tuple, MappedSynergies] = {}
        self.problems = ProblemCache()
        self._ocps: dict[tuple, ReachOCP] = {}

    def hand(self, sc: Scenario) -> Hand:
        """The scenario's hand, loaded on first use."""
        key = (str(sc.hand), str(sc.spec))
        if key not in self._hands:
            self._hands[key] = sc.load_hand()
        return self._hands[key]

    def synergies(self, sc: Scenario, hand: Hand | None = None) -> MappedSynergies | None:
        """The scenario's synergy matrix mapped onto its hand (None for the full model).

        Keyed by the file :meth:`Scenario.synergy_source` resolves now (the
        environment may have changed since the last call).
        """
        if sc.model is HandModel.FULL:
            return None
        hand = self.hand(sc) if hand is None else hand
        key = (str(sc.hand), str(sc.spec), str(sc.synergy_source(hand)))
        if key not in self._synergies:
            self._synergies[key] = sc.load_synergies(hand)
        return self._synergies[key]

    def problem(self, sc: Scenario) -> GraspProblem:
        """The NLP of the scenario's structure, built on first use.

        n_z, the objective and whether the planes are on are solve-time choices,
        so one NLP serves a whole synergy sweep of a grasp.
        """
        hand = self.hand(sc)
        syn = self.synergies(sc, hand)
        return self.problems.problem(
            hand, sc.object.shape_type, sc.contacts, synergies=syn,
            synergy_source="" if syn is None else syn.basis.source, n_z=sc.n_z,
            nodes=sc.nodes, objective=sc.objective, bounds=sc.bounds, options=sc.solver,
            non_penetration=sc.non_penetration, grasp=sc.grasp, hold=sc.hold,
        )  # fmt: skip

    def ocp(self, sc: Scenario) -> ReachOCP:
        """The optimal control problem of a ``dynamics = true`` scenario, built on first use
        (one per kinematic problem and duration)."""
        kinematic = self.problem(sc)
        key = (id(kinematic), sc.duration)
        if key not in self._ocps:
            self._ocps[key] = ReachOCP(kinematic, DynamicsOptions(duration=sc.duration))
        return self._ocps[key]

    def solve(self, sc: Scenario, x0: np.ndarray | None = None) -> GraspResult:
        """Solve one scenario; the result carries coal's check, the verdict of the module
        docstring and the scenario's settings.  ``dynamics = true``: the reach as optimal
        control (:class:`~pingrasp.nlp.ocp.ReachOCP`), verified the same way."""
        prob = self.ocp(sc) if sc.dynamics else self.problem(sc)
        obj = sc.make_object()
        q0 = sc.initial_configuration(prob.hand, prob.synergies)
        result = prob.solve(
            obj, q0, x0=x0, n_z=sc.n_z, objective=sc.objective, non_penetration=sc.non_penetration
        )
        return verified(prob, result, obj, scenario=sc.to_dict())

    def start_configuration(self, sc: Scenario, start) -> np.ndarray:
        """q_0 of ``sc`` from a plan's ``start``: its posture, the wrist placed along its
        approach, roll and stand-off (:func:`~pingrasp.study.approach.approach_wrist`)."""
        hand = self.problem(sc).hand
        wrist = approach_wrist(hand, start.posture, sc.contacts, sc.make_object(),
                               start.approach, start.roll, start.standoff)  # fmt: skip
        return hand.configuration(start.posture, wrist)

    def solve_from(self, sc: Scenario, start, **info) -> GraspResult:
        """Solve ``sc`` from another start than its own: ``start`` (a plan's
        :class:`~pingrasp.study.plan.sampling.Start`: approach, roll, standoff, posture)
        places the wrist along its approach (:func:`~pingrasp.study.approach.approach_wrist`)
        with its posture; verified as :meth:`solve`; ``info`` goes into the result's info."""
        prob = self.problem(sc)
        obj = sc.make_object()
        q0 = self.start_configuration(sc, start)
        result = prob.solve(obj, q0, n_z=sc.n_z, objective=sc.objective,
                            non_penetration=sc.non_penetration)  # fmt: skip
        return verified(prob, result, obj, scenario=sc.to_dict(), **info)


def solve(scenario: str | Path | Scenario, **overrides) -> GraspResult:
    """One grasp: ``solve("tripod", n_z=5)``; see :class:`Scenario` for the settings."""
    sc = scenario if isinstance(scenario, Scenario) else Scenario.load(scenario)
    if overrides:
        sc = sc.replace(**overrides)
    return Solver().solve(sc)


_PROCESS_SOLVER: Solver | None = None


def process_solver(create: bool = True) -> Solver | None:
    """This process's one Solver, kept for its lifetime (a worker builds each NLP once and
    reuses it across its tasks: sweep rows, plan attempts); ``create`` False: None before
    the first."""
    global _PROCESS_SOLVER
    if _PROCESS_SOLVER is None and create:
        _PROCESS_SOLVER = Solver()
    return _PROCESS_SOLVER


__all__ = [
    "COAL_GAP_TOL", "COAL_PENETRATION_TOL", "Solver", "coal_check", "process_solver", "solve",
    "verified",
]  # fmt: skip
