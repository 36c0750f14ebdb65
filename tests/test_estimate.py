"""The cost estimate's rule: evaluations from budget, population, P and the stop; real time on J slots."""

import pytest

from asyncevo.config import config_from_dict
from asyncevo.estimate import (COSTS, RUN_START_S, STILL_SHARE, cpu_s_per_evaluation, duration_text, estimate_run, estimate_sweep,
                               evaluations_per_robot, expected_evaluations, pybullet_cpu_s, real_time)


def config(**stop):
    return config_from_dict({"evolution": {"pool_size": 10, "n_sync": 1}, "learning": {"pop_size": 10, "budget": 200},
                             "task": {"evaluator": "kinematic"}, "stop": {"robots": 100, **stop}})


def test_evaluations_follow_the_documented_rule():
    per = (1 - STILL_SHARE) * 200 + STILL_SHARE * 60  # still robots stop after 51 dropped evaluations, rounded to a generation
    assert evaluations_per_robot(config()) == pytest.approx(per)
    assert expected_evaluations(config()) == pytest.approx((100 + 5) * per)
    assert expected_evaluations(config(evaluations=500)) == 500
    assert expected_evaluations(config(robots=0, virtual_time=60.0)) is None
    assert estimate_run(config(robots=0, virtual_time=60.0)).cpu_s is None


def test_cpu_time_is_the_measured_cost_per_evaluation_plus_the_start():
    est = estimate_run(config())
    assert est.cpu_s == pytest.approx(RUN_START_S + est.evaluations * COSTS["kinematic"]["cpu_s"])
    pybullet = config_from_dict({**config().to_dict() | {"task": {"evaluator": "pybullet"}}, "learning": {"pop_size": 10, "budget": 200}})
    assert 0.06 <= pybullet_cpu_s(pybullet) <= 0.32  # the PyBullet range the body model was fitted to
    assert cpu_s_per_evaluation(pybullet) == pybullet_cpu_s(pybullet)


def test_real_time_deals_the_longest_runs_first_to_the_least_busy_slot():
    assert real_time([2.0, 3.0, 2.0, 3.0], 2) == 5.0 and real_time([3.0, 3.0, 2.0, 2.0, 2.0], 2) == 7.0
    assert real_time([5.0], 4) == 5.0
    sweep = estimate_sweep([config(), config()], 2)
    assert sweep.real_s == pytest.approx(sweep.cpu_s / 2) and sweep.runs == 2


def test_durations_read_well():
    assert duration_text(42) == "42 s" and duration_text(720) == "12 min" and duration_text(3.4 * 3600) == "3.4 h"
    assert duration_text(3 * 86400) == "3.0 days"
