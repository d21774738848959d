"""Solver: solves scenarios, building each NLP once per structure; ``solve()`` for one grasp.

A :class:`Solver` keeps the hands, the synergy matrices and the NLPs
(:class:`~pingrasp.nlp.problem.GraspProblem`) it has loaded or built, so that a
sweep of one grasp (n_z = 15 ... 1, both objectives) builds its NLP once.  Every
solve is checked with coal (:func:`~pingrasp.analysis.verify.verify_grasp`) and
returned complete: the result carries coal's verification and the scenario's
settings (``info["scenario"]``).  The synergy matrix a scenario reads is
:meth:`Scenario.synergy_source <pingrasp.study.scenario.Scenario.synergy_source>`,
the one resolution of every entry point.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..analysis.verify import verify_grasp
from ..model.hand import Hand
from ..modes import HandModel
from ..nlp.problem import GraspProblem
from ..result import GraspResult
from ..synergies import MappedSynergies
from .cache import ProblemCache
from .scenario import Scenario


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
            non_penetration=sc.non_penetration,
        )  # fmt: skip

    def solve(self, sc: Scenario, x0: np.ndarray | None = None) -> GraspResult:
        """Solve one scenario; the result carries coal's check and the scenario's settings."""
        prob = self.problem(sc)
        obj = sc.make_object()
        q0 = sc.initial_configuration(prob.hand, prob.synergies)
        result = prob.solve(
            obj, q0, x0=x0, n_z=sc.n_z, objective=sc.objective, non_penetration=sc.non_penetration
        )
        return dataclasses.replace(
            result,
            verification=verify_grasp(prob.hand, result.q_final, obj, prob.contact_links),
            info={**result.info, "scenario": sc.to_dict()},
        )


def solve(scenario: str | Path | Scenario, **overrides) -> GraspResult:
    """One grasp: ``solve("tripod", n_z=5)``; see :class:`Scenario` for the settings."""
    sc = scenario if isinstance(scenario, Scenario) else Scenario.load(scenario)
    if overrides:
        sc = sc.replace(**overrides)
    return Solver().solve(sc)


__all__ = ["Solver", "solve"]
