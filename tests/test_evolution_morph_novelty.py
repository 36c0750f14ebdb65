"""MorphNovelty: the pool scored against itself (self included) and which body the distance takes first."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.body.descriptor import positional_distance
from asyncevo.body.geometry import ORGAN_CODE
from asyncevo.evolution.morph_novelty import MorphNovelty


def _desc(*cells_codes) -> np.ndarray:
    d = np.zeros((11, 11, 11), dtype=np.int8)
    for cell, code in cells_codes:
        d[cell] = code
    return d


W, S = ORGAN_CODE["wheel"], ORGAN_CODE["sensor"]
# equal organ counts, so the "longest" side is whichever body the distance takes first:
A = _desc(((0, 0, 0), W), ((0, 0, 10), W))
B = _desc(((0, 0, 1), W), ((0, 0, 2), S))


def test_the_hand_made_pair_is_asymmetric() -> None:
    # A first: (0,0,0) -> wheel at 1; (0,0,10) -> sensor at 8, + 11. B first: 1, then (0,0,2) -> (0,0,0) at 2, + 11
    assert positional_distance(A, B) == 1 + 8 + 11
    assert positional_distance(B, A) == 1 + 2 + 11


@pytest.mark.parametrize("first, expected", [("member", [20.0, 14.0]), ("other", [14.0, 20.0])])
def test_first_chooses_the_direction_of_the_distance(first: str, expected: list[float]) -> None:
    # k = 2 with itself at distance 0: novelty = (0 + d) / 2 per member; "other" is the reference's
    # Novelty::distances, dist_fct(pop[i], ind_desc)
    scores = MorphNovelty(k=2, first=first).pool_scores([A, B])
    np.testing.assert_array_equal(scores, np.array(expected) / 2)


def test_first_must_be_member_or_other() -> None:
    with pytest.raises(ValueError, match="first"):
        MorphNovelty(first="both")
