"""A trivial evaluator and learner: exercise the engine (benchmarks, tests) without physics or CMA-ES.

``TrivialEvaluator``: fitness and descriptor are cheap deterministic functions of the parameters and
seed; a robot whose first parameter is below ``still_below`` "does not move" (10 s of simulated time).
``TrivialLearner``: generations of ``population`` uniform random candidates until ``budget``
evaluations; population doubles every ``double_every`` generations (to exercise growing loads).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from asyncevo.evaluators.protocol import EvalRequest, EvalResult
from asyncevo.seeding import SeedTree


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

    def tell(self, candidate_id: int, result: EvalResult) -> None:
        if candidate_id not in self._open or candidate_id in self._told:
            raise KeyError(f"candidate {candidate_id} is not open")
        self._told[candidate_id] = result
        if len(self._told) < len(self._open):
            return
        scores = []
        for cid in sorted(self._open):
            res = self._told[cid]
            self.n_evals += 1
            scores.append(TrivialScore(cid, 0.0, res.fitness))
            if res.fitness > self.best_fitness:
                self.best_fitness, self.best_params = res.fitness, self._open[cid].params
                self.best_descriptor, self.best_trajectory = res.descriptor, res.trajectory
        self.last_scores = tuple(scores)
        self._open, self._told = {}, {}
        self.generation += 1
        if self.n_evals >= self.budget:
            self.stop_reason = "budget"


def trivial_factory(budget: int = 40, population: int = 10, learner_cls: type = TrivialLearner):
    """An engine learner factory making ``learner_cls`` (a TrivialLearner) learners sized for each body."""
    from asyncevo.control import n_params

    def make(robot, start, tree):
        return learner_cls(n_params(*robot.plan.controller_shape), tree, budget=budget, population=population, start=start)

    return make
