"""One generation of a learner while its results are told, and what closing it computes from them.

:class:`ToldRows` holds the told fitness, moved flag and (flattened) descriptor of each candidate in a
row of its own, in candidate-id order (made in one conversion per column from what the tells kept), so
that closing the generation reads arrays instead of gathering the results; :func:`score_generation` scores the generation (novelty, objective, rank order, best: the
rules are :mod:`asyncevo.learning.nipes`'s); :func:`count_dropped` is the not-moved stop's count and
:func:`descriptors_stagnate` the learner's restart test on the generation's descriptors.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from asyncevo.learning.novelty import NoveltyArchive


class ToldRows:
    """The results of one generation told so far, a row per candidate in candidate-id order."""

    __slots__ = ("fitnesses", "moved", "descriptors")

    def __init__(self, lam: int, width: int) -> None:
        self.fitnesses = np.zeros(lam)
        self.moved = np.zeros(lam, dtype=bool)
        self.descriptors = np.zeros((lam, width))

    @classmethod
    def from_rows(cls, fitnesses: list[float], moved: list[bool], descriptors: list[Any]) -> "ToldRows":
        """The rows of a whole generation at once (``descriptors``: array-likes of one size, flattened into
        float rows: the values an assignment into a row gives). Descriptors of one size that concatenate
        (their trailing dimensions agree, so their shapes are equal) are converted in one call."""
        rows = cls.__new__(cls)
        rows.fitnesses = np.array(fitnesses, dtype=np.float64)
        rows.moved = np.array(moved, dtype=bool)
        try:
            rows.descriptors = np.concatenate(descriptors, dtype=np.float64, casting="unsafe").reshape(
                len(descriptors), -1)
        except ValueError:  # 0-d descriptors, or shapes that do not stack
            rows.descriptors = np.zeros((len(descriptors), np.asarray(descriptors[0]).size))
            for i, d in enumerate(descriptors):
                rows.descriptors[i] = np.asarray(d).reshape(-1)
        return rows


def count_dropped(moved: np.ndarray, count: int, mode: str, limit: int) -> tuple[int, bool]:
    """The not-moved stop's count after a generation whose moved flags (candidate-id order) are ``moved``,
    from ``count`` before it: dropped evaluations in total (``mode = "total"``) or in a row
    (``"consecutive"``); and True if the count exceeded ``limit`` at some point of the generation."""
    if mode == "total":  # the count only grows: it exceeded the limit iff it ends above it
        count += int(np.count_nonzero(~moved))
        return count, count > limit
    reached = False
    for m in moved.tolist():
        count = 0 if m else count + 1
        reached = reached or count > limit
    return count, reached


def descriptors_stagnate(descs: np.ndarray, limit: float) -> bool:
    """Every dimension's sample standard deviation (ddof 1) across the rows of ``descs`` is <= ``limit``.
    A dimension whose values span ``r`` has a standard deviation of at least ``r / sqrt(2 (n - 1))`` (the
    two extremes alone); when that bound is well above ``limit`` for some dimension the answer is no
    without computing the deviations, else it is ``np.std``'s."""
    n = len(descs)
    if n > 1:
        if descs.ndim == 2 and descs.shape[1] and descs.dtype == np.float64:
            span = _largest_span(descs)
        else:
            span = float((descs.max(axis=0) - descs.min(axis=0)).max())
        if span / math.sqrt(2.0 * (n - 1)) > 1.01 * limit:
            return False
    return bool(np.std(descs, axis=0, ddof=1).max() <= limit)


def score_generation(rows: ToldRows, scored: np.ndarray, archive: NoveltyArchive, rng: np.random.Generator,
                     ratio: float, k: int, include_self: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """``(novelty, objective, order, best)`` of a closed generation: the novelty of the ``scored`` rows
    against ``archive`` + each other (the archive's add rule applied, drawing from ``rng``) and
    ``objective = ratio * novelty + (1 - ratio) * fitness`` (both NaN where unscored); ``order``: the rows
    by rank, scored ones by objective (highest first), then the unscored ones, ties by row (candidate id);
    ``best``: the first scored row of highest fitness (-1 if none is scored)."""
    fitness, descs = rows.fitnesses, rows.descriptors
    lam = len(fitness)
    if scored.all():  # every candidate scored (always with dropped = "ordinary"): no masks
        novelty = archive.score_and_update(descs, rng, k, include_self)
        objective = np.empty(lam)
        order = np.empty(lam, dtype=np.int64)
        best = _objective_order(novelty, fitness, float(ratio), objective, order)
        if best < 0:  # a NaN novelty (NaN in a descriptor): numpy's order puts it last
            objective = ratio * novelty + (1.0 - ratio) * fitness
            return novelty, objective, np.argsort(-objective, kind="stable"), int(np.argmax(fitness))
        return novelty, objective, order, best
    live = np.flatnonzero(scored)
    novelty = np.full(lam, math.nan)
    objective = np.full(lam, math.nan)
    if live.size:
        novelty[live] = archive.score_and_update(descs[live], rng, k, include_self)
        objective[live] = ratio * novelty[live] + (1.0 - ratio) * fitness[live]
    order = np.lexsort((np.arange(lam), np.where(scored, -objective, 0.0), ~scored))
    return novelty, objective, order, int(live[np.argmax(fitness[live])]) if live.size else -1


@njit(cache=True, error_model="numpy")
def _objective_order(novelty: np.ndarray, fitness: np.ndarray, ratio: float, objective: np.ndarray,
                     order: np.ndarray) -> int:  # pragma: no cover - compiled
    """For finite ``fitness``: ``objective = ratio * novelty + (1.0 - ratio) * fitness`` (numpy's operations, one
    rounding each), ``order = np.argsort(-objective, kind="stable")`` (highest first, equal values -- 0.0 and
    -0.0 too -- by row: an insertion sort, the rows are a generation's) and returns ``np.argmax(fitness)``
    (the first row of highest fitness); -1 (``order`` unspecified) if an objective is NaN."""
    other = 1.0 - ratio
    best = 0
    for i in range(objective.size):
        objective[i] = ratio * novelty[i] + other * fitness[i]
        if objective[i] != objective[i]:
            return -1
        if fitness[i] > fitness[best]:
            best = i
        j = i
        while j > 0 and objective[order[j - 1]] < objective[i]:  # strictly lower ones move behind row i
            order[j] = order[j - 1]
            j -= 1
        order[j] = i
    return best


@njit(cache=True, error_model="numpy")
def _largest_span(descs: np.ndarray) -> float:  # pragma: no cover - compiled
    """``float((descs.max(axis=0) - descs.min(axis=0)).max())`` of a float ``(n, d)`` array (``n``, ``d`` >= 1)
    in one pass: NaN if a value or a span is NaN (as numpy's max and min); max and min are exact, so the
    same value."""
    best = -math.inf
    for j in range(descs.shape[1]):
        high = low = descs[0, j]
        for i in range(1, descs.shape[0]):
            v = descs[i, j]
            if v != v:
                return v
            if v > high:
                high = v
            if v < low:
                low = v
        span = high - low
        if span != span:  # a NaN first value, or inf - inf
            return span
        if span > best:
            best = span
    return best
