"""NIP-ES: novelty-driven increasing-population evolution strategy, as ask/tell over single evaluations.

The learner holds no clock. The engine calls:

- ``ask() -> list[Candidate]``: the candidates of the current generation, the *first* time it is called
  for that generation; afterwards ``[]`` until every one of them has been told (asking again never
  samples anything new), and ``[]`` forever once ``done``. The next generation is sampled by the
  first ``ask()`` after the current one closed.
- ``tell(candidate_id, result) -> tuple[Scored, ...]``: one ``EvalResult``, in any order. The call
  that delivers the generation's last result closes it and returns one :class:`Scored` per candidate
  (novelty, objective, rank -- what the engine records); other calls return ``()``.

Closing a generation processes its candidates in candidate-id order, so the learner's state does not
depend on the order of the tells. In that order it:

1. counts the evaluations (``n_evals``, the budget) and the dropped ones (``result.moved`` false: the
   evaluator's not-moved rule stopped them at 10 s);
2. computes the novelty of the *scored* candidates against the novelty archive + the other scored
   candidates of the generation, then applies the archive's add rule (draws from the learner's own
   generator); objective = ``r * novelty + (1 - r) * fitness``;
3. ranks the candidates -- scored ones by objective (highest first, ties by id), then any unscored
   ones in id order -- and tells pycma the ranks;
4. updates the best controller (highest fitness among scored evaluations, first one wins ties);
5. applies the stop rules, then, if not done, the stagnation tests (restart) or lowers ``r``.

With ``dropped = "ordinary"`` (the reference: ``M_NIPES::update`` tells a dropped evaluation to its
learner like any other) every candidate is scored: a dropped evaluation has its own fitness and
descriptor, is a neighbour, may join the archive and may be the best. With ``dropped = "worst"`` the
dropped ones are unscored: ranked below every moving candidate of their generation, novelty and
objective NaN, never neighbours, never in the archive, never the best (a generation with no moving
candidate then has best fitness 0 in the fitness-stagnation history). Either way dropped evaluations
count for the budget and the not-moved stop, and their descriptors count in the population-descriptor
stagnation test.

Stop rules, checked when a generation closes (``stop_reason`` is the first that holds, in this order):
``"target"`` best fitness > ``target_fitness``; ``"not_moved"`` more than ``max_not_moved`` dropped
evaluations -- in the whole run (``not_moved_count = "total"``) or in a row (``"consecutive"``, in
candidate-id order across generations; a moving evaluation resets it) -- at some point of this
generation; ``"budget"`` ``n_evals >= budget``. A generation is only started while
``n_evals < budget``, so at most ``budget + popsize - 1`` evaluations happen.

Stagnation (a restart, libcmaes' IPOP as the reference uses it: the population multiplied by
``pop_factor``, capped at ``pop_max``; a fresh CMA-ES with step size ``sigma0`` and identity
covariance whose mean is ``restart_point``: the learner's initial point x0 by default, the inherited
archive controller when there was one; ``r`` reset): sample standard deviation (ddof 1) of the
per-generation best fitness over the last ``stagnation_length`` generations of the current restart
(only once that many exist), or every dimension of the generation's descriptors (ddof 1). The fitness
test is checked first.

Best controller: ``best_params`` / ``best_descriptor`` / ``best_trajectory`` / ``best_id`` are those of
the highest-fitness scored evaluation so far; ``None`` (and ``best_fitness`` 0.0) until there is one.
Descriptors are flattened (an 8 x 8 matrix is a 64-vector; Euclidean distance); novelty uses the
``novelty_k`` nearest, or all neighbours when fewer exist. Novelty is not rescaled: with binary 8 x 8
descriptors it lies in [0, 8] while fitness lies in [0, 1], as in the reference.

Randomness: from a :class:`SeedTree`, CMA-ES samples from ``tree.rng("cma")`` and everything else (start
and restart points, the archive's add rule) from ``tree.rng("nipes")``; from a ``Generator``, from its
two ``spawn``-ed children. Equal seeds give equal candidate streams; numpy's global state is never used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import repeat
from typing import NamedTuple

import numpy as np

from asyncevo.protocols import EvalResult
from asyncevo.learning.cma_adapter import CMAAdapter
from asyncevo.learning.config import NIPESConfig
from asyncevo.learning.generation import ToldRows, count_dropped, descriptors_stagnate, score_generation
from asyncevo.learning.k_rule import SharedK
from asyncevo.learning.novelty import NoveltyArchive
from asyncevo.seeding import SeedTree


@dataclass(frozen=True, eq=False)
class Candidate:
    """One controller to evaluate: ``id`` (unique in the learner, increasing), ``params`` (read-only,
    in the bounds; the raw CMA-ES genotype with ``weights_from = "genotype"``), the learner's ``generation`` (0-based, counted across restarts) and ``restart``
    (0 = first CMA-ES run)."""

    id: int
    params: np.ndarray
    generation: int
    restart: int


def _candidates(params: np.ndarray, first: int, generation: int, restart: int) -> list[Candidate]:
    """``[Candidate(first + i, row, generation, restart) for i, row in enumerate(params)]``: the same objects,
    the fields put in the instance dict as the dataclass's ``__init__`` does, without its ``object.__setattr__``."""
    new, out = object.__new__, []
    for i, row in enumerate(params):
        c = new(Candidate)
        d = c.__dict__
        d["id"], d["params"], d["generation"], d["restart"] = first + i, row, generation, restart
        out.append(c)
    return out


