"""``oldest``: the highest age first (the reference's ``M_NIPES::remove_oldest_gene``@4ef0f145,
uniformly among the highest age), ties in the seeded random order of ``ties``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from asyncevo.protocols import PoolMember


class Oldest:
    """Highest age first; equal ages in the order of their random tie keys."""

    def __init__(self, config: Any, tree: Any) -> None:
        pass

    def order(self, pool: Sequence[PoolMember], ties: np.ndarray) -> list[int]:
        return sorted(range(len(pool)), key=lambda i: (-pool[i].age, ties[i]))
