"""``goal``: task performance, the best fitness each contestant's learner found (ties: lowest robot id)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from asyncevo.protocols import M, PoolMember


class Goal:
    """Highest fitness first, then the lowest robot id."""

    def __init__(self, config: Any, tree: Any) -> None:
        pass

    def update(self, pool: Sequence[PoolMember], removed: Sequence[PoolMember]) -> None:
        pass

    def rank(self, contestants: Sequence[M]) -> list[M]:
        return sorted(contestants, key=lambda r: (-r.fitness, r.robot_id))