class Scored(NamedTuple):
    """How the learner scored one candidate when its generation closed (``rank`` 0 = best; novelty and
    objective are NaN for an unscored dropped evaluation, ``dropped = "worst"``)."""

    id: int
    moved: bool
    fitness: float
    novelty: float
    objective: float
    rank: int


class NIPESLearner:
    """One body's controller learning run (see the module docstring for the exact rules)."""

    def __init__(self, n_params: int, rng_or_seedtree: np.random.Generator | SeedTree,
                 config: NIPESConfig = NIPESConfig(), start: np.ndarray | None = None,
                 shared_k: SharedK | None = None) -> None:
        if isinstance(n_params, bool) or not isinstance(n_params, (int, np.integer)) or n_params < 2:
            raise ValueError(f"n_params must be an integer >= 2, got {n_params!r}")
        if not isinstance(config, NIPESConfig):
            raise TypeError(f"config must be a NIPESConfig, got {type(config).__name__}")
        if isinstance(rng_or_seedtree, SeedTree):
            self._cma_rng = rng_or_seedtree.rng("cma")
            self._rng = rng_or_seedtree.rng("nipes")
        elif isinstance(rng_or_seedtree, np.random.Generator):
            self._cma_rng, self._rng = rng_or_seedtree.spawn(2)
        else:
            raise TypeError("rng_or_seedtree must be a numpy Generator or a SeedTree, "
                            f"got {type(rng_or_seedtree).__name__}")
        self.config = config
        self.shared_k = shared_k if shared_k is not None else SharedK()  # novelty_k_rule = "reference": one per run
        self.n_params = int(n_params)
        if start is not None:
            start = np.array(start, dtype=np.float64, copy=True)
            if start.shape != (self.n_params,) or not np.all(np.isfinite(start)):
                raise ValueError(f"start must be a finite vector of {self.n_params} parameters, "
                                 f"got shape {start.shape}")
            if config.weights_from == "phenotype" and (np.any(start < config.lower) or np.any(start > config.upper)):
                raise ValueError(f"start must lie in [{config.lower}, {config.upper}]")
        self.novelty_archive = NoveltyArchive(config.novelty_k, threshold=config.archive_threshold,
                                              probability=config.archive_probability)
        self._popsize = config.pop_size
        self._restart = 0
        self._generation = 0
        self._gen_in_restart = 0
        self._history: list[float] = []
        self._restart_log: list[tuple[int, str]] = []
        self._next_id = 0
        self._current: list[Candidate] = []
        self._results: dict[int, EvalResult] = {}
        self._rows: tuple[list, list, list] | None = None  # the current generation's fitness, moved, descriptor by row
        self._desc_size: int | None = None
        self._n_evals = 0
        self._dropped = 0  # what the not-moved stop compares: dropped evaluations in total or in a row
        self._done = False
        self._stop_reason: str | None = None
        self._best_id: int | None = None
        self._best_params: np.ndarray | None = None
        self._best_fitness = 0.0
        self._best_descriptor: np.ndarray | None = None
        self._best_trajectory: np.ndarray | None = None
        self._last_scores: tuple[Scored, ...] = ()
        self._x0 = start if start is not None else self._rng.uniform(config.lower, config.upper, self.n_params)
        self._x0.flags.writeable = False
        self.cma = self._new_cma(self._x0)

    def _new_cma(self, mean: np.ndarray) -> CMAAdapter:
        c = self.config
        return CMAAdapter(mean, c.sigma0, self._popsize, self._cma_rng, c.lower, c.upper, c.cma_lazy_gap,
                          c.cma_lazy_factor, genotype_mean=c.weights_from == "genotype")

    # ----------------------------------------------------------------- state the engine reads
    @property
    def done(self) -> bool:
        """True once a stop rule fired (set when a generation closes; ``ask()`` then returns ``[]``)."""
        return self._done

    @property
    def stop_reason(self) -> str | None:
        """``"target"``, ``"not_moved"`` or ``"budget"`` once done, else None."""
        return self._stop_reason

    @property
    def n_evals(self) -> int:
        """Evaluations told so far (moving and dropped)."""
        return self._n_evals + len(self._results)

    @property
    def generation(self) -> int:
        """Index of the current (open or next) generation, counted across restarts."""
        return self._generation

    @property
    def restart(self) -> int:
        """Number of restarts so far (index of the current CMA-ES run)."""
        return self._restart

    @property
    def restart_log(self) -> list[tuple[int, str]]:
        """``(generation that triggered it, "fitness" | "descriptor")`` per restart."""
        return list(self._restart_log)

    @property
    def popsize(self) -> int:
        """Population size of the current CMA-ES run."""
        return self._popsize

    @property
    def novelty_ratio(self) -> float:
        """``r`` of the current generation."""
        c = self.config
        return max(0.0, c.novelty_ratio - c.novelty_decrement * self._gen_in_restart)

    @property
    def x0(self) -> np.ndarray:
        """The learner's initial point (read-only): the inherited start, or its first uniform draw."""
        return self._x0

    @property
    def dropped_count(self) -> int:
        """Dropped evaluations as the not-moved stop counts them (total, or the current run in a row)
        at the end of the last closed generation."""
        return self._dropped

    @property
    def best_id(self) -> int | None:
        return self._best_id

    @property
    def best_params(self) -> np.ndarray | None:
        """Parameters of the best scored evaluation so far (None until there is one)."""
        return self._best_params

    @property
    def best_fitness(self) -> float:
        """Its fitness (0.0 until there is one)."""
        return self._best_fitness

    @property
    def best_descriptor(self) -> np.ndarray | None:
        return self._best_descriptor

    @property
    def best_trajectory(self) -> np.ndarray | None:
        return self._best_trajectory

    @property
    def last_scores(self) -> tuple[Scored, ...]:
        """The :class:`Scored` records of the last closed generation."""
        return self._last_scores

    def outstanding(self) -> list[Candidate]:
        """Candidates handed out by ``ask()`` whose results have not been told yet."""
        return [c for c in self._current if c.id not in self._results]

    # ----------------------------------------------------------------- ask / tell
    def ask(self) -> list[Candidate]:
        """The current generation's candidates on the first call; ``[]`` while they are out, or when done."""
        if self._done or self._current:
            return []
        geno, pheno = self.cma.ask()
        params = geno if self.config.weights_from == "genotype" else pheno
        params.flags.writeable = False
        self._current = _candidates(params, self._next_id, self._generation, self._restart)
        self._next_id += len(params)
        return list(self._current)

    def tell(self, candidate_id: int, result: EvalResult) -> tuple[Scored, ...]:
        """Record one result (any order); returns the generation's scores if this closed it, else ``()``."""
        if type(candidate_id) is not int:
            if isinstance(candidate_id, bool) or not isinstance(candidate_id, (int, np.integer)):
                raise TypeError(f"candidate ids are integers, got {candidate_id!r}")
            candidate_id = int(candidate_id)
        cur = self._current
        if not cur or not cur[0].id <= candidate_id <= cur[-1].id:
            raise KeyError(f"candidate {candidate_id} is not out for evaluation (outstanding: "
                           f"{[c.id for c in self.outstanding()]})")
        if candidate_id in self._results:
            raise ValueError(f"candidate {candidate_id} was already told")
        fitness = float(result.fitness)
        if not math.isfinite(fitness):
            raise ValueError(f"candidate {candidate_id}: fitness must be finite, got {result.fitness!r}")
        desc = result.descriptor  # made a float row when the generation closes
        size = desc.size if type(desc) is np.ndarray else np.asarray(desc).size
        if self._desc_size is None:
            self._desc_size = size
        elif size != self._desc_size:
            raise ValueError(f"candidate {candidate_id}: descriptor has {size} values, "
                             f"earlier ones {self._desc_size}")
        rows = self._rows
        if rows is None:
            lam = len(cur)
            rows = self._rows = ([0.0] * lam, [False] * lam, [None] * lam)
        row = candidate_id - cur[0].id  # rows in candidate-id order
        rows[0][row] = fitness
        rows[1][row] = bool(result.moved)
        rows[2][row] = desc
        self._results[candidate_id] = result
        if len(self._results) < len(cur):
            return ()
        return self._close()

    # ----------------------------------------------------------------- generation close
    def _close(self) -> tuple[Scored, ...]:
        c = self.config
        cands = self._current
        lam = len(cands)
        told = ToldRows.from_rows(*self._rows)
        moved, fitness, descs = told.moved, told.fitnesses, told.descriptors

        self._dropped, reached = count_dropped(moved, self._dropped, c.not_moved_count, c.max_not_moved)
        self._n_evals += lam

        scored = moved | (c.dropped == "ordinary")
        k = c.novelty_k
        if scored.any() and c.novelty_k_rule == "reference":
            k = self.shared_k.next(lam, c.novelty_k)
        novelty, objective, order, best = score_generation(told, scored, self.novelty_archive, self._rng,
                                                           self.novelty_ratio, k, c.novelty_self)
        ranks = np.empty(lam, dtype=np.int64)
        ranks[order] = np.arange(lam)
        self.cma.tell(ranks)

        if best >= 0:
            if self._best_params is None or fitness[best] > self._best_fitness:
                r = self._results[cands[best].id]
                self._best_id = cands[best].id
                self._best_params = cands[best].params
                self._best_fitness = float(fitness[best])
                self._best_descriptor = np.array(r.descriptor, copy=True)
                self._best_trajectory = np.array(r.trajectory, copy=True)
            self._history.append(float(fitness[best]))
        else:
            self._history.append(0.0)

        first = cands[0].id
        columns = (moved.tolist(), fitness.tolist(), novelty.tolist(), objective.tolist(), ranks.tolist())
        scores = tuple(map(tuple.__new__, repeat(Scored), zip(range(first, first + lam), *columns)))  # Scored(*row)
        self._last_scores = scores
        self._current = []
        self._results = {}
        self._rows = None
        closed = self._generation
        self._generation += 1

        if self._best_params is not None and self._best_fitness > c.target_fitness:
            self._stop("target")
        elif reached:
            self._stop("not_moved")
        elif self._n_evals >= c.budget:
            self._stop("budget")
        if self._done:
            return scores

        reason = None
        window = self._history[-c.stagnation_length:]
        if (c.fitness_stagnation_std is not None and len(window) == c.stagnation_length
                and np.std(window, ddof=1) <= c.fitness_stagnation_std):
            reason = "fitness"
        elif c.descriptor_stagnation_std is not None and descriptors_stagnate(descs, c.descriptor_stagnation_std):
            reason = "descriptor"
        if reason is None:
            self._gen_in_restart += 1
        else:
            self._restart_now(closed, reason)
        return scores

    def _stop(self, reason: str) -> None:
        self._done = True
        self._stop_reason = reason

    def _restart_now(self, generation: int, reason: str) -> None:
        c = self.config
        self._restart += 1
        self._restart_log.append((generation, reason))
        self._popsize = min(self._popsize * c.pop_factor, c.pop_max)
        if c.restart_point == "random":
            mean = self._rng.uniform(c.lower, c.upper, self.n_params)
        elif c.restart_point == "best" and self._best_params is not None:
            mean = self._best_params
        else:
            mean = self._x0
        self.cma = self._new_cma(mean)
        self._history = []
        self._gen_in_restart = 0
