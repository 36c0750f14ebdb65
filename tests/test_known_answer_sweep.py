"""A sweep whose answer is known by construction, run through the real engine and learner
(``asyncevo.sweep`` from Python: the runner, the SimPy cluster, NIP-ES, the records, then the answer
table that ``Sweep.run`` writes itself)."""

from __future__ import annotations

from pathlib import Path

import polars as pl

import asyncevo
from asyncevo.config import read_toml
from asyncevo.report.metrics import SIGNALS
from asyncevo.sweep import Sweep

ROOT = Path(__file__).resolve().parents[1]
P, LAMBDA = 4, 4  # pool size; candidates per learner generation (= the learning budget: one generation per robot)


def test_n1_wins_at_large_m_when_learning_times_are_heavy_tailed(tmp_path):
    """Why N = 1 must win at M = 64 (known by construction, not by measurement):

    - *Fitness is a function of how many robots have finished.* Under ``removal = "worst"`` the pool
      keeps the P fittest robots that ever entered, and the trivial evaluator's fitness does not depend
      on N or on time (a deterministic function of the learner's seeded candidates), so the pool mean
      after k robots entered is the mean of the best P of k draws: it rises with k, whatever N.
    - *N = 1 finishes more robots per virtual second.* With M = 64 >= P x lambda = 16 cores no
      evaluation ever queues, and a robot's learning time is the longest of its lambda evaluation times
      (one learner generation). The ``lognormal`` cost model with sigma = 1.5 makes those times
      heavy-tailed. N = 1 starts a new robot the moment one finishes; N = P starts the next generation
      only when the slowest of its P robots is done, so its robots take E[max of P learning times],
      several times the mean. Every target above the start-up pool is therefore reached sooner by N = 1.

    The targets are the default rule's (above every run's start-up pool, at or below most runs' end):
    the test also checks that the rule gives targets that measure N here."""
    base = read_toml(ROOT / "scenarios" / "quickstart.toml")
    sets = {"task.evaluator": "trivial", "evolution.pool_size": P, "evolution.removal": "worst", "learning.pop_size": LAMBDA,
            "learning.budget": LAMBDA, "cost.model": "lognormal", "cost.lognormal.mean_s": 1.0, "cost.lognormal.sigma": 1.5, "stop.robots": 60}
    spec = Sweep(base=base, sets=sets, grid={"evolution.n_sync": [1, P], "cluster.cores": [64]}, seeds=[1, 2, 3])
    out = tmp_path / "sweep"
    study = asyncevo.sweep(spec, out, progress=False)  # from Python: Sweep.run writes the answer table itself
    assert study.summary.height == 6
    answer = pl.read_parquet(out / "answer.parquet")
    assert pl.read_csv(out / "answer.csv").height == answer.height and (out / "time_to_target.parquet").is_file()
    mean = answer.filter(pl.col("signal") == "mean")
    assert mean.height == 2  # the default rule's two targets: halfway and L
    assert mean["best_n"].to_list() == [1, 1], mean
    assert (mean["reference_n"] == P).all() and (mean["speedup"] > 1.5).all(), mean
    assert (mean["n_best"] == 3).all() and (mean["censored_best"] == 0).all()
    ttt = pl.read_parquet(out / "time_to_target.parquet").filter(pl.col("signal") == "mean")
    assert ttt.height == 6 * 2
    for row in ttt.iter_rows(named=True):  # the rule's targets measure N: no run reached one at its first pool update
        first_update = float(pl.read_parquet(out / row["run"] / "pool.parquet")["time"].min())
        assert row["time_s"] > first_update, row
    assert set(answer["signal"].to_list()) <= set(SIGNALS)


def test_np_wins_when_the_master_pays_for_every_pool_update(tmp_path):
    """Why N = P must win (known by construction):

    - *Fitness is a function of how many robots have finished*, as above (``removal = "worst"``, the
      trivial evaluator), and the pool mean is read at pool updates.
    - *The master is the bottleneck.* Every evaluation takes 1 s (``cost.model = "fixed"``) and no
      evaluation queues (M = 64 >= P x lambda), but every pool update keeps the master busy for
      ``cluster.update_s = 10`` s, one update at a time, and an update's children start only when the
      master is done with it. N = 1 pays the master once per robot: at most one robot per 10 s enters
      the pool. N = P pays once per P robots: P robots per (10 + 1) s. So every target above the
      start-up pool is reached sooner by N = P (after the start-up, which both share, about P x 10 / 11 ~
      3.6 times as many robots per second)."""
    base = read_toml(ROOT / "scenarios" / "quickstart.toml")
    sets = {"task.evaluator": "trivial", "evolution.pool_size": P, "evolution.removal": "worst", "learning.pop_size": LAMBDA,
            "learning.budget": LAMBDA, "cost.model": "fixed", "cost.fixed.duration_s": 1.0, "cluster.update_s": 10.0, "stop.robots": 40}
    spec = Sweep(base=base, sets=sets, grid={"evolution.n_sync": [1, P], "cluster.cores": [64]}, seeds=[1, 2, 3])
    out = tmp_path / "sweep"
    asyncevo.sweep(spec, out, progress=False)
    mean = pl.read_parquet(out / "answer.parquet").filter(pl.col("signal") == "mean")
    assert mean.height >= 1
    assert (mean["best_n"] == P).all(), mean
    assert (mean["speedup"] == 1.0).all()  # the best N is the reference itself
    ttt = pl.read_parquet(out / "time_to_target.parquet").filter(pl.col("signal") == "mean")
    for target in mean["target"].to_list():
        at = ttt.filter(pl.col("target") == target)
        slow, fast = (at.filter(pl.col("n_sync") == n)["time_s"].median() for n in (1, P))
        assert slow > 1.5 * fast, (target, slow, fast)  # the start-up (the same for both) dilutes the ratio
