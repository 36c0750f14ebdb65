"""Morphological novelty of body-plans: mean morphological distance to the k nearest neighbours
among the parents' pool (the body itself excluded) and, optionally, an archive of every body that
ever entered the pool."""

from __future__ import annotations

import numpy as np

from asyncevo.body import morph_distance
from asyncevo.body.plan import BodyPlan
from asyncevo.learning.novelty import novelty_scores


class MorphNovelty:
    """Scores contestants against the pool (+ archive); distances are cached per pair of bodies."""

    def __init__(self, k: int = 15, use_archive: bool = False) -> None:
        self.k = k
        self.use_archive = use_archive
        self.archive: list[BodyPlan] = []
        self._cache: dict[tuple[int, int], float] = {}
        self._alive: dict[int, BodyPlan] = {}  # keeps cached bodies alive so ids stay unique

    def entered(self, plan: BodyPlan) -> None:
        """A body entered the parents' pool (joins the archive when the archive is on)."""
        if self.use_archive:
            self.archive.append(plan)

    def _distance(self, a: BodyPlan, b: BodyPlan) -> float:
        ka, kb = id(a), id(b)
        key = (ka, kb) if ka <= kb else (kb, ka)
        value = self._cache.get(key)
        if value is None:
            value = float(morph_distance(a, b))
            self._cache[key] = value
            self._alive[ka], self._alive[kb] = a, b
        return value

    def forget(self, keep: list[BodyPlan]) -> None:
        """Drop cached distances of bodies no longer in ``keep`` or the archive."""
        live = {id(p) for p in keep} | {id(p) for p in self.archive}
        self._cache = {k: v for k, v in self._cache.items() if k[0] in live and k[1] in live}
        self._alive = {k: v for k, v in self._alive.items() if k in live}

    def scores(self, contestants: list[BodyPlan], pool: list[BodyPlan]) -> np.ndarray:
        """Novelty of each contestant (all members of ``pool``) against the rest of the pool and the
        archive; 0 when it has no neighbour at all."""
        ids = {id(p) for p in contestants}
        others = [p for p in pool if id(p) not in ids]
        if self.use_archive:
            seen = ids | {id(p) for p in others}
            others += [p for p in self.archive if id(p) not in seen]
        return novelty_scores(contestants, others, self.k, distance=self._distance)
