"""Morphological novelty of the parents' pool (the reference's ``M_NIPES::compute_novelty_scores``).

At every mating round (one pool update) each member of the parents' pool is scored once, before any
tournament of that round: its novelty is the mean distance to its ``k`` nearest neighbours among the
whole pool -- *itself included*, at distance 0, as in the reference -- and, when the archive is on,
the archive. Then, with the archive on, every pool member joins the archive with probability
``archive_probability`` (one draw per member, in pool order, from the caller's generator); a body can
join it at several rounds and then counts once per time it joined, as in the reference. (The
reference also adds a body whose novelty exceeds 11^4 = 14641; no distance between two bodies of at
most 8 organs comes near it, so that test is left out.)

With fewer than ``k`` neighbours available the mean is over all of them (the reference scores 0
then, which only happens for pools smaller than k, where it would make novelty selection a no-op).

The distance is ``distance(member, other)`` with ``first = "member"``, or ``distance(other, member)``
with ``first = "other"`` -- the reference's ``Novelty::distances`` calls ``dist_fct(pop[i], ind_desc)``
(EAFramework/src/Novelty.cpp@4ef0f145), so with equal organ counts the *other* body is the "longest"
side (``positional`` by default: it need not be symmetric); ``cell_order`` is the positional
distance's tie order (:func:`asyncevo.body.descriptor.positional_distance`). Distances are cached per
ordered pair of bodies while both are in the pool or the archive.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from asyncevo.body.descriptor import MORPH_DISTANCES, positional_distance
from asyncevo.body.plan import BodyPlan
from asyncevo.learning.novelty import knn_mean


class MorphNovelty:
    """Scores the parents' pool against itself and the archive (see the module docstring)."""

    def __init__(self, k: int = 15, use_archive: bool = False, archive_probability: float = 0.4,
                 distance: str | Callable[[BodyPlan, BodyPlan], float] = "positional", first: str = "member",
                 cell_order: str = "x_fastest") -> None:
        if first not in ("member", "other"):
            raise ValueError(f"first must be 'member' or 'other', got {first!r}")
        self.k = k
        self.use_archive = use_archive
        self.archive_probability = archive_probability
        if distance == "positional":
            pair = functools.partial(positional_distance, cell_order=cell_order)
        else:
            pair = MORPH_DISTANCES[distance] if isinstance(distance, str) else distance
        self.distance = pair if first == "member" else (lambda member, other: pair(other, member))
        self.archive: dict[int, list] = {}  # id(plan) -> [plan, times it joined]
        self._cache: dict[tuple[int, int], float] = {}
        self._alive: dict[int, BodyPlan] = {}  # keeps cached bodies alive so ids stay unique

    @property
    def archive_size(self) -> int:
        """Entries in the archive, counting a body once per time it joined."""
        return sum(count for _, count in self.archive.values())

    def _distance(self, a: BodyPlan, b: BodyPlan) -> float:
        key = (id(a), id(b))
        value = self._cache.get(key)
        if value is None:
            value = 0.0 if a is b else float(self.distance(a, b))
            self._cache[key] = value
            self._alive[key[0]], self._alive[key[1]] = a, b
        return value

    def forget(self, keep: list[BodyPlan]) -> None:
        """Drop cached distances of bodies no longer in ``keep`` or the archive."""
        live = {id(p) for p in keep} | set(self.archive)
        self._cache = {k: v for k, v in self._cache.items() if k[0] in live and k[1] in live}
        self._alive = {k: v for k, v in self._alive.items() if k in live}

    def pool_scores(self, pool: list[BodyPlan], rng: np.random.Generator | None = None) -> np.ndarray:
        """Novelty of every member of ``pool`` (pool order); then the archive's add rule (needs ``rng``
        when the archive is on)."""
        if not pool:
            return np.zeros(0)
        others = list(pool)
        weights = [1] * len(pool)
        if self.use_archive:
            for plan, count in self.archive.values():
                others.append(plan)
                weights.append(count)
        d = np.array([[self._distance(m, o) for o in others] for m in pool], dtype=np.float64)
        if any(w > 1 for w in weights):
            d = np.repeat(d, weights, axis=1)
        scores = knn_mean(d, self.k)
        if self.use_archive:
            if rng is None:
                raise ValueError("the morphological archive's add rule needs a generator")
            joins = rng.random(len(pool)) < self.archive_probability
            for plan, joined in zip(pool, joins):
                if joined:
                    entry = self.archive.setdefault(id(plan), [plan, 0])
                    entry[1] += 1
        return scores
