"""Finger coordination of the full joint model, at every node (the hand spec's [coordination]).

* ratio couplings q_a - r q_b = 0 (e.g. DIP = 2/3 PIP) [rad];
* bands -d <= q_a - q_b <= d [rad] (e.g. neighbouring MCP flexions).

The synergy model needs none: its postures are combinations of measured ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Block, Construction


@dataclass(frozen=True, eq=False)
class Coordination(Block):
    """The spec's ratios and bands; ``q_index``: q index of each joint coordinate (v order)."""

    hand: object
    q_index: np.ndarray

    def stage(self, c: Construction, node: int) -> None:
        spec, h, jq, q = self.hand.spec, self.hand, self.q_index, c.q[-1]
        for r in spec.ratios:
            a, b = jq[h.v_index(r.joint)], jq[h.v_index(r.reference)]
            c.g.add("coordination", q[a] - r.ratio * q[b], 0.0, 0.0, node)
        for band in spec.bands:
            a, b = jq[h.v_index(band.a)], jq[h.v_index(band.b)]
            c.g.add("coordination", q[a] - q[b], -band.max_difference, band.max_difference, node)
