"""The master's time per pool update (``cluster.update_s``): one update at a time, children after it."""

from __future__ import annotations

import polars as pl
import pytest

from asyncevo.cli import main
from asyncevo.engine.master import Master
from asyncevo.retime import retime_run
from asyncevo.verify import verify
from engine_helpers import run_trivial, small_config, tables
from test_retime import BASE


def test_instantaneous_updates_start_children_at_once():
    master = Master(0.0)
    assert [master.children_start(t) for t in (0.0, 1.5, 1.5, 7.0)] == [0.0, 1.5, 1.5, 7.0]


def test_updates_take_the_master_one_at_a_time():
    master = Master(2.0)
    # three updates at t = 1 queue behind each other; one at t = 20 finds the master free
    assert [master.children_start(t) for t in (1.0, 1.0, 1.0, 20.0)] == [3.0, 5.0, 7.0, 22.0]


def _run(tmp_path, name, update_s, n_sync):
    config = small_config(evolution={"pool_size": 4, "n_sync": n_sync}, task={"evaluator": "trivial"}, cluster={"cores": 64, "update_s": update_s},
                          cost={"model": "fixed", "fixed": {"duration_s": 1.0}}, stop={"robots": 16})
    engine, outcome = run_trivial(config, tmp_path / name, budget=4)
    return tables(tmp_path / name), outcome


def test_children_start_when_the_master_has_finished_their_update(tmp_path):
    t, _ = _run(tmp_path, "async", 5.0, 1)
    pool, ev = t["pool"], t["evaluations"]
    updates = pool.group_by("update").agg(pl.col("time").first()).sort("update")["time"].to_list()
    starts = ev.group_by("robot_id").agg(pl.col("t_start").min()).sort("t_start")["t_start"].to_list()
    later = sorted(set(round(s, 9) for s in starts if s > 0))  # distinct start times of children
    assert len(later) > 3, "children were born"
    # the first children start one master period after the first update, and the children of later
    # updates at least one master period after the previous ones (the master does one update at a time)
    assert later[0] == pytest.approx(updates[0] + 5.0)
    assert all(b - a >= 5.0 - 1e-9 for a, b in zip(later, later[1:])), later


def test_the_master_makes_synchrony_cheaper_in_time(tmp_path):
    """With expensive updates N = P reaches 16 robots sooner than N = 1 (it pays the master per P robots)."""
    _, slow = _run(tmp_path, "n1", 5.0, 1)
    _, fast = _run(tmp_path, "np", 5.0, 4)
    _, free = _run(tmp_path, "free", 0.0, 1)
    assert fast.counts["virtual_makespan_s"] < slow.counts["virtual_makespan_s"]
    assert free.counts["virtual_makespan_s"] < fast.counts["virtual_makespan_s"]


def test_a_run_with_a_master_cost_verifies_and_retimes_on_its_own_cluster(tmp_path):
    run = tmp_path / "run"
    assert main(["run", *BASE, "--out", str(run), "--set", "stop.robots=20", "--set", "cluster.update_s=0.7", "--set", "cost.model=lognormal"]) == 0
    report = verify(run)
    assert report.ok, report.problems
    schedules, info = retime_run(run, [16])
    recorded = pl.read_parquet(run / "evaluations.parquet").select("eval_id", "core", "t_start", "t_end")
    mine = schedules[0].jobs.filter(pl.col("completed")).select("eval_id", "core", "t_start", "t_end")
    assert recorded.equals(mine)


def test_update_s_must_not_be_negative():
    with pytest.raises(Exception, match="update_s"):
        small_config(cluster={"update_s": -1.0})
