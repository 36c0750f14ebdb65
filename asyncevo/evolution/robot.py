"""A robot of the evolutionary loop: its genome, decoded body and life-cycle bookkeeping.

**One writer.** A :class:`Robot`'s identity (id, genome, body, parents, birth) is set when the
evolution policy makes it and never changes; its life-cycle state (learning start and end, what its
learner found, its pool position, age and removal) is written by
:class:`~asyncevo.evolution.EvolutionPolicy` alone, in its transitions: ``started(robot, now)``,
``finished(robot, learned, now)`` and the pool updates. The engine reports those events (and what
the learner found, as a frozen :class:`Learned`); records, reports and the rules read robots and
never write them (``tests/test_evolution_robot.py`` checks the source for writes elsewhere).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from asyncevo.body.plan import BodyPlan


@dataclass(frozen=True, eq=False)
class Learned:
    """What a robot's learner found when it was done: evaluations made, the best task performance
    (fitness), the best controller's parameters, visited-tile descriptor and trajectory (metres), and
    why it stopped (``""``: not said)."""

    n_evals: int
    fitness: float
    best_params: np.ndarray | None = None
    best_descriptor: np.ndarray | None = None
    best_trajectory: np.ndarray | None = None
    stop_reason: str = ""


@dataclass(eq=False)
class Robot:
    """One body-plan and what happened to it. Times are virtual seconds; ``age`` counts pool updates.
    Fields after ``born_update`` are written only by the evolution policy (the module docstring)."""

    robot_id: int
    genome: Any  # the body encoding's genome (asyncevo: a networkx.DiGraph)
    plan: BodyPlan
    parents: tuple[int, int] = (-1, -1)  # (-1, -1): a random genome
    born_at: float = 0.0
    born_update: int = -1  # index of the pool update that made it (-1: the initial population)
    learn_start: float = math.nan
    learn_end: float = math.nan
    pool_index: int = -1  # order of entering the parents' pool (0, 1, ...)
    removed_at: float = math.nan
    age: int = 0
    n_evals: int = 0
    fitness: float = math.nan  # best task performance found by its learner
    best_params: np.ndarray | None = None
    best_descriptor: np.ndarray | None = None
    best_trajectory: np.ndarray | None = None
    stop_reason: str = ""

    @property
    def finished(self) -> bool:
        return not math.isnan(self.learn_end)


# the life-cycle fields, written by the evolution policy only
STATE_FIELDS = ("learn_start", "learn_end", "pool_index", "removed_at", "age", "n_evals", "fitness",
                "best_params", "best_descriptor", "best_trajectory", "stop_reason")
