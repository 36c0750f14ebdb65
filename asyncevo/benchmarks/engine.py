"""``engine`` benchmark: microseconds of engine overhead per evaluation (M = 64, P = 25).

The evaluator returns one precomputed result and the learner is random search. The time of a whole
run is split, per evaluation, into the learner's ask/tell (``learner_us_per_eval``), the evolution
policy's pool updates — mating, mutating and decoding children — (``policy_us_per_eval``) and the rest,
the engine's own work: SimPy events, ready queue, dispatch, cost model, executor hand-off and, for
``overhead_us_per_eval``, building and writing the records (``..._no_store`` without a run store).
``total_us_per_eval`` is everything.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from asyncevo.config import config_from_dict, to_toml
from asyncevo.engine import Engine
from asyncevo.runner import engine_parts
from asyncevo.executors.inline import InlineExecutor
from asyncevo.evaluators.trivial import TrivialEvaluator
from asyncevo.learning.trivial import TrivialLearner, trivial_factory
from asyncevo.evolution import EvolutionPolicy
from asyncevo.seeding import SeedTree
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


class _Clock:
    """Accumulates the real time spent inside wrapped calls."""

    def __init__(self) -> None:
        self.spent = 0.0

    def wrap(self, fn):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.spent += time.perf_counter() - t0

        return timed


class _TimedLearner(TrivialLearner):
    clock = _Clock()

    def ask(self):
        return self.clock.wrap(super().ask)()

    def tell(self, candidate_id, result):
        return self.clock.wrap(super().tell)(candidate_id, result)


def _once(robots: int, store_dir: Path | None) -> tuple[float, int, float, float]:
    """(seconds, evaluations, policy seconds, learner seconds) of one run."""
    config = config_from_dict(
        {
            "seed": 1,
            "evolution": {"pool_size": 25, "n_sync": 1},
            "task": {"evaluator": "trivial"},
            "cluster": {"cores": 64},
            "cost": {"model": "lognormal", "lognormal": {"mean_s": 1.0, "sigma": 0.5}},
            "stop": {"robots": robots},
        }
    )
    store = None
    if store_dir is not None:
        store = RunStore(store_dir)
        store.create(to_toml(config.to_dict()), seed=1, deterministic=True)
    policy_clock = _Clock()
    policy = EvolutionPolicy(config.evolution, SeedTree(config.seed))
    policy.finished = policy_clock.wrap(policy.finished)  # type: ignore[method-assign]
    policy.initial_population = policy_clock.wrap(policy.initial_population)  # type: ignore[method-assign]
    _TimedLearner.clock = _Clock()
    t0 = time.perf_counter()
    with InlineExecutor(ConstantEvaluator) as ex:
        engine = Engine(config, engine_parts(config, ex, store, learner_factory=trivial_factory(200, 10, _TimedLearner), policy=policy))
        outcome = engine.run()
    if store is not None:
        store.finalize(outcome.status, outcome.counts)
    return time.perf_counter() - t0, outcome.counts["evaluations"], policy_clock.spent, _TimedLearner.clock.spent


def run(quick: bool = False) -> dict[str, float]:
    robots = 50 if quick else 200
    repeats = 1 if quick else 3
    bare, stored = [], []
    for _ in range(repeats):
        bare.append(_once(robots, None))
        with tempfile.TemporaryDirectory() as tmp:
            stored.append(_once(robots, Path(tmp) / "run"))

    def engine_us(sample: tuple[float, int, float, float]) -> float:
        spent, evals, policy_s, learner_s = sample
        return (spent - policy_s - learner_s) / evals * 1e6

    best = min(stored, key=engine_us)
    spent, evals, policy_s, learner_s = best
    return {
        "overhead_us_per_eval": engine_us(best),
        "overhead_us_per_eval_no_store": min(engine_us(b) for b in bare),
        "policy_us_per_eval": policy_s / evals * 1e6,
        "learner_us_per_eval": learner_s / evals * 1e6,
        "total_us_per_eval": spent / evals * 1e6,
        "evaluations": float(evals),
    }
