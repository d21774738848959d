"""The reach: the F_d chain of configurations over N nodes, paper Eqs. (1)-(3).

Unknowns at node n = 1 ... N: the wrist increment w_n (a twist in the wrist frame:
translation [m], rotation [rad]), the joint part a_n (the full joint increments
[rad], Eq. (1), or the synergy amplitudes z_n, Eqs. (2)-(3)) and the
configuration q_n (Pinocchio's layout).  Rows (multiple shooting):

    q_n - F_d(u_n, q_(n-1)) = 0,   u_n = [w_n; a_n]  or  [w_n; S z_n (+ r_n)],

with F_d Pinocchio's ``integrate`` (SE(3) for the wrist, addition for the
joints), generated as CasADi expressions.  Bounds: joint limits on q_n and the
increment bounds on w_n, a_n (:mod:`.limits`).  At a solve with n_z synergies
the amplitudes beyond n_z are fixed at 0.  With a ``residual`` bound r > 0
(:attr:`~pingrasp.nlp.options.ReachBounds.residual`) the synergy model's joint
increments have a residual r_n (``residual``, one per joint) off the synergies,
|r_n| <= r / N: the final posture lies within r of q_0 + S sum(z_n) per joint
(``residual_joints``: on the joints named, the others' residuals fixed at 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .base import Block, Bounds, Construction, Selection


@dataclass(frozen=True, eq=False)
class ReachChain(Block):
    """F_d chain; ``S`` (n_joints, k): the synergy matrix, None for the full model."""

    S: np.ndarray | None
    n_increments: int  # size of a_n: the matrix's columns, or the hand's joint coordinates
    wrist_step: np.ndarray  # (6,) per-node bound [m, rad]
    increment_step: float  # per-node bound of each amplitude / joint increment
    q_lower: np.ndarray  # (nq,) joint limits [rad], -inf where unlimited
    q_upper: np.ndarray
    #: per-node bound of each joint's residual [rad] (a value, or one per joint: 0 where a
    #: joint stays on the synergies); 0: none
    residual_step: float | np.ndarray = 0.0

    @property
    def has_residual(self) -> bool:
        """Whether the joint increments have a residual off the synergies."""
        return self.S is not None and bool(np.any(np.asarray(self.residual_step) > 0))

    def stage(self, c: Construction, node: int) -> None:
        if node == 1:
            c.q.append(c.q0)
        q_prev = c.q[-1]
        na, nq = self.n_increments, len(self.q_lower)
        w = ca.SX.sym("w", 6)
        a = ca.SX.sym("a", na)
        q = ca.SX.sym("q", nq)
        c.x.add("wrist", w, -self.wrist_step, self.wrist_step, node)
        c.x.add("increment", a, -self.increment_step, self.increment_step, node)
        c.x.add("configuration", q, self.q_lower, self.q_upper, node)
        dq_joints = a if self.S is None else ca.DM(self.S) @ a
        if self.has_residual:
            r = ca.SX.sym("r", self.S.shape[0])
            c.x.add("residual", r, -self.residual_step, self.residual_step, node)
            dq_joints = dq_joints + r
        c.g.add("chain", q - c.kin.integrate(q_prev, ca.vertcat(w, dq_joints)), 0.0, 0.0, node)
        c.q.append(q)

    def select(self, sel: Selection, bounds: Bounds, x, g, x0) -> None:
        if self.S is None:
            return
        for b in x.select("increment"):  # amplitudes beyond n_z fixed at 0
            bounds.fix(slice(b.start + sel.n_z, b.start + b.size), 0.0)
