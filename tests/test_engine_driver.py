import numpy as np
import polars as pl
import pytest

from engine_helpers import run_trivial, small_config, tables


@pytest.fixture(scope="module")
def async_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("async") / "run"
    engine, outcome = run_trivial(small_config(), out)
    return out, engine, outcome


def test_run_directory_is_complete(async_run):
    out, _, outcome = async_run
    for name in ("config.toml", "manifest.json", "evaluations.parquet", "robots.parquet", "pool.parquet", "trajectories.parquet"):
        assert (out / name).is_file(), name
    assert list((out / "segments").glob("evaluations-*.parquet"))
    assert outcome.counts["robots_finished"] == 18


def test_no_core_runs_two_evaluations_at_once(async_run):
    ev = tables(async_run[0])["evaluations"]
    assert (ev["t_ready"] <= ev["t_start"]).all() and (ev["t_start"] < ev["t_end"]).all()
    for _, group in ev.sort("t_start").group_by("core"):
        group = group.sort("t_start")
        assert (group["t_start"][1:].to_numpy() >= group["t_end"][:-1].to_numpy()).all()
    assert ev["core"].min() >= 0 and ev["core"].max() < 4


def test_fifo_never_starts_a_later_ready_evaluation_while_an_earlier_one_waits(async_run):
    ev = tables(async_run[0])["evaluations"].sort("t_start")
    t_ready, t_start = ev["t_ready"].to_numpy(), ev["t_start"].to_numpy()
    for i in range(len(ev)):
        # any evaluation that was ready strictly earlier must have started no later than this one
        waiting = (t_ready < t_ready[i]) & (t_start > t_start[i])
        assert not waiting.any()


def test_each_robot_respects_its_budget(async_run):
    ev = tables(async_run[0])["evaluations"]
    per_robot = ev.group_by("robot_id").len()
    # trivial learner: budget 30, population 10 doubling every 3 generations -> at most 30 + 20 - 1
    assert per_robot["len"].max() <= 30 + 20 - 1


def test_asynchronous_updates_wait_for_the_warm_up_then_remove_one_and_add_one(async_run):
    out, engine, _ = async_run
    t = tables(out)
    pool, robots = t["pool"], t["robots"]
    P = 6
    sizes = pool.group_by("update").len().sort("update")["len"].to_list()
    assert all(s == P for s in sizes)  # the warm-up update sees exactly P; later ones remove one of P + 1
    entered = pool.group_by("update").agg(pl.col("entered").first()).sort("update")["entered"].to_list()
    assert entered == list(range(P, P + len(entered)))
    # no child is born before all P initial robots entered the pool; then exactly P at once
    last_initial = robots.filter(pl.col("born_update") == -1)["learn_end"].max()
    children = robots.filter(pl.col("born_update") >= 0)
    assert children["born_at"].min() == last_initial
    assert children.filter(pl.col("born_update") == 0).height == P
    members = pool.group_by("update", maintain_order=True).agg(pl.col("robot_id")).sort("update")["robot_id"].to_list()
    for before, after in zip(members, members[1:]):
        assert len(set(before) - set(after)) == 1 and len(set(after) - set(before)) == 1
    assert children.filter(pl.col("born_update") >= 1).group_by("born_update").len()["len"].to_list() == [1] * (len(entered) - 1)


def test_children_of_the_update_that_ended_the_run_are_recorded_never_learning(async_run):
    out, engine, outcome = async_run
    t = tables(out)
    robots, pool = t["robots"], t["pool"]
    last = pool["update"].max()
    born_last = robots.filter(pl.col("born_update") == last)
    assert born_last.height == 1  # N = 1: the update triggered by the 18th robot made one child
    assert born_last["learn_start"].is_nan().all() and born_last["pool_index"].to_list() == [-1]
    assert not t["evaluations"]["robot_id"].is_in(born_last["robot_id"].to_list()).any()
    assert outcome.counts["robots_born"] == robots.height == robots["robot_id"].max() + 1


