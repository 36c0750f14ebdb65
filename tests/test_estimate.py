"""The cost estimate's rule: evaluations from budget, population, P and the stop; real time on J slots."""

import pytest

from asyncevo.config import config_from_dict
from asyncevo.estimate import (COSTS, MEASURED_SWEEPS, MEASURED_TOLERANCE, RUN_START_S, STILL_SHARE, SUMMARY_S_PER_RUN, cpu_s_per_evaluation,
                               duration_text, estimate_run, estimate_sweep, estimate_virtual, evaluations_per_robot, expected_evaluations,
                               pool_updates, pybullet_cpu_s, real_time)


def config(n_sync: int = 1, **stop):
    return config_from_dict({"evolution": {"pool_size": 10, "n_sync": n_sync}, "learning": {"pop_size": 10, "budget": 200},
                             "task": {"evaluator": "kinematic"}, "stop": {"robots": 100, **stop}})


def test_evaluations_follow_the_documented_rule():
    per = (1 - STILL_SHARE) * 200 + STILL_SHARE * 110  # still robots: 51 dropped evaluations are about half of theirs, 102 -> 110
    assert evaluations_per_robot(config()) == pytest.approx(per)
    assert expected_evaluations(config()) == pytest.approx((100 + 9 / 2) * per)  # N = 1: the other 9 learners part-way, half done
    assert expected_evaluations(config(10)) == pytest.approx(100 * per)  # N = P stopping on an update: nobody is learning
    assert expected_evaluations(config(10, robots=95)) == pytest.approx((95 + 5 / 2) * per)  # 5 of the batch of 10 still learning
    assert expected_evaluations(config(evaluations=500)) == 500
    assert expected_evaluations(config(robots=0, virtual_time=60.0)) is None
    assert estimate_run(config(robots=0, virtual_time=60.0)).cpu_s is None


def test_cpu_time_is_the_measured_cost_per_evaluation_plus_the_start():
    est = estimate_run(config())
    assert est.cpu_s == pytest.approx(RUN_START_S + est.evaluations * COSTS["kinematic"]["cpu_s"])
    pybullet = config_from_dict({**config().to_dict() | {"task": {"evaluator": "pybullet"}}, "learning": {"pop_size": 10, "budget": 200}})
    assert 0.06 <= pybullet_cpu_s(pybullet) <= 0.32  # the PyBullet range the body model was fitted to
    assert cpu_s_per_evaluation(pybullet) == pybullet_cpu_s(pybullet)


def test_real_time_starts_the_runs_in_order_on_the_first_free_slot_then_summarises():
    summary = SUMMARY_S_PER_RUN
    assert real_time([2.0, 3.0, 2.0, 3.0], 2) == pytest.approx(6.0 + 4 * summary)  # longest first would say 5
    assert real_time([3.0, 3.0, 2.0, 2.0, 2.0], 2) == pytest.approx(7.0 + 5 * summary)
    assert real_time([5.0], 4) == pytest.approx(5.0 + summary)
    sweep = estimate_sweep([config(), config()], 2)
    assert sweep.real_s == pytest.approx(sweep.cpu_s / 2 + 2 * summary) and sweep.runs == 2


@pytest.mark.parametrize("path", sorted(MEASURED_SWEEPS))
def test_the_estimate_agrees_with_the_sweeps_measured_on_the_quiet_machine(path):
    from pathlib import Path

    from asyncevo.sweep import Sweep

    measured = MEASURED_SWEEPS[path]
    points = Sweep.from_toml(Path(__file__).resolve().parents[1] / path).points()
    estimate = estimate_sweep([p.config for p in points], measured["jobs"]).real_s
    assert abs(estimate / measured["real_s"] - 1.0) <= MEASURED_TOLERANCE, (estimate, measured)


def test_durations_read_well():
    assert duration_text(42) == "42 s" and duration_text(720) == "12 min" and duration_text(3.4 * 3600) == "3.4 h"
    assert duration_text(3 * 86400) == "3.0 days"


