"""generation: the told rows, the scoring of a closed generation (the unmasked path equals the masked
one), and the descriptor-stagnation test (equal to the plain np.std rule)."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.learning import NoveltyArchive
from asyncevo.learning.generation import (ToldRows, _largest_span, _objective_order, count_dropped, descriptors_stagnate,
                                          score_generation)


def test_told_rows_have_a_row_per_candidate() -> None:
    rows = ToldRows(4, 6)
    assert rows.fitnesses.shape == (4,) and rows.moved.dtype == bool and rows.descriptors.shape == (4, 6)


@pytest.mark.parametrize("seed", range(40))
def test_descriptor_stagnation_equals_the_std_rule(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, d = int(rng.integers(2, 41)), int(rng.integers(1, 70))
    kind = seed % 4
    if kind == 0:  # binary tiles, some generations all alike
        descs = (rng.random((n, d)) < rng.choice([0.0, 0.05, 0.3])).astype(float)
    elif kind == 1:  # tiny spreads around the limit
        descs = rng.normal(0.0, rng.choice([0.01, 0.04, 0.05, 0.06, 0.2]), (n, d))
    elif kind == 2:  # one dimension moves a little
        descs = np.ones((n, d))
        descs[0, 0] += rng.choice([0.0, 0.01, 0.1, 0.3])
    else:
        descs = rng.normal(0.0, 1.0, (n, d))
    for limit in (0.0, 0.01, 0.05, 0.1, 0.5):
        assert descriptors_stagnate(descs, limit) == bool(np.std(descs, axis=0, ddof=1).max() <= limit)


def test_descriptor_stagnation_with_non_finite_values_follows_np_std() -> None:
    for bad in (np.nan, np.inf):
        descs = np.zeros((5, 3))
        descs[2, 1] = bad
        with np.errstate(invalid="ignore"):
            assert descriptors_stagnate(descs, 0.05) is bool(np.std(descs, axis=0, ddof=1).max() <= 0.05)


@pytest.mark.parametrize("seed", range(60))
def test_largest_span_equals_numpys_max_minus_min(seed: int) -> None:
    rng = np.random.default_rng(seed)
    descs = (rng.random((int(rng.integers(2, 41)), int(rng.integers(1, 70)))) < 0.3) * rng.choice([1.0, -2.5, 7.0])
    if seed % 3 == 0:  # a non-finite value somewhere, or a whole column of inf (inf - inf)
        descs[rng.integers(len(descs)), rng.integers(descs.shape[1])] = rng.choice([np.nan, np.inf, -np.inf])
    if seed % 5 == 0:
        descs[:, -1] = np.inf
    with np.errstate(invalid="ignore"):
        expected = float((descs.max(axis=0) - descs.min(axis=0)).max())
    got = _largest_span(descs)
    assert got == expected or (np.isnan(got) and np.isnan(expected))


def _rows(rng: np.random.Generator, lam: int) -> ToldRows:
    rows = ToldRows(lam, 16)
    rows.fitnesses[:] = rng.integers(0, 5, lam) / 4  # ties in fitness and objective
    rows.descriptors[:] = rng.random((lam, 16)) < 0.3
    return rows


@pytest.mark.parametrize("seed", range(10))
def test_scoring_every_candidate_equals_the_masked_rule(seed: int) -> None:
    rng = np.random.default_rng(seed)
    rows = _rows(rng, 12)
    archive_a, archive_b = NoveltyArchive(5), NoveltyArchive(5)
    for archive in (archive_a, archive_b):
        archive.add_rows(np.random.default_rng(seed + 100).random((20, 16)) < 0.3)
    everyone = np.ones(12, dtype=bool)
    novelty, objective, order, best = score_generation(rows, everyone, archive_a, np.random.default_rng(1), 0.4, 5, False)
    lam = 12
    expected = archive_b.score_and_update(rows.descriptors, np.random.default_rng(1), 5, False)
    assert np.array_equal(novelty, expected)
    assert np.array_equal(objective, 0.4 * expected + 0.6 * rows.fitnesses)
    assert np.array_equal(order, np.lexsort((np.arange(lam), -objective, ~everyone)))
    assert best == int(np.argmax(rows.fitnesses)) and np.array_equal(archive_a.items, archive_b.items)


def test_unscored_candidates_rank_last_with_nan_scores() -> None:
    rng = np.random.default_rng(3)
    rows = _rows(rng, 6)
    scored = np.array([True, False, True, True, False, True])
    novelty, objective, order, best = score_generation(rows, scored, NoveltyArchive(3), rng, 1.0, 3, False)
    assert np.isnan(novelty[~scored]).all() and np.isnan(objective[~scored]).all()
    assert order.tolist()[-2:] == [1, 4] and sorted(order.tolist()[:4]) == [0, 2, 3, 5]
    assert scored[best] and rows.fitnesses[best] == rows.fitnesses[scored].max()
    none = score_generation(rows, np.zeros(6, dtype=bool), NoveltyArchive(3), rng, 1.0, 3, False)
    assert none[3] == -1 and none[2].tolist() == list(range(6))


@pytest.mark.parametrize("seed", range(30))
def test_the_compiled_objective_and_order_equal_numpys(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lam = int(rng.choice([1, 2, 10, 20, 40]))
    novelty = rng.integers(0, 4, lam) * rng.choice([1.0, 0.37, 1 / 3])  # ties
    if seed % 5 == 0:
        novelty[rng.integers(0, lam)] = -0.0
    fitness = rng.integers(0, 5, lam) / 64.0
    ratio = float(rng.choice([0.0, 0.05, 1 / 3, 0.95, 1.0]))
    objective, order = np.empty(lam), np.empty(lam, dtype=np.int64)
    best = _objective_order(novelty, fitness, ratio, objective, order)
    expected = ratio * novelty + (1.0 - ratio) * fitness
    assert objective.tobytes() == expected.tobytes()
    assert np.array_equal(order, np.argsort(-expected, kind="stable")) and best == int(np.argmax(fitness))
    novelty[0] = np.nan
    assert _objective_order(novelty, fitness, ratio, objective, order) == -1


def test_a_nan_novelty_is_ranked_as_numpy_ranks_it() -> None:
    rows = ToldRows(4, 2)
    rows.fitnesses[:] = [0.1, 0.4, 0.2, 0.3]
    rows.descriptors[:] = [[0.0, 1.0], [np.nan, 0.0], [1.0, 1.0], [0.5, 0.0]]
    archive = NoveltyArchive(2)
    archive.add_rows(np.array([[0.0, 0.0]]))
    novelty, objective, order, best = score_generation(rows, np.ones(4, dtype=bool), archive,
                                                       np.random.default_rng(0), 0.5, 2, False)
    assert np.isnan(novelty).any()
    assert np.array_equal(order, np.argsort(-objective, kind="stable")) and best == 1


def test_rows_made_at_once_equal_rows_assigned_one_by_one() -> None:
    rng = np.random.default_rng(5)
    descs = [rng.random((8, 8)) < 0.3 for _ in range(6)]
    fitness, moved = rng.random(6).tolist(), (rng.random(6) < 0.7).tolist()
    one_by_one = ToldRows(6, 64)
    for i, d in enumerate(descs):
        one_by_one.descriptors[i], one_by_one.fitnesses[i], one_by_one.moved[i] = d.reshape(-1), fitness[i], moved[i]
    for given in (descs, [d.astype(np.int64) for d in descs], [d.reshape(-1) if i % 2 else d for i, d in enumerate(descs)],
                  [d.astype(float).tolist() for d in descs], [d.reshape(2, 32) if i == 3 else d for i, d in enumerate(descs)]):
        rows = ToldRows.from_rows(fitness, moved, given)
        for name in ("fitnesses", "moved", "descriptors"):
            a, b = getattr(rows, name), getattr(one_by_one, name)
            assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name
    scalars = ToldRows.from_rows([0.5, 0.25], [True, False], [np.float64(3.0), 4])
    assert scalars.descriptors.tolist() == [[3.0], [4.0]]


def test_the_not_moved_count_in_total_and_in_a_row() -> None:
    moved = np.array([False, False, True, False, False, False])
    assert count_dropped(moved, 4, "total", 9) == (9, False) and count_dropped(moved, 4, "total", 8) == (9, True)
    assert count_dropped(moved, 4, "consecutive", 5) == (3, True)  # 4 + 2 > 5 before the moving one resets it
    assert count_dropped(moved, 0, "consecutive", 3) == (3, False)
