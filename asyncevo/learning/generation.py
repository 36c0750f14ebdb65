"""One generation of a learner while its results are told, and what closing it computes from them.

:class:`ToldRows` keeps the told fitness, moved flag and (flattened) descriptor of each candidate in a
row of its own, in candidate-id order, so that closing the generation reads arrays instead of gathering
the results; :func:`score_generation` scores the generation (novelty, objective, rank order, best: the
rules are :mod:`asyncevo.learning.nipes`'s); :func:`descriptors_stagnate` is the learner's restart test
on the generation's descriptors.
"""

from __future__ import annotations

import math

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
        objective = ratio * novelty + (1.0 - ratio) * fitness
        return novelty, objective, np.argsort(-objective, kind="stable"), int(np.argmax(fitness))
    live = np.flatnonzero(scored)
    novelty = np.full(lam, math.nan)
    objective = np.full(lam, math.nan)
    if live.size:
        novelty[live] = archive.score_and_update(descs[live], rng, k, include_self)
        objective[live] = ratio * novelty[live] + (1.0 - ratio) * fitness[live]
    order = np.lexsort((np.arange(lam), np.where(scored, -objective, 0.0), ~scored))
    return novelty, objective, order, int(live[np.argmax(fitness[live])]) if live.size else -1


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
