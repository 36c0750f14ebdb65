"""``novelty``: morphological novelty of the parents' pool (the reference's
``M_NIPES::compute_novelty_scores``@4ef0f145), scored once per pool update before its tournaments
(:mod:`asyncevo.evolution.morph_novelty`: k nearest among the whole pool, the body itself included,
and with ``evolution.novelty_archive`` the archive, which each member joins with
``novelty_archive_probability`` per update, drawn from the ``evolution/morph_archive`` stream)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from asyncevo.evolution.morph_novelty import MorphNovelty
from asyncevo.protocols import M, PoolMember
from asyncevo.seeding import SeedTree


class Novelty:
    """Most novel body first (novelty at the last update), then the lowest robot id."""

    def __init__(self, config: Any, tree: SeedTree) -> None:
        self.novelty = MorphNovelty(k=config.novelty_k, use_archive=config.novelty_archive,
                                    archive_probability=config.novelty_archive_probability,
                                    distance=config.morph_distance, first=config.distance_first,
                                    cell_order=config.cell_order)
        self._rng = tree.rng("evolution", "morph_archive")
        self.scores: dict[int, float] = {}  # robot id -> morphological novelty at the last update

    def update(self, pool: Sequence[PoolMember], removed: Sequence[PoolMember]) -> None:
        plans = [r.plan for r in pool]
        if removed:
            self.novelty.forget(plans)  # cached distances of bodies that left
        values = self.novelty.pool_scores(plans, self._rng)
        self.scores = {r.robot_id: float(v) for r, v in zip(pool, values)}

    def rank(self, contestants: Sequence[M]) -> list[M]:
        return sorted(contestants, key=lambda r: (-self.scores[r.robot_id], r.robot_id))
