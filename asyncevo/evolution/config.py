"""The ``[evolution]`` settings: the pools, the N knob, removal, mating and morphological novelty."""

from __future__ import annotations

from dataclasses import dataclass

from asyncevo.settings import at_least, between, choice, registered, setting


@dataclass(frozen=True)
class EvolutionConfig:
    pool_size: int = setting(25, at_least(1), "P: size of the parents' pool and of the learning pool")
    n_sync: int = setting(1, at_least(1), "N: pool update after N finished robots (1 = asynchronous, P = synchronous)")
    sync_ratio: float = setting(-1.0, None, "alternative to n_sync: N = max(1, int(P * ratio)), ratio in [0, 1]")
    removal: str = setting("oldest", registered("asyncevo.evolution.removal", "REMOVAL_RULES"), "which parents leave the pool: oldest (highest age first, ties at random) or worst (lowest fitness first, ties by worst_ties)")
    objective: str = setting("goal", registered("asyncevo.evolution.objective", "OBJECTIVES"), "tournament ranking: goal (task performance) or novelty (morphological novelty of the pool)")
    novelty_k: int = setting(15, at_least(1), "k nearest neighbours of morphological novelty (the body itself counts, at distance 0)")
    novelty_archive: bool = setting(False, None, "also measure novelty against an archive of bodies (each pool member joins it with novelty_archive_probability per mating round)")
    novelty_archive_probability: float = setting(0.4, between(0.0, 1.0), "probability that a pool member joins the morphological archive at each mating round")
    morph_distance: str = setting("positional", choice("positional", "matching"), "organ distance: positional (each organ of the larger set to its nearest, the reference) or matching (one-to-one greedy pairs)")
    tournament_size: int = setting(4, at_least(2), "robots drawn per tournament (the best two mate)")
    nonviable: str = setting("random", registered("asyncevo.evolution.nonviable", "NONVIABLE_RULES"), "a non-viable child: random = replaced by a random viable genome; retry = mating retried up to 20 times first")
    warmup: str = setting("fill", choice("fill", "breed"), "start-up: fill = no removal or mating until all P initial robots entered the pool, then P children (reference sequence: P - 1); breed = the N rule from the first robot on")
    update_sequence: str = setting("described", choice("described", "reference"), "pool updates: described = every N-th finished robot cuts the pool to P, ages it and breeds N children; reference = M_NIPES::update as it ran (the refill counts the finishing learner, an update fires when the pool holds exactly P + N, and an emptied learning pool breeds P children with no removal or ageing: N = P is not generational)")
    worst_ties: str = setting("oldest", choice("oldest", "earliest"), "removal = worst, equal fitness: oldest (highest age, then robot id) or earliest (lowest pool position: the reference's remove_worst_gene)")
    distance_first: str = setting("member", choice("member", "other"), "which body the positional distance takes first (the 'longest' side on equal organ counts): the scored member, or the other body (the reference's Novelty::distances)")
    cell_order: str = setting("x_fastest", choice("x_fastest", "x_slowest"), "order of organ cells in the positional distance's nearest-organ ties: x fastest, or x slowest (the reference's for x { for y { for z } } loop)")
    body_encoding: str = setting("asyncevo", registered("asyncevo.body.encoding", "BODY_ENCODINGS"), "body genome, decoder, mutation and crossover: asyncevo (normalised inputs + bias, presence output), reference (the reference framework's nn2 CPPN as it ran for the paper; its crossover returned parent 1) or reference_crossover (the same with nn2's crossover rule as written)")
    cppn_sums: str = setting("ordered", choice("ordered", "blas"), "asyncevo body CPPN's weighted sums: ordered (added point by point in predecessor order: a face's outputs never depend on the other faces queried with it, so mirror-image faces tie exactly and the site order breaks the tie) or blas (one matrix product per node, as recorded before issue 23: last bits depend on a face's place in the batch)")
    morph_extent: str = setting("voxels", choice("voxels", "connectors"), "width, depth, height of the morphological features: voxels (chassis voxel extent / 11) or connectors (bounding box of the organ connectors and the origin, metres / 0.55, the reference)")
