"""Benchmark ``decode``: milliseconds to decode a random CPPN genome, and the share of viable bodies."""

from __future__ import annotations

import time

import numpy as np

from asyncevo.body import decode, random_genome
from asyncevo.seeding import SeedTree


def run(quick: bool) -> dict[str, float]:
    """Decode 200 random genomes (20 when ``quick``), each timed alone after one warm-up decode.

    Figures: ``median_ms`` and ``p90_ms`` (wall-clock ms per decode, genome generation not timed),
    ``viable_share`` (fraction with at least one wheel or leg), ``mean_organs``, ``mean_voxels``.
    """
    n = 20 if quick else 200
    rng = SeedTree(0).rng("bench", "decode")
    genomes = [random_genome(rng) for _ in range(n)]
    decode(genomes[0])  # warm-up: imports, caches
    times_ms = []
    plans = []
    for genome in genomes:
        t0 = time.perf_counter()
        plan = decode(genome)
        times_ms.append((time.perf_counter() - t0) * 1e3)
        plans.append(plan)
    return {
        "median_ms": float(np.median(times_ms)),
        "p90_ms": float(np.percentile(times_ms, 90)),
        "viable_share": float(np.mean([p.viable for p in plans])),
        "mean_organs": float(np.mean([len(p.organs) for p in plans])),
        "mean_voxels": float(np.mean([p.n_voxels for p in plans])),
        "genomes": float(n),
    }
