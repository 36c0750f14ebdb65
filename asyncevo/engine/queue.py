"""The virtual ready queue and its dispatch orders.

- ``fifo``: the earliest-ready evaluation first; evaluations that became ready at the same virtual time
  (a learner's whole generation does) are taken in a random order drawn from the run's dispatch stream
  when they are queued — the reference framework's rule.
- ``lifo``: the latest-ready first, same tie rule.
- ``random``: a uniformly random waiting evaluation, drawn from the dispatch stream when a core frees.
"""

from __future__ import annotations

import heapq
from typing import Any

import numpy as np


class ReadyQueue:
    """Holds waiting jobs (any object with a ``t_ready`` attribute) and pops them in dispatch order."""

    def __init__(self, order: str, rng: np.random.Generator) -> None:
        if order not in ("fifo", "lifo", "random"):
            raise ValueError(f"unknown dispatch order {order!r}; choose fifo, lifo or random")
        self.order = order
        self._rng = rng
        self._heap: list[tuple[float, float, int, Any]] = []
        self._bag: list[Any] = []
        self._seq = 0

    def __len__(self) -> int:
        return len(self._bag) if self.order == "random" else len(self._heap)

    def push_many(self, jobs: list[Any]) -> None:
        if self.order == "random":
            self._bag.extend(jobs)
            return
        ties = self._rng.random(len(jobs))
        sign = 1.0 if self.order == "fifo" else -1.0
        for job, tie in zip(jobs, ties):
            heapq.heappush(self._heap, (sign * job.t_ready, float(tie), self._seq, job))
            self._seq += 1

    def pop(self) -> Any:
        if self.order == "random":
            i = int(self._rng.integers(len(self._bag)))
            self._bag[i], self._bag[-1] = self._bag[-1], self._bag[i]
            return self._bag.pop()
        return heapq.heappop(self._heap)[3]
