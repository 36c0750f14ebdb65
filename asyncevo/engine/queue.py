"""The virtual ready queue and its dispatch orders.

- ``fifo``: the earliest-ready evaluation first; evaluations that became ready at the same virtual time
  (a learner's whole generation does) are taken in a random order — the reference framework's rule.
  The random tie key of an evaluation is a hash of the run's dispatch seed and its eval id, so the
  order of two evaluations never depends on what else was queued (this is what lets a recorded run be
  re-timed exactly).
- ``lifo``: the latest-ready first, same tie rule.
- ``random``: a uniformly random waiting evaluation, drawn from the dispatch stream when a core frees.
"""

from __future__ import annotations

import heapq
from typing import Any

import numpy as np


_MASK = (1 << 64) - 1


def tie_key(seed: int, eval_id: int) -> float:
    """A uniform number in [0, 1) from (seed, eval id): splitmix64, a well-mixed 64-bit hash."""
    z = (seed * 0x9E3779B97F4A7C15 + eval_id + 1) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return ((z ^ (z >> 31)) >> 11) / float(1 << 53)


class ReadyQueue:
    """Holds waiting jobs (objects with ``t_ready`` and ``eval_id``) and pops them in dispatch order."""

    def __init__(self, order: str, rng: np.random.Generator) -> None:
        if order not in ("fifo", "lifo", "random"):
            raise ValueError(f"unknown dispatch order {order!r}; choose fifo, lifo or random")
        self.order = order
        self._rng = rng
        self._tie_seed = int(rng.integers(0, 2**63 - 1)) if order != "random" else 0
        self._heap: list[tuple[float, float, int, Any]] = []
        self._bag: list[Any] = []
        self._seq = 0

    def __len__(self) -> int:
        return len(self._bag) if self.order == "random" else len(self._heap)

    def push_many(self, jobs: list[Any]) -> None:
        if self.order == "random":
            self._bag.extend(jobs)
            return
        sign = 1.0 if self.order == "fifo" else -1.0
        for job in jobs:
            heapq.heappush(self._heap, (sign * job.t_ready, tie_key(self._tie_seed, job.eval_id), self._seq, job))
            self._seq += 1

    def pop(self) -> Any:
        if self.order == "random":
            i = int(self._rng.integers(len(self._bag)))
            self._bag[i], self._bag[-1] = self._bag[-1], self._bag[i]
            return self._bag.pop()
        return heapq.heappop(self._heap)[3]