@pytest.mark.parametrize("removal", ["worst", "oldest"])
def test_synchronous_updates_keep_best_or_youngest(tmp_path, removal):
    P = 5
    cfg = small_config(evolution={"pool_size": P, "n_sync": P, "removal": removal}, stop={"robots": 20})
    out = tmp_path / "run"
    run_trivial(cfg, out)
    t = tables(out)
    robots = t["robots"]
    updates = t["pool"].group_by("update", maintain_order=True).agg(pl.col("robot_id"), pl.col("time").first()).sort("update")
    fitness = dict(zip(robots["robot_id"], robots["fitness"]))
    by_entry = robots.filter(pl.col("pool_index") >= 0).sort("pool_index")
    assert updates.height == 4
    prev: list[int] = []
    for k, row in enumerate(updates.iter_rows(named=True)):
        entered = by_entry.filter((pl.col("pool_index") >= k * P) & (pl.col("pool_index") < (k + 1) * P))
        newcomers = entered["robot_id"].to_list()
        assert len(newcomers) == P
        # the update happens when the P-th of them finished, never before
        assert entered["learn_end"].max() == pytest.approx(row["time"])
        members = row["robot_id"]
        assert len(members) == P
        if removal == "worst":
            kept = sorted(prev + newcomers, key=lambda r: -fitness[r])[:P]
            assert sorted(fitness[r] for r in members) == sorted(fitness[r] for r in kept)
        else:
            assert sorted(members) == sorted(newcomers)  # the youngest P
        prev = members


def test_synchronous_runs_idle_cores_more_than_asynchronous(tmp_path):
    base = dict(cluster={"cores": 24}, stop={"robots": 24}, cost={"model": "lognormal", "lognormal": {"mean_s": 1.0, "sigma": 0.8}})
    _, sync = run_trivial(small_config(evolution={"pool_size": 6, "n_sync": 6}, **base), None)
    _, asyn = run_trivial(small_config(evolution={"pool_size": 6, "n_sync": 1}, **base), None)
    assert sync.counts["mean_core_utilisation"] < asyn.counts["mean_core_utilisation"]


@pytest.mark.parametrize("profile, n_sync", [("paper", 1), ("reference", 1), ("reference", 6)])
def test_same_seed_same_records_inline_and_processes(tmp_path, async_run, profile, n_sync):
    cfg = small_config(profile=profile, evolution={"n_sync": n_sync})
    if profile == "paper":
        ref = tables(async_run[0])
    else:  # the reference's update sequence (N = P: its stalled pool and init_next_pop breeding)
        run_trivial(cfg, tmp_path / "inline")
        ref = tables(tmp_path / "inline")
    for workers in (1, 2):
        out = tmp_path / f"p{workers}"
        run_trivial(cfg, out, executor="process", workers=workers)
        other = tables(out)
        for name, frame in ref.items():
            assert frame.equals(other[name]), (name, workers)


def test_different_seeds_differ(tmp_path):
    _, a = run_trivial(small_config(seed=1), None)
    _, b = run_trivial(small_config(seed=2), None)
    assert a.counts != b.counts


def test_stop_on_evaluations_and_virtual_time(tmp_path):
    _, by_evals = run_trivial(small_config(stop={"robots": 0, "evaluations": 100}), None)
    assert by_evals.counts["evaluations"] == 100 and by_evals.counts["stop_reason"] == "evaluations"
    _, by_time = run_trivial(small_config(stop={"robots": 0, "virtual_time": 20.0}), None)
    assert by_time.counts["virtual_makespan_s"] == pytest.approx(20.0)
    assert by_time.counts["stop_reason"] == "virtual_time"


def test_an_interruption_a_library_swallows_still_stops_the_run(tmp_path) -> None:
    """The signal handler raises once and ignores later signals while that interruption's clean-up runs;
    a bare ``except:`` in third-party code (pycma has some on the run's path) would swallow it and the run
    would go on, deaf. The driver raises it again at the next ask."""
    import os
    import signal
    import time

    from asyncevo import interrupts
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.executors.inline import InlineExecutor
    from asyncevo.engine import Engine
    from asyncevo.learning.trivial import trivial_factory
    from asyncevo.runner import engine_parts

    class Swallowing(TrivialEvaluator):
        calls = 0

        def evaluate(self, request):
            Swallowing.calls += 1
            if Swallowing.calls == 5:
                try:
                    os.kill(os.getpid(), signal.SIGTERM)
                    time.sleep(5)  # the handler raises Interrupted here
                except:  # noqa: E722 -- what a library does
                    pass
            return super().evaluate(request)

    previous = {s: signal.getsignal(s) for s in interrupts.SIGNALS}
    interrupts.install()
    try:
        config = small_config(stop={"robots": 6})
        with InlineExecutor(Swallowing) as ex:
            engine = Engine(config, engine_parts(config, ex, None, learner_factory=trivial_factory(budget=30)))
            with pytest.raises(interrupts.Interrupted) as err:
                engine.run()
        assert err.value.signum == signal.SIGTERM
        stopped_at = Swallowing.calls
        Swallowing.calls = 10**9  # no signal this time: the whole run's evaluations
        with InlineExecutor(Swallowing) as ex:
            whole = Engine(config, engine_parts(config, ex, None, learner_factory=trivial_factory(budget=30))).run()
        assert stopped_at < whole.counts["evaluations"]  # it stopped soon after, not after the whole run
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
