"""A trivial learner: exercises the engine (benchmarks, tests) without CMA-ES.

Generations of ``population`` uniform random candidates until ``budget`` evaluations; the population
doubles every ``double_every`` generations (to exercise growing loads). It has the NIP-ES learner's
ask/tell surface (:class:`asyncevo.protocols.Learner`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from asyncevo.protocols import EvalResult
from asyncevo.seeding import SeedTree


@dataclass(frozen=True)
class TrivialCandidate:
    id: int
    params: np.ndarray
    generation: int
    restart: int


@dataclass(frozen=True)
class TrivialScore:
    id: int
    novelty: float
    objective: float


class TrivialLearner:
    """Random search with the NIP-ES learner's ask/tell surface."""

    def __init__(self, n_params: int, tree: SeedTree, budget: int = 40, population: int = 10, double_every: int = 3, start=None) -> None:
        self.rng = tree.rng("trivial")
        self.n_params, self.budget, self.population, self.double_every = n_params, budget, population, double_every
        self.n_evals = 0
        self.generation = 0
        self._open: dict[int, TrivialCandidate] = {}
        self._told: dict[int, EvalResult] = {}
        self._next = 0
        self.best_fitness = -np.inf
        self.best_params = None
        self.best_descriptor = None
        self.best_trajectory = None
        self.best_id: int | None = None
        self.stop_reason = ""
        self.last_scores: tuple[TrivialScore, ...] = ()

    @property
    def done(self) -> bool:
        return bool(self.stop_reason)

    def ask(self) -> list[TrivialCandidate]:
        if self._open or self.done:
            return []
        size = self.population * 2 ** (self.generation // self.double_every)
        params = self.rng.uniform(-1, 1, (size, self.n_params))
        cands = [TrivialCandidate(self._next + i, params[i], self.generation, self.generation // self.double_every) for i in range(size)]
        self._next += size
        self._open = {c.id: c for c in cands}
        return cands

    def tell(self, candidate_id: int, result: EvalResult) -> tuple[TrivialScore, ...]:
        """Record one result; the tell that closes the generation returns its scores, others ``()``."""
        if candidate_id not in self._open or candidate_id in self._told:
            raise KeyError(f"candidate {candidate_id} is not open")
        self._told[candidate_id] = result
        if len(self._told) < len(self._open):
            return ()
        scores = []
        for cid in sorted(self._open):
            res = self._told[cid]
            self.n_evals += 1
            scores.append(TrivialScore(cid, 0.0, res.fitness))
            if res.fitness > self.best_fitness:
                self.best_fitness, self.best_params, self.best_id = res.fitness, self._open[cid].params, cid
                self.best_descriptor, self.best_trajectory = res.descriptor, res.trajectory
        self.last_scores = tuple(scores)
        self._open, self._told = {}, {}
        self.generation += 1
        if self.n_evals >= self.budget:
            self.stop_reason = "budget"
        return self.last_scores


def trivial_factory(budget: int = 40, population: int = 10, learner_cls: type = TrivialLearner) -> Callable[..., TrivialLearner]:
    """An engine learner factory making ``learner_cls`` (a TrivialLearner) learners sized for each body."""
    from asyncevo.control import n_params

    def make(robot: Any, start: np.ndarray | None, tree: SeedTree) -> TrivialLearner:
        return learner_cls(n_params(*robot.plan.controller_shape), tree, budget=budget, population=population, start=start)

    return make
