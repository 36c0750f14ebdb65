"""The study benchmark's instrumentation: every part is timed, and the parts make up the total."""

import pytest

from asyncevo.benchmarks import REGISTRY
from asyncevo.benchmarks.study import measure, study_config


def test_study_breakdown_covers_every_part_and_adds_up():
    figures = measure(study_config(robots=6, pool_size=4, budget=20))
    parts = ["evaluator", "learner", "policy", "records", "engine"]
    assert figures["evaluations"] > 0 and figures["robots"] >= 6
    for part in parts[:-1]:
        assert figures[f"{part}_us_per_eval"] > 0, part
    assert sum(figures[f"{p}_us_per_eval"] for p in parts) == pytest.approx(figures["timed_cpu_us_per_eval"])
    assert figures["engine_us_per_eval"] > 0
    # the timed run costs more than the plain one only by its timers (no wall-clock bound: a ratio of CPU times)
    assert figures["cpu_us_per_eval"] > 0 and figures["timed_cpu_us_per_eval"] > 0.5 * figures["cpu_us_per_eval"]
    assert figures["evaluator_us_per_eval"] > figures["records_us_per_eval"]  # the kinematic model dominates


def test_study_is_registered():
    assert "study" in REGISTRY and "cost" in REGISTRY


def test_the_study_config_is_the_fixed_agw_run():
    config = study_config(100)
    assert (config.evolution.pool_size, config.evolution.n_sync, config.evolution.removal, config.evolution.objective) == (25, 1, "worst", "goal")
    assert config.task.evaluator == "kinematic" and config.stop.robots == 100 and config.nipes().budget == 200
    assert config.cost.model == "body"
