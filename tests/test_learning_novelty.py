"""k-nearest-neighbour novelty: hand-computed values, metric paths agree, the archive's add rule."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from asyncevo.learning import NoveltyArchive, euclidean_matrix, knn_mean, novelty_scores


def brute_novelty(pop, archive, k, dist):
    out = []
    for i, p in enumerate(pop):
        ds = sorted([dist(p, q) for j, q in enumerate(pop) if j != i] + [dist(p, a) for a in archive])
        out.append(float(np.mean(ds[:k])) if ds else 0.0)
    return np.array(out)


def euclid(a, b) -> float:
    return float(np.sqrt(np.sum((np.asarray(a, float) - np.asarray(b, float)) ** 2)))


def test_hand_computed_values() -> None:
    pop = np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 8.0]])
    # distances: d01 = 5, d12 = 5, d02 = 10
    np.testing.assert_allclose(novelty_scores(pop, k=1), [5, 5, 5])
    np.testing.assert_allclose(novelty_scores(pop, k=2), [7.5, 5, 7.5])
    np.testing.assert_allclose(novelty_scores(pop, k=15), [7.5, 5, 7.5])  # fewer than k: all neighbours
    archive = np.array([[0.0, 4.0]])
    # to the archive point: 4, 3, sqrt(36 + 16)
    np.testing.assert_allclose(novelty_scores(pop, archive, k=1), [4, 3, 5])
    np.testing.assert_allclose(novelty_scores(pop, archive, k=2), [4.5, 4, 5 + (math.sqrt(52) - 5) / 2])
    np.testing.assert_allclose(novelty_scores(pop, archive, k=3), [19 / 3, 13 / 3, (15 + math.sqrt(52)) / 3])


def test_binary_descriptors_distance_is_sqrt_of_differing_tiles() -> None:
    a = np.zeros((8, 8), bool)
    b = a.copy()
    b[0, :4] = True  # 4 tiles differ
    c = a.copy()
    c[7, 7] = True  # 1 tile differs from a, 5 from b
    pop = np.stack([a, b, c]).reshape(3, 64)
    np.testing.assert_allclose(novelty_scores(pop, k=1), [1.0, 2.0, 1.0])
    np.testing.assert_allclose(novelty_scores(pop, k=2), [1.5, (2 + math.sqrt(5)) / 2, (1 + math.sqrt(5)) / 2])


def test_edge_cases() -> None:
    assert novelty_scores(np.zeros((1, 3)), k=15).tolist() == [0.0]  # alone: no neighbour at all
    assert novelty_scores(np.zeros((0, 3))).shape == (0,)
    np.testing.assert_allclose(novelty_scores(np.zeros((1, 2)), np.array([[3.0, 4.0]]), k=5), [5.0])
    np.testing.assert_allclose(novelty_scores(np.ones((3, 2)), k=2), [0, 0, 0])  # identical others count at 0
    with pytest.raises(ValueError):
        novelty_scores(np.zeros((2, 2)), k=1, distance=euclid, matrix=euclidean_matrix)
    with pytest.raises(ValueError):
        knn_mean(np.zeros((2, 2)), 0)
    # rows with different numbers of neighbours (inf = not a neighbour)
    np.testing.assert_allclose(knn_mean(np.array([[1.0, np.inf, 3.0], [np.inf, np.inf, np.inf]]), 5), [2.0, 0.0])


finite = st.floats(-10, 10, allow_nan=False)


@settings(deadline=None, max_examples=40)
@given(pop=arrays(np.float64, st.tuples(st.integers(1, 7), st.just(4)), elements=finite),
       arc=arrays(np.float64, st.tuples(st.integers(0, 6), st.just(4)), elements=finite),
       k=st.integers(1, 15))
def test_vectorised_euclidean_equals_brute_force_and_callables(pop, arc, k) -> None:
    expected = brute_novelty(list(pop), list(arc), k, euclid)
    np.testing.assert_allclose(novelty_scores(pop, arc, k), expected, atol=1e-9)
    np.testing.assert_allclose(novelty_scores(list(pop), list(arc), k, distance=euclid), expected, atol=1e-9)
    np.testing.assert_allclose(novelty_scores(list(pop), list(arc), k,
                                              matrix=lambda a, b: euclidean_matrix(np.array(a), np.array(b))),
                               expected, atol=1e-9)


def test_arbitrary_asymmetric_distance_on_non_array_items() -> None:
    # items are strings; "distance" from a to b = number of characters of a missing from b (not symmetric)
    def missing(a: str, b: str) -> float:
        return float(sum(ch not in b for ch in a))

    pop = ["abc", "ab", "xyz"]
    archive = ["a"]
    expected = brute_novelty(pop, archive, 2, missing)
    np.testing.assert_allclose(novelty_scores(pop, archive, 2, distance=missing), expected)
    assert expected.tolist() == [1.5, 0.5, 3.0]  # abc: {ab:1, a:2, xyz:3}; ab: {abc:0, a:1}; xyz: 3, 3, 3


def test_archive_add_rule_uses_threshold_then_probability() -> None:
    arc = NoveltyArchive(k=2, threshold=0.9, probability=0.4)
    pop = np.array([[0.0], [0.5], [5.0], [5.2]])
    scores = arc.scores(pop)
    np.testing.assert_allclose(scores, [(0.5 + 5) / 2, (0.5 + 4.5) / 2, (0.2 + 4.5) / 2, (0.2 + 4.7) / 2])
    rng, replica = np.random.default_rng(7), np.random.default_rng(7)
    added = arc.update(pop, np.array([0.95, 0.2, 0.9, 0.1]), rng)
    expected = [0]  # above threshold: joins, no draw
    for i, s in ((1, 0.2), (2, 0.9), (3, 0.1)):  # 0.9 is not above 0.9: a draw decides
        if replica.random() < 0.4:
            expected.append(i)
    assert added == expected
    assert rng.random() == replica.random()  # the same number of draws was consumed
    np.testing.assert_array_equal(arc.items, pop[expected])
    assert len(arc) == len(expected)


def test_archive_never_and_always() -> None:
    rng = np.random.default_rng(0)
    never = NoveltyArchive(threshold=None, probability=0.0)
    assert never.score_and_update(np.eye(3), rng).shape == (3,) and len(never) == 0
    always = NoveltyArchive(threshold=None, probability=1.0)
    for _ in range(20):  # grows past its initial buffer
        always.score_and_update(rng.random((3, 5)), rng)
    assert len(always) == 60 and always.items.shape == (60, 5)
    with pytest.raises(ValueError):
        always.scores(np.zeros((2, 4)))
    with pytest.raises(ValueError):
        always.add(np.zeros(4))
    generic = NoveltyArchive(k=1, distance=lambda a, b: abs(a - b), threshold=0.5, probability=0.0)
    generic.score_and_update([1, 2, 10], rng)
    assert generic.items == [1, 2, 10]  # novelties 1, 1, 8: all above 0.5
    np.testing.assert_allclose(generic.scores([3]), [1.0])


def test_scores_do_not_change_the_archive() -> None:
    arc = NoveltyArchive(k=3)
    arc.add([0.0, 0.0])
    before = arc.items.copy()
    arc.scores(np.ones((4, 2)))
    np.testing.assert_array_equal(arc.items, before)
    with pytest.raises(ValueError):
        arc.items[0, 0] = 1.0  # read-only view


def brute_novelty_with_self(pop, archive, k, dist):
    """The scalar definition with the member itself among its neighbours, at distance 0."""
    out = []
    for i, p in enumerate(pop):
        ds = sorted([0.0] + [dist(p, q) for j, q in enumerate(pop) if j != i] + [dist(p, a) for a in archive])
        out.append(float(np.mean(ds[:k])))
    return np.array(out)


@settings(deadline=None, max_examples=60)
@given(pop=arrays(np.float64, st.tuples(st.integers(1, 12), st.just(3)), elements=st.sampled_from([0.0, 0.5, 1.0, 2.0])),
       arc=arrays(np.float64, st.tuples(st.integers(0, 9), st.just(3)), elements=finite),
       k=st.integers(1, 20), include_self=st.booleans())
def test_whole_generation_novelty_equals_the_scalar_definition(pop, arc, k, include_self) -> None:
    # duplicated rows (a small value set) make ties and zero distances common
    brute = brute_novelty_with_self if include_self else brute_novelty
    expected = brute(list(pop), list(arc), k, euclid)
    np.testing.assert_allclose(novelty_scores(pop, arc, k, include_self=include_self), expected, atol=1e-9)
    np.testing.assert_allclose(novelty_scores(list(pop), list(arc), k, include_self=include_self, distance=euclid),
                               expected, atol=1e-9)
    archive = NoveltyArchive(k, include_self=include_self)
    for row in arc:
        archive.add(row)
    np.testing.assert_allclose(archive.scores(pop), expected, atol=1e-9)


def test_a_reference_style_rule_is_a_choice_of_k_and_include_self() -> None:
    # k = lambda / 2 with the candidate itself at distance 0: [0, 5] for each end member, [0, 5] centre
    pop = np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 8.0]])
    np.testing.assert_allclose(novelty_scores(pop, k=2, include_self=True), [2.5, 2.5, 2.5])
    np.testing.assert_allclose(novelty_scores(pop, k=1, include_self=True), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(novelty_scores(pop, k=9, include_self=True), [5.0, 10 / 3, 5.0])  # all 3, self included
    assert novelty_scores(np.zeros((1, 2)), k=4, include_self=True).tolist() == [0.0]


@settings(deadline=None, max_examples=40)
@given(scores=arrays(np.float64, st.integers(0, 15), elements=st.sampled_from([0.1, 0.5, 0.9, 0.95, 2.0])),
       threshold=st.sampled_from([None, 0.9]), probability=st.sampled_from([0.0, 0.4, 1.0]), seed=st.integers(0, 99))
def test_add_rule_draws_as_one_draw_per_member_in_order(scores, threshold, probability, seed) -> None:
    pop = np.arange(len(scores), dtype=np.float64)[:, None]
    rng, replica = np.random.default_rng(seed), np.random.default_rng(seed)
    expected = []
    for i, s in enumerate(scores):  # the rule member by member, as the module docstring states it
        join = threshold is not None and s > threshold
        if not join and probability > 0.0:
            join = replica.random() < probability
        if join:
            expected.append(i)
    archive = NoveltyArchive(2, threshold=threshold, probability=probability)
    assert archive.update(pop, scores, rng) == expected
    assert rng.random() == replica.random()
    np.testing.assert_array_equal(archive.items.reshape(-1), pop[expected].reshape(-1))


@settings(max_examples=60, deadline=None)
@given(arrays(np.int64, st.tuples(st.integers(1, 6), st.integers(1, 40)), elements=st.integers(-2**20, 2**20)),
       st.integers(1, 9), st.integers(0, 2**32 - 1))
def test_integer_distances_equal_cdist_bit_for_bit(a, m, seed) -> None:
    from scipy.spatial.distance import cdist
    rng = np.random.default_rng(seed)
    b = rng.integers(-2**20, 2**20, size=(m, a.shape[1]), endpoint=True).astype(np.float64)
    b[0] = a[0]  # an identical row: exactly 0
    fa = a.astype(np.float64)
    assert np.array_equal(euclidean_matrix(fa, b), cdist(fa, b))
    assert euclidean_matrix(fa, b)[0, 0] == 0.0
    half = fa + 0.5  # not integers: cdist itself
    assert np.array_equal(euclidean_matrix(half, b), cdist(half, b))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.integers(0, 60), st.integers(1, 20), st.booleans(), st.integers(0, 2**32 - 1))
def test_archive_exact_path_equals_the_generic_metric_path(n, m, k, include_self, seed) -> None:
    """Binary descriptors (the exact path, cached norms) score as through a generic ``matrix=`` metric."""
    from scipy.spatial.distance import cdist
    rng = np.random.default_rng(seed)
    fast = NoveltyArchive(k, include_self=include_self)
    slow = NoveltyArchive(k, include_self=include_self, matrix=lambda a, b: cdist(np.asarray(a), np.asarray(b)))
    rows = (rng.random((m, 64)) < 0.3).astype(np.float64)
    fast.add_rows(rows[: m // 2])
    for r in rows[m // 2:]:
        fast.add(r)
    for r in rows:
        slow.add(r)
    pop = (rng.random((n, 64)) < 0.3).astype(np.float64)
    assert np.array_equal(fast.items, rows.reshape(m, 64)) if m else len(fast) == 0
    assert np.array_equal(fast.scores(pop), slow.scores(list(pop)))
    g1, g2 = np.random.default_rng(seed), np.random.default_rng(seed)
    assert fast.update(pop, fast.scores(pop), g1) == slow.update(list(pop), slow.scores(list(pop)), g2)
    assert len(fast) == len(slow)
    if len(slow):
        assert np.array_equal(fast.items, np.asarray(slow.items).reshape(len(slow), 64))
