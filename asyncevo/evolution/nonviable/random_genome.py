"""``random``: a non-viable child is replaced by a random viable genome (the reference framework's rule)."""

from __future__ import annotations

from typing import Any

from asyncevo.protocols import Mating


class RandomGenome:
    """One mating; its child if viable, else a random viable genome (no parents)."""

    def __init__(self, config: Any, tree: Any) -> None:
        pass

    def child(self, mate: Mating, random: Mating) -> tuple[Any, Any, tuple[int, int]]:
        made = mate()
        return made if made[1].viable else random()
