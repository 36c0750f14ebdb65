"""Sizes that cannot fit in memory are refused with the limit computed from what the run needs."""

from __future__ import annotations

import pytest

from asyncevo.config import config_from_dict
from asyncevo.errors import UserError
from asyncevo.limits import GIB, MAX_WEIGHTS, check_fits, check_point_count, learner_bytes, own_bytes


def config(pool: int = 25, pop: int = 10, pop_max: int = 40):
    return config_from_dict({"evolution": {"pool_size": pool, "n_sync": 1}, "learning": {"pop_size": pop, "pop_max": pop_max}})


def test_a_learner_holds_its_covariance_and_candidates():
    assert learner_bytes(40, n=10) == 8 * (3 * 100 + 3 * 40 * 10)
    assert MAX_WEIGHTS > 0


def test_the_default_study_fits_and_the_limit_is_the_memory_over_one_learner():
    check_fits(config(), available=GIB)
    per = learner_bytes(40)
    with pytest.raises(UserError, match=f"at most pool_size = {GIB // per} fits with this pop_max"):
        check_fits(config(pool=1_000_000), available=GIB)


def test_a_population_too_large_for_one_learner_says_so():
    with pytest.raises(UserError, match="one learner alone needs .* lower learning.pop_size / pop_max"):
        check_fits(config(pop=10**6, pop_max=10**6), available=GIB)


def test_workers_are_bounded_by_what_is_left_after_the_learners():
    fits = (4 * GIB - 25 * learner_bytes(40)) // own_bytes()
    check_fits(config(), workers=max(fits, 1) if fits else 0, available=4 * GIB)
    with pytest.raises(UserError, match=f"--jobs {fits + 1}: each worker process needs at least .* at most --jobs {fits} fits"):
        check_fits(config(), workers=fits + 1, available=4 * GIB, flag="--jobs")


def test_sweep_points_are_measured_and_bounded():
    check_point_count(10, lambda: bytearray(1000), available=GIB)
    with pytest.raises(UserError, match="sweep: 1000000 points of about"):
        check_point_count(10**6, lambda: bytearray(10_000), available=10**6)


def test_the_reference_inputs_enlarge_the_search_dimension_the_bound_counts() -> None:
    from asyncevo.limits import max_search_weights

    assert max_search_weights("tof") == MAX_WEIGHTS < max_search_weights("reference")
    assert learner_bytes(40, max_search_weights("reference")) > learner_bytes(40)
