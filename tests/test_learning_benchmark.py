"""The ``learner`` benchmark: registered, its synthetic results are sound, one learner runs through."""

from __future__ import annotations

import numpy as np

from asyncevo import benchmarks
from asyncevo.benchmarks import learner as bench
from asyncevo.learning import NIPESConfig


def test_registered_under_learner() -> None:
    assert "learner" in benchmarks.names()
    assert benchmarks.get("learner") is bench.run


def test_synthetic_result_is_a_walk_through_the_tiles() -> None:
    still = bench.synthetic_result(np.zeros(120))
    assert still.fitness == 1 / 64 and still.descriptor.sum() == 1 and still.descriptor[6, 1]
    assert still.moved is False  # moved only if some |p| > still_below (default 0)
    assert bench.synthetic_result(np.full(120, 0.005)).moved is True
    assert bench.synthetic_result(np.full(120, 0.005), still_below=0.01).moved is False
    walk = bench.synthetic_result(np.full(120, 0.9))
    assert walk.fitness == walk.descriptor.sum() / 64 > 1 / 64
    assert walk.trajectory.shape == (180, 2) and np.all(np.abs(walk.trajectory) < 1)


def test_one_learner_is_timed_to_completion() -> None:
    construct, spent, n, restarts = bench._one_learner(0, NIPESConfig(budget=40))
    assert n == 40 and restarts == 0 and construct > 0 and spent > 0
