"""Named blocks of the NLP's vectors: the unknowns x and the constraint rows g.

An NLP is assembled by appending named pieces, each with its bounds, to two
:class:`Assembly` objects (one for x, one for g).  What comes out is a vector and
a :class:`Layout`: the ordered list of :class:`Block` s that says where each named
piece lies.  Code that reads a solution (the result, the start of a solve, the
tests) asks the layout for ``"q"`` at node 3 instead of counting offsets.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Block:
    """A named run ``start ... start + size - 1`` of a vector.

    ``node``: the time node 1 ... N the block belongs to, None for a block of the
    whole problem; ``tag``: what the block belongs to where a name has several (the
    collision shape of a separating plane, the index of a contact); ``stage``: added
    while the nodes were built (the node's own unknowns and rows, in node order),
    not after them.
    """

    name: str
    start: int
    size: int
    node: int | None = None
    tag: object = None
    stage: bool = False

    @property
    def slice(self) -> slice:
        return slice(self.start, self.start + self.size)

    @property
    def indices(self) -> np.ndarray:
        return np.arange(self.start, self.start + self.size)


class Layout:
    """The blocks of one vector, in order, with look-ups by name, node and tag."""

    def __init__(self, blocks: tuple[Block, ...], size: int):
        self.blocks = tuple(blocks)
        self.size = int(size)
        # look-ups by name and by (name, node), in order: a solve's start asks for many
        self._by_name: dict[str, list[Block]] = {}
        self._by_node: dict[tuple[str, int | None], list[Block]] = {}
        for b in self.blocks:
            self._by_name.setdefault(b.name, []).append(b)
            self._by_node.setdefault((b.name, b.node), []).append(b)
        self._slices = {k: v[0].slice for k, v in self._by_node.items() if len(v) == 1}

    def __iter__(self) -> Iterator[Block]:
        return iter(self.blocks)

    def __len__(self) -> int:
        return len(self.blocks)

    @property
    def names(self) -> list[str]:
        """The block names, each once, in the order they first appear."""
        return list(dict.fromkeys(b.name for b in self.blocks))

    def select(self, name: str, node: int | None | type(...) = ..., tag=...) -> list[Block]:
        """The blocks called ``name`` (of one ``node`` and ``tag`` where given), in order."""
        found = self._by_name.get(name, []) if node is ... else self._by_node.get((name, node), [])
        return list(found) if tag is ... else [b for b in found if b.tag == tag]

    def one(self, name: str, node: int | None = None, tag=...) -> Block:
        """The one block called ``name`` at ``node``; KeyError when there is not exactly one."""
        found = self.select(name, node, tag)
        if len(found) != 1:
            raise KeyError(f"{len(found)} blocks {name!r} at node {node} (layout: {self.names})")
        return found[0]

    def slice(self, name: str, node: int | None = None) -> slice:
        """Where the one block called ``name`` at ``node`` lies (see :meth:`one`)."""
        found = self._slices.get((name, node))
        return found if found is not None else self.one(name, node).slice

    def stage_extent(self, node: int) -> slice:
        """The entries that node ``node``'s stage added (its own unknowns or rows)."""
        mine = [b for b in self.blocks if b.stage and b.node == node]
        return slice(mine[0].start, mine[-1].start + mine[-1].size)

    @property
    def terminal_start(self) -> int:
        """Where the entries added after the nodes begin (the stages' come first)."""
        return max((b.start + b.size for b in self.blocks if b.stage), default=0)

    def subset(self, keep) -> tuple[Layout, np.ndarray]:
        """The layout of a vector that has only the blocks at positions ``keep`` (in
        order, packed), and where their entries lie in this one."""
        blocks, start = [], 0
        for b in (self.blocks[k] for k in sorted(keep)):
            blocks.append(Block(b.name, start, b.size, b.node, b.tag, b.stage))
            start += b.size
        index = np.concatenate([self.blocks[k].indices for k in sorted(keep)] or [np.zeros(0, int)])
        return Layout(tuple(blocks), start), index.astype(int)

    def indices(self, name: str, node=..., tag=...) -> np.ndarray:
        """The entries of every block called ``name`` (of ``node``, ``tag``), concatenated."""
        found = self.select(name, node, tag)
        return np.concatenate([b.indices for b in found]) if found else np.zeros(0, dtype=int)


class Assembly:
    """A vector under construction: named pieces appended in order, each with its bounds.

    ``add`` takes a CasADi expression (or symbol) and its lower and upper bounds
    (scalars or arrays, broadcast to its size); :meth:`finish` returns the vector,
    its bounds and its :class:`Layout`.
    """

    def __init__(self) -> None:
        self._parts: list = []
        self._lower: list[np.ndarray] = []
        self._upper: list[np.ndarray] = []
        self._blocks: list[Block] = []
        self.size = 0
        #: whether the blocks being added are a node's stage (see :attr:`Block.stage`)
        self.in_stage = False

    @property
    def count(self) -> int:
        """How many pieces were appended so far."""
        return len(self._blocks)

    def add(self, name: str, expr, lower, upper, node: int | None = None, tag=None) -> Block:
        """Append ``expr`` with bounds lower <= expr <= upper under ``name``."""
        n = int(expr.numel())
        self._parts.append(expr)
        self._lower.append(np.broadcast_to(np.asarray(lower, float), (n,)).copy())
        self._upper.append(np.broadcast_to(np.asarray(upper, float), (n,)).copy())
        block = Block(name, self.size, n, node, tag, self.in_stage)
        self._blocks.append(block)
        self.size += n
        return block

    def finish(self) -> tuple[ca.SX, np.ndarray, np.ndarray, Layout]:
        vector = ca.vertcat(*self._parts)
        lower = np.concatenate(self._lower) if self._lower else np.zeros(0)
        upper = np.concatenate(self._upper) if self._upper else np.zeros(0)
        return vector, lower, upper, Layout(tuple(self._blocks), self.size)
