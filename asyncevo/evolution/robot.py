"""A robot of the evolutionary loop: its genome, decoded body and life-cycle bookkeeping."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from asyncevo.body.plan import BodyPlan


@dataclass(eq=False)
class Robot:
    """One body-plan and what happened to it. Times are virtual seconds; ``age`` counts pool updates."""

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
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def finished(self) -> bool:
        return not math.isnan(self.learn_end)
