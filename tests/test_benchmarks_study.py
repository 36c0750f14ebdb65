"""The study benchmark's instrumentation: every part is timed, and the parts make up the total."""

import pytest

from asyncevo.benchmarks import REGISTRY
from asyncevo.benchmarks.study import measure, study_config


def test_study_breakdown_covers_every_part_and_adds_up():
    figures = measure(study_config(robots=6, pool_size=4, budget=20))
    parts = ["evaluator", "learner", "policy", "records", "gc", "timers", "engine"]
    assert figures["evaluations"] > 0 and figures["robots"] >= 6
    for part in ("evaluator", "learner", "policy", "records"):
        assert figures[f"{part}_us_per_eval"] > 0, part
    assert figures["gc_us_per_eval"] >= 0 and figures["gc_collections"] >= 0
    assert figures["timers_us_per_eval"] == pytest.approx(
        2 * (figures["timed_calls"] + figures["gc_collections"]) * figures["timer_read_us"] / figures["evaluations"])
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


def test_grid_estimate_is_the_published_grid_at_the_measured_costs():
    from asyncevo.benchmarks.study import PUBLISHED_GRID, grid_estimate_cpu_h

    # 5 x 15 x 1000 robots x 200 evaluations = 15 M evaluations; at 500 us: about 2.1 CPU hours
    assert grid_estimate_cpu_h(500.0, 200.0) == pytest.approx(5 * 15 * 1000 * 200 * 500e-6 / 3600)
    assert grid_estimate_cpu_h(250.0, 200.0) == pytest.approx(grid_estimate_cpu_h(500.0, 100.0))
    assert grid_estimate_cpu_h(500.0, 200.0, {"variants": 1, "seeds": 1, "robots": 1}) == pytest.approx(0.1 / 3600)
    assert PUBLISHED_GRID == {"variants": 5, "seeds": 15, "robots": 1000}


def test_the_published_grid_constant_matches_the_sweep_file():
    import tomllib
    from pathlib import Path

    from asyncevo.benchmarks.study import PUBLISHED_GRID

    root = Path(__file__).resolve().parents[1] / "scenarios"
    sweep = tomllib.loads((root / "sweeps" / "paper_variants.toml").read_text())
    assert len(sweep["variants"]) == PUBLISHED_GRID["variants"]
    assert sweep["replicates"] == PUBLISHED_GRID["seeds"]
    base = tomllib.loads((root / "sweeps" / sweep["base"]).resolve().read_text())
    assert base["stop"]["robots"] == PUBLISHED_GRID["robots"]


def test_study_reports_the_grid_estimate_from_its_own_figures():
    figures = measure(study_config(robots=6, pool_size=4, budget=20))
    assert figures["evals_per_robot"] == pytest.approx(figures["evaluations"] / figures["robots"])
    from asyncevo.benchmarks.study import grid_estimate_cpu_h

    assert figures["grid_estimate_cpu_h"] == pytest.approx(
        grid_estimate_cpu_h(figures["cpu_us_per_eval"], figures["evals_per_robot"]))


def test_a_collection_inside_a_timed_call_is_charged_to_the_collector():
    import gc

    from asyncevo.benchmarks.study import CpuClock, GcClock

    with GcClock() as gc_clock:
        clock = CpuClock(gc_clock)
        clock.wrap(gc.collect)()
        clock.wrap(lambda: sum(range(1000)))()
    assert gc_clock.collections >= 1 and gc_clock.spent > 0
    assert clock.calls == 2 and clock.spent >= 0.0
    assert gc.callbacks.count(gc_clock._callback) == 0  # uninstalled on exit
