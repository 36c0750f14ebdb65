"""``engine`` benchmark: microseconds of engine overhead per evaluation (M = 64, P = 25).

The evaluator returns one precomputed result and the learner is random search, so nearly all the
time measured is the engine's: SimPy events, the ready queue, dispatch, the evolution policy's
updates (decoding children included) and, for ``with_store``, building and writing the records.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from asyncevo.config import config_from_dict, to_toml
from asyncevo.engine import Engine, InlineExecutor
from asyncevo.engine.trivial import TrivialEvaluator, trivial_factory
from asyncevo.evaluators.protocol import EvalRequest, EvalResult, TaskSettings
from asyncevo.record import RunStore


class ConstantEvaluator:
    """Returns the same result for every request (no compute at all)."""

    name = "constant"
    batch_size = 64

    def __init__(self) -> None:
        self._result = TrivialEvaluator().evaluate(EvalRequest(body=None, params=np.full(4, 0.3), seed=0, task=TaskSettings()))

    def evaluate(self, request: EvalRequest) -> EvalResult:
        return self._result

    def evaluate_many(self, requests: list[EvalRequest]) -> list[EvalResult]:
        return [self._result] * len(requests)


def _once(robots: int, store_dir: Path | None) -> tuple[float, int]:
    config = config_from_dict(
        {
            "seed": 1,
            "evolution": {"pool_size": 25, "n_sync": 1},
            "task": {"evaluator": "trivial"},
            "cluster": {"cores": 64},
            "cost": {"model": "lognormal", "mean_s": 1.0, "sigma": 0.5},
            "stop": {"robots": robots},
        }
    )
    store = None
    if store_dir is not None:
        store = RunStore(store_dir)
        store.create(to_toml(config.to_dict()), seed=1, deterministic=True)
    t0 = time.perf_counter()
    with InlineExecutor(ConstantEvaluator) as ex:
        engine = Engine(config, ex, store=store, learner_factory=trivial_factory(budget=200, population=10))
        outcome = engine.run()
    if store is not None:
        store.finalize(outcome.status, outcome.counts)
    return time.perf_counter() - t0, outcome.counts["evaluations"]


def run(quick: bool = False) -> dict[str, float]:
    robots = 50 if quick else 200
    repeats = 1 if quick else 3
    bare = []
    for _ in range(repeats):
        spent, evals = _once(robots, None)
        bare.append(spent / evals)
    stored = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            spent, evals = _once(robots, Path(tmp) / "run")
            stored.append(spent / evals)
    return {
        "overhead_us_per_eval": min(stored) * 1e6,
        "overhead_us_per_eval_no_store": min(bare) * 1e6,
        "evaluations": float(evals),
    }
