"""``worst``: the lowest fitness first. Equal fitness (common: fitness is k/64) by
``evolution.worst_ties``: ``"oldest"`` (highest age, then the lowest robot id) or ``"earliest"`` (the
lowest pool position, i.e. the earliest entry: the reference's ``M_NIPES::remove_worst_gene``@4ef0f145
keeps the first of equal lowest fitness with its strict ``>`` scan)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from asyncevo.protocols import PoolMember


class Worst:
    """Lowest fitness first, ties by ``config.worst_ties``."""

    def __init__(self, config: Any, tree: Any) -> None:
        self.earliest = config.worst_ties == "earliest"

    def order(self, pool: Sequence[PoolMember], ties: np.ndarray) -> list[int]:
        if self.earliest:
            return sorted(range(len(pool)), key=lambda i: (pool[i].fitness, i))
        return sorted(range(len(pool)), key=lambda i: (pool[i].fitness, -pool[i].age, pool[i].robot_id))
