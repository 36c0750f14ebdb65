"""The ``shortest_first`` dispatch order: the waiting evaluation with the smallest expected duration
first (shortest-job-first on the cost model's :meth:`~asyncevo.protocols.CostModel.expected`).

Ties (equal expected durations: a learner's generation on one body, or a body-blind cost model) go
to the earliest ready, then by the same seeded hash of the eval id as ``fifo``
(:func:`asyncevo.engine.queue.tie_key`), so the order of two evaluations never depends on what else
was queued and re-timing a run reproduces it. With a model that cannot tell evaluations apart before
they run (``measured``) it is ``fifo``. Shortest-first lowers the mean wait but can starve the
learners of expensive bodies while cheap ones keep arriving: an asynchronous run then favours cheap
bodies even more than fifo does.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from typing import Generic

import numpy as np

from asyncevo.engine.queue import TieKeys
from asyncevo.protocols import J


class ShortestExpectedFirst(Generic[J]):
    """Smallest ``expected_s`` first; then earliest ``t_ready``; then :func:`tie_key` of the eval id."""

    def __init__(self, rng: np.random.Generator) -> None:
        self._tie_seed = int(rng.integers(0, 2**63 - 1))
        self._ties = TieKeys(self._tie_seed)
        self._heap: list[tuple[float, float, float, int, J]] = []
        self._seq = 0

    def __len__(self) -> int:
        return len(self._heap)

    def push_many(self, jobs: Sequence[J]) -> None:
        for job in jobs:
            key = (job.expected_s, job.t_ready, self._ties(job.eval_id), self._seq, job)
            heapq.heappush(self._heap, key)
            self._seq += 1

    def pop(self) -> J:
        return heapq.heappop(self._heap)[-1]