def trivial_run_config(n_sync: int, update_s: float, cost: dict | None = None):
    return config_from_dict({"seed": 3, "evolution": {"pool_size": 6, "n_sync": n_sync}, "learning": {"pop_size": 4, "budget": 12},
                             "task": {"evaluator": "trivial"}, "cluster": {"cores": 8, "update_s": update_s},
                             "cost": cost or {"model": "fixed", "fixed": {"duration_s": 1.0}}, "stop": {"robots": 18}})


def test_the_masters_time_is_virtual_its_load_counted_and_the_real_time_unchanged():
    slow_master = trivial_run_config(1, 5.0)
    assert estimate_run(slow_master) == estimate_run(trivial_run_config(1, 0.0))  # evaluations and CPU (real) time unchanged
    est = estimate_virtual(slow_master)
    assert est.updates == pool_updates(18, 6, 1, "fill") == 13 and est.master_s == 13 * 5.0
    assert est.cores == 8 and est.cores_s == pytest.approx(expected_evaluations(slow_master) * 1.0 / 8)
    assert est.virtual_s == max(est.cores_s, est.master_s) and est.master_bound
    sync = estimate_virtual(trivial_run_config(6, 5.0))
    assert sync.synchronous and sync.virtual_s == pytest.approx(sync.cores_s + sync.master_s)  # nothing learns while the master works
    assert not estimate_virtual(trivial_run_config(1, 0.0)).master_bound
    assert estimate_virtual(trivial_run_config(1, 5.0, {"model": "measured"})) is None  # real CPU time: no virtual duration is known beforehand


@pytest.mark.parametrize("n_sync, update_s", [(1, 5.0), (6, 5.0), (3, 2.0)])
def test_a_master_said_to_be_the_bottleneck_is_one_in_a_real_run(tmp_path, n_sync, update_s):
    """The same run with and without the master's cost: where the estimate calls the master the
    bottleneck, it makes the run at least 1.5 x longer; where not (and N < P: the master works while
    others learn), at most 1.2 x; it never adds more than its load. The cores' time (with the run's own
    evaluation count) is never more than the makespan, and the estimate is within 1.5 x of it."""
    from asyncevo.runner import run

    config = trivial_run_config(n_sync, update_s)
    slow = run(config, tmp_path / "slow")
    free = run(trivial_run_config(n_sync, 0.0), tmp_path / "free")
    est = estimate_virtual(config, evaluations=slow["evaluations"])
    assert est.cores_s <= free["virtual_makespan_s"] + 1e-9 and est.cores_s <= slow["virtual_makespan_s"] + 1e-9
    ratio = slow["virtual_makespan_s"] / free["virtual_makespan_s"]
    assert ratio >= 1.5 if est.master_bound else (est.synchronous or ratio <= 1.2), (est, slow["virtual_makespan_s"], free["virtual_makespan_s"])
    assert slow["virtual_makespan_s"] - free["virtual_makespan_s"] <= est.master_s + 1e-9
    assert est.virtual_s / 1.5 <= slow["virtual_makespan_s"] <= est.virtual_s * 1.5


def test_a_cost_model_that_cannot_be_built_here_gives_no_virtual_estimate(tmp_path):
    """A report read where the run's trace file is gone: no virtual time, and no master warning, not an error."""
    from asyncevo.design import master_warnings

    trace = tmp_path / "times.csv"
    trace.write_text("eval,id,start_us,end_us\n0,0,0,2000000\n1,1,0,4000000\n")
    config = trivial_run_config(1, 50.0, {"model": "trace", "trace": {"path": str(trace)}})
    assert estimate_virtual(config).cores_s == pytest.approx(expected_evaluations(config) * 3.0 / 8) and master_warnings([config])
    trace.unlink()
    assert estimate_virtual(config) is None and master_warnings([config]) == []
