"""pingrasp.nlp.layout: named blocks of the NLP's vectors, assembled in order."""

import casadi as ca
import numpy as np
import pytest

from pingrasp.nlp.layout import Assembly, Block


def _assembly():
    a = Assembly()
    a.in_stage = True
    for node in (1, 2):
        a.add("w", ca.SX.sym("w", 3), -1.0, 1.0, node)
        a.add("q", ca.SX.sym("q", 2), [-2.0, -3.0], [2.0, 3.0], node)
    a.in_stage = False
    a.add("xi", ca.SX.sym("xi", 4), 0.0, np.inf)
    a.add("plane", ca.SX.sym("p", 4), -np.inf, np.inf, 2, tag="palm")
    return a


def test_blocks_lie_where_the_layout_says_with_their_bounds():
    x, lo, hi, lay = _assembly().finish()
    assert x.numel() == lay.size == 3 + 2 + 3 + 2 + 4 + 4
    assert lay.names == ["w", "q", "xi", "plane"]
    assert lay.slice("q", 2) == slice(8, 10)
    np.testing.assert_array_equal(lo[lay.slice("q", 2)], [-2.0, -3.0])
    assert lay.one("xi") == Block("xi", 10, 4, None, None, False)
    assert lay.one("plane", 2, tag="palm").start == 14
    np.testing.assert_array_equal(lay.indices("w"), [0, 1, 2, 5, 6, 7])
    assert [b.node for b in lay.select("w")] == [1, 2]


def test_stage_extent_and_terminal_start():
    _, _, _, lay = _assembly().finish()
    assert lay.stage_extent(1) == slice(0, 5) and lay.stage_extent(2) == slice(5, 10)
    assert lay.terminal_start == 10
    assert not lay.one("plane", 2).stage and lay.one("q", 1).stage


def test_a_missing_or_ambiguous_block_is_a_key_error():
    _, _, _, lay = _assembly().finish()
    with pytest.raises(KeyError, match="0 blocks 'q' at node 3"):
        lay.one("q", 3)
    with pytest.raises(KeyError, match="2 blocks 'w' at node"):
        lay.one("w", ...)
    assert lay.select("nothing") == [] and lay.indices("nothing").size == 0


def test_a_subset_of_the_blocks_is_packed_in_order_and_says_where_it_came_from():
    a = _assembly()
    assert a.count == 6
    _, _, _, lay = a.finish()
    sub, index = lay.subset({5, 0, 3})  # w at node 1, q at node 2, the plane
    assert [(b.name, b.node, b.start, b.size) for b in sub] == [
        ("w", 1, 0, 3), ("q", 2, 3, 2), ("plane", 2, 5, 4)]  # fmt: skip
    assert sub.size == 9 and sub.one("plane", 2).tag == "palm"
    np.testing.assert_array_equal(index, [0, 1, 2, 8, 9, 14, 15, 16, 17])
