"""``retry``: mating (a new tournament, crossover and mutation) is retried up to ``RETRY_MATINGS``
times before a random viable genome replaces the child."""

from __future__ import annotations

from typing import Any

from asyncevo.protocols import Mating

RETRY_MATINGS = 20  # matings tried before a random viable genome


class Retry:
    """Up to ``RETRY_MATINGS`` matings; the first viable child, else a random viable genome."""

    def __init__(self, config: Any, tree: Any) -> None:
        pass

    def child(self, mate: Mating, random: Mating) -> tuple[Any, Any, tuple[int, int]]:
        for _ in range(RETRY_MATINGS):
            made = mate()
            if made[1].viable:
                return made
        return random()
