"""Executors: lazy inline batching across learners, process-pool coalescing, identical results."""

from pathlib import Path

import numpy as np
import polars as pl

from asyncevo.config import load_config
from asyncevo.executors.inline import InlineExecutor
from asyncevo.executors.process import ProcessExecutor
from asyncevo.evaluators.trivial import TrivialEvaluator
from asyncevo.evaluators.protocol import EvalRequest
from asyncevo.runner import run

ROOT = Path(__file__).resolve().parents[1]


class CountingEvaluator(TrivialEvaluator):
    """Trivial results; remembers how many requests each batched call held."""

    name = "counting"
    batch_size = 8
    calls: list[int] = []

    def evaluate_many(self, requests):
        CountingEvaluator.calls.append(len(requests))
        return [self.evaluate(r) for r in requests]


def requests(n, start=0):
    return [EvalRequest(body=None, params=np.full(3, 0.05 * (start + i) - 0.5), seed=start + i, eval_id=start + i) for i in range(n)]


def test_inline_batches_pending_groups_of_many_learners_lazily():
    CountingEvaluator.calls = []
    ex = InlineExecutor(CountingEvaluator)
    ra, rb, rc = requests(4), requests(4, 4), requests(4, 8)
    a, b, c = ex.submit(ra), ex.submit(rb), ex.submit(rc)
    assert CountingEvaluator.calls == []  # nothing computed until a core needs a result
    first = a[0].result()[0]
    assert CountingEvaluator.calls == [8]  # a and b together, c would overflow the batch
    assert np.array_equal(b[3].result()[0].trajectory, TrivialEvaluator().evaluate(rb[3]).trajectory)
    c[0].result()
    assert CountingEvaluator.calls == [8, 4]
    assert np.array_equal(first.trajectory, TrivialEvaluator().evaluate(ra[0]).trajectory)


def test_process_pool_gives_each_handle_its_own_result_when_coalescing():
    with ProcessExecutor(TrivialEvaluator, workers=2, batch_size=16) as ex:
        handles = [h for k in range(6) for h in ex.submit(requests(5, 5 * k))]
        got = [h.result()[0].fitness for h in handles]
    expected = [TrivialEvaluator().evaluate(r).fitness for k in range(6) for r in requests(5, 5 * k)]
    assert got == expected


def test_kinematic_runs_are_identical_inline_and_in_processes(tmp_path):
    cfg = load_config(ROOT / "scenarios" / "quickstart.toml", sets=["task.evaluator=kinematic", "evolution.pool_size=4", "stop.robots=6", "learning.budget=20"])
    run(cfg, tmp_path / "inline", executor="inline")
    run(cfg, tmp_path / "process", executor="process", workers=2)
    for table in ("evaluations", "robots", "pool", "trajectories", "unfinished"):
        assert pl.read_parquet(tmp_path / "inline" / f"{table}.parquet").equals(pl.read_parquet(tmp_path / "process" / f"{table}.parquet")), table
