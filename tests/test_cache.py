"""The NLP cache (pingrasp.study.cache): one built problem per structure."""

from __future__ import annotations

import pytest

from pingrasp.model.hand import Hand
from pingrasp.model.objects import OBJECT_TYPES
from pingrasp.study.cache import ProblemCache

CONTACTS = ("thumb", "index")


@pytest.fixture(scope="module")
def hand() -> Hand:
    return Hand("hand")


def test_one_problem_per_structure(hand):
    cache = ProblemCache()
    sphere = cache.problem(hand, OBJECT_TYPES["sphere"], CONTACTS, nodes=1)
    assert cache.problem(hand, OBJECT_TYPES["sphere"], list(CONTACTS), nodes=1) is sphere
    assert cache.problem(hand, OBJECT_TYPES["sphere"], CONTACTS, nodes=1, objective="j1") is (
        sphere
    ), "the objective is a solve-time choice"
    assert len(cache) == 1
    other = cache.problem(hand, OBJECT_TYPES["cylinder"], CONTACTS, nodes=1)
    assert other is not sphere and len(cache) == 2
    assert cache.problem(hand, OBJECT_TYPES["sphere"], CONTACTS, nodes=2) is not sphere
    assert cache.problem(Hand("hand"), OBJECT_TYPES["sphere"], CONTACTS, nodes=1) is not sphere
    assert len(cache) == 4


def test_a_synergy_matrix_needs_its_source_name(hand):
    with pytest.raises(ValueError, match="synergy_source"):
        ProblemCache().problem(hand, OBJECT_TYPES["sphere"], CONTACTS, synergies=object())
