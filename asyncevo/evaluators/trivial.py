"""A trivial evaluator: exercises the engine (benchmarks, tests) without physics.

Fitness and descriptor are cheap deterministic functions of the parameters and seed; a robot whose
first parameter is below ``still_below`` "does not move" (stopped after ``stop_if_still_after``
simulated seconds). Its learner counterpart is :mod:`asyncevo.learning.trivial`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from asyncevo.evaluators.protocol import EvalRequest, EvalResult


class TrivialEvaluator:
    name = "trivial"
    batch_size = 1

    def __init__(self, still_below: float = -0.9) -> None:
        self.still_below = still_below

    def evaluate(self, request: EvalRequest) -> EvalResult:
        params = np.asarray(request.params, dtype=float)
        rng = np.random.default_rng(request.seed)
        moved = bool(params.size == 0 or params[0] >= self.still_below)
        level = float(np.clip(0.5 + 0.5 * np.tanh(params).mean() + 0.05 * rng.standard_normal(), 0.0, 1.0)) if params.size else 0.0
        descriptor = np.zeros((8, 8), dtype=bool)
        descriptor.reshape(-1)[: int(round(level * 63)) + 1] = moved
        fitness = float(descriptor.sum()) / 64.0
        trajectory = np.column_stack([np.linspace(0.6, 0.6 + level, 180), np.full(180, -0.6)])
        sim_time = request.task.duration if moved else request.task.stop_if_still_after
        return EvalResult(fitness, descriptor, trajectory, moved, sim_time, int(sim_time / 0.01))

    def evaluate_many(self, requests: Sequence[EvalRequest]) -> list[EvalResult]:
        return [self.evaluate(r) for r in requests]
