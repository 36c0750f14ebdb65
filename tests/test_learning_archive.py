"""ControllerArchive: keys, strictly-better replacement, plain-dict round trip, start point of learners."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asyncevo.learning import ControllerArchive, NIPESLearner, key_of, make_key
from asyncevo.seeding import SeedTree


def test_keys_are_three_counts_in_0_to_8() -> None:
    assert make_key(0, 8, 3) == (0, 8, 3)
    assert key_of(SimpleNamespace(n_wheels=2, n_leg_joints=4, n_sensors=1)) == (2, 4, 1)
    for bad in ((9, 0, 0), (0, -1, 0), (0, 0, True), (0, 0, 1.0)):
        with pytest.raises(ValueError, match="controller archive key"):
            make_key(*bad)
    with pytest.raises(ValueError):
        ControllerArchive().lookup((0, 0, 9))


def test_replaced_only_by_a_strictly_better_controller() -> None:
    arc = ControllerArchive()
    key = (2, 0, 3)
    assert arc.lookup(key) is None and arc.start_point(key, 4) is None
    first = np.array([0.1, 0.2, 0.3, 0.4])
    assert arc.offer(key, first, 0.5)
    first[0] = 9.0  # the archive kept a copy
    assert arc.lookup(key).params[0] == 0.1
    assert not arc.offer(key, np.zeros(4), 0.5)  # equal: kept
    assert not arc.offer(key, np.zeros(4), 0.4)  # worse: kept
    assert arc.lookup(key).params.tolist() == [0.1, 0.2, 0.3, 0.4]
    assert arc.offer(key, np.full(4, -0.5), 0.6)  # better: replaced
    entry = arc.lookup(key)
    assert entry.fitness == 0.6 and entry.params.tolist() == [-0.5] * 4
    with pytest.raises(ValueError):
        entry.params[0] = 0.0  # read-only
    start = arc.start_point(key, 4)
    start[0] = 1.0  # a copy
    assert arc.lookup(key).params[0] == -0.5
    with pytest.raises(ValueError, match="parameters"):
        arc.start_point(key, 5)
    with pytest.raises(ValueError):
        arc.offer(key, np.zeros(3), 0.9)  # another length in the same cell
    with pytest.raises(ValueError):
        arc.offer((0, 0, 0), np.zeros(3), float("nan"))
    assert len(arc) == 1 and key in arc and list(arc) == [key]


@settings(deadline=None, max_examples=50)
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 2), st.integers(0, 2),
                          st.floats(0, 1, allow_nan=False)), max_size=30))
def test_each_cell_holds_the_first_controller_with_the_highest_fitness(offers) -> None:
    arc = ControllerArchive()
    expected: dict = {}
    for i, (w, j, s, f) in enumerate(offers):
        stored = arc.offer((w, j, s), np.full(3, float(i)), f)
        key = (w, j, s)
        better = key not in expected or f > expected[key][1]
        assert stored == better
        if better:
            expected[key] = (i, f)
    assert {k: (int(e.params[0]), e.fitness) for k, e in arc.items()} == expected
    again = ControllerArchive.from_dict(json.loads(json.dumps(arc.to_dict())))
    assert [(k, e.fitness, e.params.tolist()) for k, e in again.items()] == \
        [(k, e.fitness, e.params.tolist()) for k, e in arc.items()]


def test_plain_dict_round_trip_is_exact_and_validated() -> None:
    arc = ControllerArchive()
    rng = np.random.default_rng(3)
    arc.offer((1, 2, 3), rng.uniform(-1, 1, 50), 0.123456789)
    arc.offer((0, 8, 0), rng.uniform(-1, 1, 50), 0.9)
    data = arc.to_dict()
    assert data["entries"][0]["wheels"] == 0 and isinstance(data["entries"][0]["params"], list)
    back = ControllerArchive.from_dict(json.loads(json.dumps(data)))
    for (k1, e1), (k2, e2) in zip(arc.items(), back.items()):
        assert k1 == k2 and e1.fitness == e2.fitness
        np.testing.assert_array_equal(e1.params, e2.params)
    with pytest.raises(ValueError, match="twice"):
        ControllerArchive.from_dict({"entries": data["entries"] + data["entries"][:1]})
    with pytest.raises(ValueError):
        ControllerArchive.from_dict({})


def test_new_learner_starts_from_the_matching_cell() -> None:
    arc = ControllerArchive()
    body = SimpleNamespace(n_wheels=2, n_leg_joints=0, n_sensors=2)
    params = np.linspace(-0.99, 0.99, 30)
    arc.offer(key_of(body), params, 0.7)
    learner = NIPESLearner(30, SeedTree(1), start=arc.start_point(key_of(body), 30))
    np.testing.assert_allclose(learner.cma.mean, params, atol=1e-12)
    fresh = NIPESLearner(30, SeedTree(1))  # no entry: a uniform random start
    assert not np.allclose(fresh.cma.mean, params)
