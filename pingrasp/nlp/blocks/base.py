"""What a block of the grasp NLP is, and what it reads and writes while the NLP is built.

A block is one concept of the problem (the F_d chain, the coordination of the
fingers, the contact region, J1, ...).  It is a small immutable object with up to
three methods, each optional:

* :meth:`Block.stage`: called at every time node n = 1 ... N, in node order: adds
  the node's unknowns and constraint rows;
* :meth:`Block.terminal`: called once after the nodes: adds the unknowns, rows and
  objective terms of the whole problem (most of them at the final node);
* :meth:`Block.select`: called before every solve: adjusts the bounds of the
  block's own unknowns and rows to the solve's :class:`Selection` (n_z, the
  objective, the nodes with separating planes), finding them by name in the
  problem's layouts.

The blocks write only into the :class:`Construction` they are given, which is
discarded after the build; the order of the blocks in the problem's list is the
order of the unknowns and rows.  Adding a block touches no other block.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ...modes import Objective, Planes
from ..layout import Assembly, Layout


@dataclass(frozen=True)
class Selection:
    """The solve-time choices of one solve of a built NLP.

    ``n_z``: the synergy amplitudes left free (None: the full model); ``objective``;
    ``planes``: the nodes whose separating planes are on; ``hold``: whether a hold
    problem's forces must balance the disturbances (off in the stages that first
    close the grasp).
    """

    n_z: int | None
    objective: Objective
    planes: Planes
    hold: bool = True


@dataclass
class Bounds:
    """Bounds of one solve: lower/upper of the unknowns (x) and of the rows (g)."""

    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray

    def fix(self, idx, value) -> None:
        """Fix unknowns ``idx`` at ``value`` (IPOPT removes them from the problem)."""
        self.lbx[idx] = value
        self.ubx[idx] = value

    def relax(self, idx) -> None:
        """Switch rows ``idx`` off (unbounded on both sides)."""
        self.lbg[idx] = -np.inf
        self.ubg[idx] = np.inf


@dataclass
class Construction:
    """The symbols of an NLP under construction, shared by its blocks during one build.

    ``P_obj``, ``q0``: the object's and the initial configuration's parameters;
    ``x``, ``g``: the unknowns and rows appended so far; ``q``: the configuration
    symbol of every node built so far (``q[0]`` is the parameter q_0);
    ``placements``: the joint placements at the final node; ``points``, ``normals``:
    the contact points rho_i [m] and the finger surfaces' outward normals at the
    final node (world frame), set by the contact-point block, which also sets
    ``local_normals`` (the same normals in each contact link's frame) and
    ``rotations`` (each contact link's rotation at q_N); ``terms``: the
    objective's terms by name (each multiplied by its weight parameter);
    ``outputs``: further expressions a block makes readable at a solution
    (:meth:`GraspProblem.evaluate`), by name; ``velocities``: an optimal control
    problem's velocity of every node built so far (``velocities[0]``: the start's, 0).
    """

    hand: object
    kin: object
    object_type: type
    nodes: int
    P_obj: ca.SX
    q0: ca.SX
    weights: dict[str, ca.SX]
    x: Assembly = field(default_factory=Assembly)
    g: Assembly = field(default_factory=Assembly)
    q: list = field(default_factory=list)
    placements: list | None = None
    points: list = field(default_factory=list)
    normals: list = field(default_factory=list)
    local_normals: list = field(default_factory=list)
    rotations: list = field(default_factory=list)
    outputs: dict[str, ca.SX] = field(default_factory=dict)
    terms: dict[str, ca.SX] = field(default_factory=dict)
    velocities: list = field(default_factory=list)
    #: the positions (in the x and g layouts) of the pieces that blocks outside the
    #: closing stage added (:attr:`Block.closing`)
    opening: dict = field(default_factory=lambda: {"x": set(), "g": set()})

    def assemble(self, blocks) -> tuple[tuple, tuple]:
        """Every block's stage rows at nodes 1 ... N, then its terminal rows: the finished
        ``(x, lbx, ubx, layout)`` of the unknowns and of the rows."""
        self.x.in_stage = self.g.in_stage = True
        for node in range(1, self.nodes + 1):
            for block in blocks:
                self._add(block, block.stage, node)
        self.x.in_stage = self.g.in_stage = False
        for block in blocks:
            self._add(block, block.terminal)
        return self.x.finish(), self.g.finish()

    def _add(self, block, method, *args) -> None:
        """Call one of ``block``'s methods, noting what it added if the block is not part
        of the closing stage."""
        nx, ng = self.x.count, self.g.count
        method(self, *args)
        if not block.closing:
            self.opening["x"].update(range(nx, self.x.count))
            self.opening["g"].update(range(ng, self.g.count))

    def final_placements(self) -> list:
        """Joint placements at the final node q_N (computed once, shared by the blocks)."""
        if self.placements is None:
            self.placements = self.kin.placements(self.q[-1])
        return self.placements


class Block:
    """A piece of the grasp NLP (see the module docstring); the default methods do nothing."""

    #: the objective term this block adds (its weight is a parameter), if any
    term: str | None = None
    #: whether the block is part of the stage that first closes the grasp (a cold
    #: start's stage without planes and forces); a block that is off in that stage
    #: (its unknowns fixed, its rows relaxed) says False; with
    #: ``SolverOptions.closing_nlp`` the stage is solved in an NLP without it
    #: (:attr:`~pingrasp.nlp.problem.GraspProblem.closing`)
    closing: bool = True

    def stage(self, c: Construction, node: int) -> None:
        """Add node ``node``'s unknowns and rows."""

    def terminal(self, c: Construction) -> None:
        """Add the unknowns, rows and objective terms of the whole problem."""

    def select(self, sel: Selection, bounds: Bounds, x: Layout, g: Layout, x0) -> None:
        """Adjust the bounds of this block's unknowns and rows for one solve."""
