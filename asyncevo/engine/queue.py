"""The virtual ready queue and its dispatch orders.

- ``fifo``: the earliest-ready evaluation first; evaluations that became ready at the same virtual time
  (a learner's whole generation does) are taken in a random order — the reference framework's rule.
  The random tie key of an evaluation is a hash of the run's dispatch seed and its eval id, so the
  order of two evaluations never depends on what else was queued (this is what lets a recorded run be
  re-timed exactly).
- ``lifo``: the latest-ready first, same tie rule.
- ``random``: a uniformly random waiting evaluation, drawn from the dispatch stream when a core frees.
- ``shortest_first`` (:mod:`.shortest_first`): the smallest expected duration first.

``DISPATCH_ORDERS`` is the registry (name -> class, or ``"module:Class"`` imported when used): a new
order is one module with a class following :class:`~asyncevo.protocols.DispatchOrder`
(``push_many(jobs)``, ``pop()``, ``__len__``, built as ``cls(rng)`` on the run's dispatch generator;
it reads only the :class:`~asyncevo.protocols.QueuedJob` attributes ``eval_id``, ``robot_id``,
``t_ready``, ``expected_s``) plus one ``DISPATCH_ORDERS.add`` line below; config validation and
``retime --dispatch`` read the names from it, and ``tests/test_contracts.py`` checks every entry
(re-timing a run under it reproduces the run's schedule).
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from typing import TYPE_CHECKING, Generic

import numpy as np

from asyncevo.protocols import J, DispatchOrder
from asyncevo.registry import Registry

if TYPE_CHECKING:
    from asyncevo.engine.cluster import Job


_MASK = (1 << 64) - 1


def tie_base(seed: int) -> int:
    """The part of :func:`tie_key` that depends on the seed only (an order computes it once)."""
    return (seed * 0x9E3779B97F4A7C15) & _MASK


def tie_key_at(base: int, eval_id: int) -> float:
    """:func:`tie_key` of the seed whose :func:`tie_base` is ``base``."""
    z = (base + eval_id + 1) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return ((z ^ (z >> 31)) >> 11) / 9007199254740992.0  # 2**53


def tie_key(seed: int, eval_id: int) -> float:
    """A uniform number in [0, 1) from (seed, eval id): splitmix64, a well-mixed 64-bit hash."""
    return tie_key_at(tie_base(seed), eval_id)


TIE_BLOCK = 1024  # eval ids whose tie keys :class:`TieKeys` computes at once
TIE_BLOCKS_KEPT = 8  # blocks it keeps (ids arrive about in order: the engine numbers them as it submits)


def tie_keys_block(base: int, first: int, count: int) -> list[float]:
    """:func:`tie_key_at` of ``base`` for eval ids ``first .. first + count - 1``, as numpy computes them
    at once (unsigned 64-bit arithmetic wraps as the masks do: the same bits)."""
    z = np.arange(first, first + count, dtype=np.uint64) + np.uint64((base + 1) & _MASK)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return (((z ^ (z >> np.uint64(31))) >> np.uint64(11)).astype(np.float64) / 9007199254740992.0).tolist()


class TieKeys:
    """:func:`tie_key` of one seed for any eval id (non-negative), a block of :data:`TIE_BLOCK` ids
    computed at once (~0.05 us a key instead of ~0.7 us); the latest :data:`TIE_BLOCKS_KEPT` blocks kept."""

    __slots__ = ("base", "_blocks")

    def __init__(self, seed: int) -> None:
        self.base = tie_base(seed)
        self._blocks: dict[int, list[float]] = {}

    def block(self, index: int) -> list[float]:
        """The keys of eval ids ``index * TIE_BLOCK`` on (a list of :data:`TIE_BLOCK`)."""
        keys = self._blocks.get(index)
        if keys is None:
            if len(self._blocks) >= TIE_BLOCKS_KEPT:
                del self._blocks[next(iter(self._blocks))]  # the oldest
            keys = self._blocks[index] = tie_keys_block(self.base, index * TIE_BLOCK, TIE_BLOCK)
        return keys

    def __call__(self, eval_id: int) -> float:
        return self.block(eval_id // TIE_BLOCK)[eval_id % TIE_BLOCK]


DISPATCH_ORDERS = Registry("dispatch order")


@DISPATCH_ORDERS.register("fifo")
class EarliestReady(Generic[J]):
    """Earliest ``t_ready`` first; ties by :func:`tie_key` of the run's tie seed and the eval id."""

    sign = 1.0

    def __init__(self, rng: np.random.Generator) -> None:
        self._tie_seed = int(rng.integers(0, 2**63 - 1))
        self._ties = TieKeys(self._tie_seed)
        self._heap: list[tuple[float, float, int, J]] = []
        self._seq = 0

    def __len__(self) -> int:
        return len(self._heap)

    def push_many(self, jobs: Sequence[J]) -> None:
        heap, ties, sign, seq = self._heap, self._ties, self.sign, self._seq
        index, keys = -1, []
        for job in jobs:
            eval_id = job.eval_id
            if eval_id // TIE_BLOCK != index:
                index = eval_id // TIE_BLOCK
                keys = ties.block(index)
            heapq.heappush(heap, (sign * job.t_ready, keys[eval_id % TIE_BLOCK], seq, job))
            seq += 1
        self._seq = seq

    def pop(self) -> J:
        return heapq.heappop(self._heap)[3]


@DISPATCH_ORDERS.register("lifo")
class LatestReady(EarliestReady[J]):
    """Latest ``t_ready`` first, the same tie rule."""

    sign = -1.0


@DISPATCH_ORDERS.register("random")
class RandomWaiting(Generic[J]):
    """A uniformly random waiting job, drawn from the dispatch stream at each pop. Its pick depends on
    every waiting job (``draws_among_waiting``), so re-timing reproduces it only until a job the
    records do not hold (still waiting when the run stopped) became ready."""

    draws_among_waiting = True

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._bag: list[J] = []

    def __len__(self) -> int:
        return len(self._bag)

    def push_many(self, jobs: Sequence[J]) -> None:
        self._bag.extend(jobs)

    def pop(self) -> J:
        i = int(self._rng.integers(len(self._bag)))
        self._bag[i], self._bag[-1] = self._bag[-1], self._bag[i]
        return self._bag.pop()


# orders in modules of their own: one line each, imported when first used
DISPATCH_ORDERS.add("shortest_first", "asyncevo.engine.shortest_first:ShortestExpectedFirst")


def ReadyQueue(order: str, rng: np.random.Generator) -> DispatchOrder[Job]:  # noqa: N802 (the engine's name for it)
    """The ready queue of dispatch order ``order`` (a key of ``DISPATCH_ORDERS``) on the generator ``rng``."""
    return DISPATCH_ORDERS.load(order)(rng)
