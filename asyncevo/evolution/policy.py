"""The evolutionary loop as a plain object (no clock inside): pools, removal, mating, the N knob.

Two pools of size P: the learning pool (robots waiting to learn or learning) and the parents' pool
(robots that finished learning). A finished robot enters the parents' pool with age 0.

*Start-up* (``warmup``): with ``"fill"`` (the reference's ``warming_up`` phase in ``M_NIPES::update``)
nothing is removed and nobody mates until all P initial robots have entered the parents' pool; that
P-th entry triggers the first update: ages + 1, then P children (full tournaments). From then on the N
rule applies. With ``"breed"`` the N rule applies from the first robot on: early updates remove
nothing (the pool holds fewer than P) and a tournament takes all parents while there are fewer than
``tournament_size`` (a single parent gives a mutated copy).

*The N rule*: after N robots have entered the pool since the last update, the pool is updated:

1. *removal*: while the parents' pool holds more than P robots, remove in the order of the
   ``removal`` rule (:mod:`asyncevo.evolution.removal`: ``oldest``, highest age first, ties in a
   seeded random order; ``worst``, lowest fitness first, ties by ``worst_ties``);
2. every parent's age increases by one;
3. *mating*: N children, each from a tournament of ``tournament_size`` distinct parents drawn at
   random, ranked by the ``objective`` (:mod:`asyncevo.evolution.objective`: ``goal``, fitness, or
   ``novelty``, morphological novelty of the pool scored once per update before its tournaments);
   the best two are crossed over and the child mutated. A non-viable child is handled by the
   ``nonviable`` rule (:mod:`asyncevo.evolution.nonviable`: ``random``, replaced by a random viable
   genome, the reference framework's rule; ``retry``, mating retried up to 20 times first).

Removal, objective and non-viable handling are registries (one module per rule, one line each).
The policy is the one writer of its robots' life-cycle state (:mod:`asyncevo.evolution.robot`): the
engine reports ``started`` and ``finished`` (with what the learner found) and reads the rest.

Genomes are made, varied and decoded by the run's body encoding (``body_encoding``,
:mod:`asyncevo.body.encoding`). N = P is generational (the 2P are ranked), N = 1 is steady state. The controller archive shared by
all learners lives here too.

*The reference's sequence* (``update_sequence = "reference"``: ``M_NIPES::update``,
``reproduction`` and ``init_next_pop`` in experiments/mnipes_v2/M_NIPES.cpp@4ef0f145). The finishing
learner is still in the learning pool when ``reproduction`` refills it (``while(learning_pool.size() <
pop_size)``; ``clean_learning_pool`` drops it only at the next call), so an update breeds
``P - (learners + 1)`` children: P - 1 at the end of the warm-up, N afterwards, and the learning pool
holds P - 1 learners from then on. An update fires when the parents' pool holds *exactly* P + N
(``gene_pool.size() == pop_size + nbr_offsprings``); with N = P it never can (at most 2P - 1 robots:
P survivors + P - 1 learners), so the learning pool empties and ``init_next_pop`` calls
``reproduction`` directly: P children bred from all 2P - 1 robots, with no removal and no ageing.
The first of those to finish makes the pool exactly 2P: P are removed at once, ages + 1, and the
refill makes 0 children (the pool of learners already holds P - 1 + the finishing one). So the
reference's "synchronous" runs are not generational. Every step is a :class:`PoolUpdate` (the
emptied-pool breeding one with ``removed = ()``). It needs ``warmup = "fill"`` (the reference's).

*Ties of removal by worst* (``worst_ties``): :mod:`asyncevo.evolution.removal.worst`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from asyncevo.body.encoding import encoding, random_viable_with
from asyncevo.evolution.config import EvolutionConfig
from asyncevo.evolution.nonviable import NONVIABLE_RULES
from asyncevo.evolution.objective import OBJECTIVES
from asyncevo.evolution.removal import REMOVAL_RULES
from asyncevo.evolution.robot import Learned, Robot
from asyncevo.learning import ControllerArchive
from asyncevo.protocols import NonviableRule, Objective, RemovalRule
from asyncevo.seeding import SeedTree

MAX_RANDOM_TRIES = 10_000


@dataclass(frozen=True)
class PoolUpdate:
    """What one pool update did (virtual time ``time`` in seconds)."""

    index: int
    time: float
    removed: tuple[int, ...]
    children: tuple[Robot, ...]
    members: tuple[int, ...]  # the parents' pool after the update, in pool order
    entered: int  # robots that had entered the parents' pool when it happened (its trigger)


class EvolutionPolicy:
    """Parents' pool, learning pool and the N knob; every random choice from ``tree``'s streams."""

    def __init__(self, config: EvolutionConfig, tree: SeedTree) -> None:
        self.config = config
        self.n_sync = config.n_sync
        self.encoding = encoding(config.body_encoding, config.cppn_sums)
        self._rng = tree.rng("evolution", "choices")
        self._genome_rng = tree.rng("evolution", "genomes")
        self.parents: list[Robot] = []
        self.learning: list[Robot] = []
        self.archive = ControllerArchive()
        self.removal: RemovalRule = REMOVAL_RULES.load(config.removal)(config, tree)
        self.objective: Objective = OBJECTIVES.load(config.objective)(config, tree)
        self.nonviable: NonviableRule = NONVIABLE_RULES.load(config.nonviable)(config, tree)
        self.warming_up = config.warmup == "fill"
        self._next_id = 0
        self._finished_since_update = 0
        self._entered = 0
        self.updates = 0

    # -- robots -----------------------------------------------------------------------------------
    def _new_robot(self, genome, plan, parents: tuple[int, int], now: float, update: int = -1) -> Robot:
        robot = Robot(robot_id=self._next_id, genome=genome, plan=plan, parents=parents, born_at=now, born_update=update)
        self._next_id += 1
        self.learning.append(robot)
        return robot

    def _random_viable(self):
        genome, plan, _ = random_viable_with(self.encoding, self._genome_rng, MAX_RANDOM_TRIES)
        return genome, plan

    def initial_population(self, now: float = 0.0) -> list[Robot]:
        """P random viable robots, all in the learning pool."""
        if self._next_id:
            raise RuntimeError("initial_population() is called once, at the start of a run")
        return [self._new_robot(*self._random_viable(), (-1, -1), now) for _ in range(self.config.pool_size)]

    @property
    def entered(self) -> int:
        """Number of robots that entered the parents' pool so far."""
        return self._entered

    # -- the loop ---------------------------------------------------------------------------------
    def started(self, robot: Robot, now: float) -> None:
        """``robot``'s learner started at virtual time ``now`` (s)."""
        robot.learn_start = now

    def finished(self, robot: Robot, learned: Learned, now: float) -> PoolUpdate | None:
        """``robot`` finished learning at ``now`` having found ``learned``: it enters the parents'
        pool; returns the pool update when this was the N-th robot to finish since the last one."""
        if robot not in self.learning:
            raise ValueError(f"robot {robot.robot_id} is not in the learning pool")
        self.learning.remove(robot)
        robot.n_evals, robot.fitness, robot.stop_reason = learned.n_evals, learned.fitness, learned.stop_reason
        robot.best_params, robot.best_descriptor = learned.best_params, learned.best_descriptor
        robot.best_trajectory = learned.best_trajectory
        robot.learn_end = now
        robot.age = 0
        robot.pool_index = self._entered
        self._entered += 1
        self.parents.append(robot)
        if robot.best_params is not None:
            self.archive.offer(robot.plan.archive_key, robot.best_params, robot.fitness)
        self._finished_since_update += 1
        if self.config.update_sequence == "reference":
            return self._reference_step(now)
        if self.warming_up:
            if len(self.parents) < self.config.pool_size:
                return None
            self.warming_up = False
            self._finished_since_update = 0
            return self._update(now, self.config.pool_size)
        if self._finished_since_update < self.n_sync:
            return None
        self._finished_since_update = 0
        return self._update(now, self.n_sync)

    def _reference_step(self, now: float) -> PoolUpdate | None:
        """The pool update (if any) after an entry, as ``M_NIPES::update`` ran (module docstring)."""
        pool_size = self.config.pool_size
        update = None
        if self.warming_up and len(self.parents) == pool_size:
            self.warming_up = False
            update = self._update(now, max(0, pool_size - len(self.learning) - 1))
        elif not self.warming_up and len(self.parents) == pool_size + self.n_sync:
            update = self._update(now, max(0, pool_size - len(self.learning) - 1))
        if self.learning or (update is not None and update.children):
            return update
        # init_next_pop: the learning pool emptied, reproduction refills it; no removal, no ageing
        if update is None:
            return self._update(now, pool_size, cut=False)
        children = tuple(self._mate(now) for _ in range(pool_size))
        return PoolUpdate(update.index, now, update.removed, children, update.members, update.entered)

    def _update(self, now: float, n_children: int, cut: bool = True) -> PoolUpdate:
        removed = self._remove(now) if cut else []
        if cut:
            for parent in self.parents:
                parent.age += 1
        self.objective.update(self.parents, removed)
        children = tuple(self._mate(now) for _ in range(n_children))
        update = PoolUpdate(
            index=self.updates,
            time=now,
            removed=tuple(r.robot_id for r in removed),
            children=children,
            members=tuple(r.robot_id for r in self.parents),
            entered=self._entered,
        )
        self.updates += 1
        return update

    def _remove(self, now: float) -> list[Robot]:
        excess = len(self.parents) - self.config.pool_size
        if excess <= 0:
            return []
        ties = self._rng.random(len(self.parents))
        order = list(self.removal.order(self.parents, ties))
        if sorted(order) != list(range(len(self.parents))):
            raise RuntimeError(f"removal rule {self.config.removal!r} did not order every pool member once")
        gone = set(order[:excess])
        removed = [self.parents[i] for i in sorted(gone)]
        self.parents = [r for i, r in enumerate(self.parents) if i not in gone]
        for r in removed:
            r.removed_at = now
        return removed

    def _mating(self) -> tuple[Any, Any, tuple[int, int]]:
        """One tournament, crossover of its best two and mutation: (genome, plan, parents)."""
        size = min(self.config.tournament_size, len(self.parents))
        picks = self._rng.choice(len(self.parents), size=size, replace=False)
        ranked = self.objective.rank([self.parents[i] for i in sorted(picks)])
        first = ranked[0]
        second = ranked[1] if len(ranked) > 1 else ranked[0]
        genome = self.encoding.offspring(first.genome, second.genome, self._genome_rng)  # crossover, then mutation
        return genome, self.encoding.decode(genome), (first.robot_id, second.robot_id)

    def _random_child(self) -> tuple[Any, Any, tuple[int, int]]:
        return (*self._random_viable(), (-1, -1))

    def _mate(self, now: float) -> Robot:
        genome, plan, parents = self.nonviable.child(self._mating, self._random_child)
        if not plan.viable:
            raise RuntimeError(f"non-viable rule {self.config.nonviable!r} gave a child that is not viable")
        return self._new_robot(genome, plan, parents, now, self.updates)

    def start_point(self, robot: Robot) -> np.ndarray | None:
        """The controller archive's entry for this body's (wheels, leg joints, sensors), if any."""
        from asyncevo.control import n_params

        return self.archive.start_point(robot.plan.archive_key, n_params(*robot.plan.controller_shape))
