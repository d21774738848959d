"""Why a hold grasp does not close: its stages solved one by one (:func:`what_binds`).

A cold hold solve (:meth:`~pingrasp.nlp.problem.GraspProblem.solution`) first closes
the contacts on their pads without the planes and the forces, then asks for
non-interpenetration and the forces together.  When it fails, the stages solved one by
one from the same start say which of the three inequalities a hold grasp adds to the
paper's problem stops it:

* ``"pads"``: the contacts do not close on their pads, neither without the planes and
  the forces (:meth:`~pingrasp.nlp.problem.GraspProblem.closing_solution`) nor with the
  planes after that, the forces still off
  (:meth:`~pingrasp.nlp.problem.GraspProblem.unforced_solution`);
* ``"non-interpenetration"``: they close on the pads, but not with the planes too; the
  links inside the object at the pads' grasp (coal, deeper than :data:`INSIDE`) say
  which digits are in the way;
* ``"force closure"``: pads and planes close (whether or not the pads' stage did before
  them), and that grasp is not in force closure
  (the grasp analysis, :func:`~pingrasp.analysis.grasp.analyse_result`, at the hold's
  mu and edges, as the hold check of :mod:`pingrasp.study.solver`);
* ``"margin"``: it is in force closure, with epsilon L1 below the hold's bound
  (:attr:`~pingrasp.nlp.options.HoldOptions.epsilon_bound`);
* ``"forces' stage"``: every stage before the forces closes a grasp that has the
  margin: the forces' stage itself did not converge from it.

With each kind, the joints at a limit (within :data:`AT_LIMIT`) in the grasp where the
stage that stopped ended: with few synergies these are the joints the subspace carries
to their anatomical ranges (docs/results/hold/limits.md).

Measured on the hold sweep's failing rows by ``docs/make_hold_probe.py``
(docs/results/hold/probe.md).  Units: m, m^2.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from ..exceptions import ScenarioError
from .grasp import analyse_result
from .verify import link_distances

#: a link deeper in the object than this [m] is inside it
INSIDE = 1e-3
#: a joint this close to a limit [rad] is at it (0.1 degree)
AT_LIMIT = math.radians(0.1)

KINDS = ("pads", "non-interpenetration", "force closure", "margin", "forces' stage")


@dataclass
class Binding:
    """What stops a hold grasp (module docstring): ``kind`` one of :data:`KINDS`.

    ``closing_converged``/``closing_J1_m2``: the pads' stage; ``depths``: link -> depth
    [m] of every link in the object at the pads' grasp (coal; deepest first; empty when
    that stage did not close), :attr:`inside` those deeper than :data:`INSIDE`;
    ``unforced_converged``/``unforced_J1_m2``: the pads and planes' stage;
    ``force_closure`` and ``epsilon_l1`` of the pads and planes' grasp (None when it
    did not close); ``epsilon_bound``: the hold's bound on epsilon L1; ``at_limits``:
    joint -> value [rad] of the joints at a limit where the stage that stopped ended.
    """

    kind: str
    closing_converged: bool
    closing_J1_m2: float
    depths: dict = field(default_factory=dict)
    unforced_converged: bool | None = None
    unforced_J1_m2: float | None = None
    force_closure: bool | None = None
    epsilon_l1: float | None = None
    epsilon_bound: float = math.nan
    at_limits: dict = field(default_factory=dict)

    @property
    def inside(self) -> dict:
        """The links deeper in the object than :data:`INSIDE` at the pads' grasp."""
        return {link: d for link, d in self.depths.items() if d > INSIDE}

    def to_dict(self) -> dict:
        return asdict(self)

    def sentence(self) -> str:
        """One line for a person: which inequality, the numbers that show it, and the
        joints at a limit there."""
        if not self.at_limits:
            return self._stage_sentence()
        joints = ", ".join(f"{k} {math.degrees(v):.0f} deg" for k, v in self.at_limits.items())
        return f"{self._stage_sentence()}; at a joint limit there: {joints}"

    def _stage_sentence(self) -> str:
        if self.kind == "pads":
            return (
                "the contacts do not close on their pads even without non-interpenetration "
                f"and forces (J1 = {self.closing_J1_m2:.1e} m^2): this posture space cannot "
                "turn the pads onto the object (more synergies, or the full model, may)"
            )
        if self.kind == "non-interpenetration":
            links = ", ".join(f"{k} {1e3 * d:.0f} mm" for k, d in list(self.inside.items())[:4])
            where = f"; without the planes {links} lie inside the object" if links else ""
            return (
                "the contacts close on their pads, but not with the hand kept out of the "
                f"object (J1 = {self.unforced_J1_m2:.1e} m^2 with the planes){where}"
            )
        if self.kind == "force closure":
            return (
                "the contacts close on their pads without entering the object, but that "
                "grasp is not in force closure, and the forces' stage found none that is"
            )
        if self.kind == "margin":
            return (
                "the contacts close on their pads without entering the object in force "
                f"closure, with epsilon L1 = {self.epsilon_l1:.3g} below the hold's "
                f"{self.epsilon_bound:.3g}, and the forces' stage found no grasp with that margin"
            )
        return (
            "every stage before the forces closes a grasp with the hold's margin; the "
            "forces' stage did not converge from it"
        )


def what_binds(prob, obj, q0, *, n_z: int | None = None, objective: str | None = None) -> Binding:
    """The stages of a cold hold solve of ``prob`` from ``q0``, one by one: a Binding.

    ``prob``: a hold :class:`~pingrasp.nlp.problem.GraspProblem`; over N > 1 nodes its
    1-node problem (``prob.coarse``), on which a cold solve closes the grasp first.  Two
    IPOPT solves (the pads' stage, then the planes' from its grasp), a few tenths of a
    second each at N = 1.
    """
    if prob.hold is None:
        raise ScenarioError("what_binds takes a hold problem (grasp 'hold'), got a touch one")
    stage = prob.coarse if prob.coarse is not None else prob
    first = stage.closing_solution(obj, q0, n_z=n_z, objective=objective)
    closing = first.result
    bound = stage.hold.epsilon_bound
    out = Binding("pads", bool(closing.converged), float(closing.J1), epsilon_bound=bound)
    if closing.converged:
        depths = {link: -d for link, d in link_distances(stage.hand, closing.q_final, obj).items()
                  if math.isfinite(d) and d < 0}  # fmt: skip
        out.depths = dict(sorted(depths.items(), key=lambda kv: -kv[1]))
    unforced = stage.unforced_solution(obj, q0, n_z=n_z, objective=objective,
                                       closing=first).result  # fmt: skip
    out.unforced_converged, out.unforced_J1_m2 = bool(unforced.converged), float(unforced.J1)
    # where the stage that stopped ended: the pads' (never closed), else the planes'
    ended = closing if not (closing.converged or unforced.converged) else unforced
    out.at_limits = {n: v for n, _, v in stage.hand.joints_at_limits(ended.q_final, AT_LIMIT)}
    if not unforced.converged:
        out.kind = "non-interpenetration" if closing.converged else "pads"
        return out
    hold = stage.hold
    q = analyse_result(unforced, mu=hold.mu, m=hold.edges, compute_linf=False)
    out.force_closure, out.epsilon_l1 = bool(q["force_closure"]), float(q["epsilon_l1"])
    if not out.force_closure:
        out.kind = "force closure"
    elif out.epsilon_l1 < bound:
        out.kind = "margin"
    else:
        out.kind = "forces' stage"
    return out
