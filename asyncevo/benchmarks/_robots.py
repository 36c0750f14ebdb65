"""Random viable robots with random controllers, shared by the evaluator benchmarks."""

from __future__ import annotations

import numpy as np

from asyncevo.body import random_viable
from asyncevo.body.plan import BodyPlan
from asyncevo.control.elman import n_params
from asyncevo.seeding import SeedTree


def random_bodies(n: int, stream: str, seed: int = 2024) -> list[BodyPlan]:
    """``n`` viable decoded random bodies from the named seed stream (non-viable ones skipped)."""
    rng = SeedTree(seed).rng("bench", stream, "bodies")
    return [random_viable(rng)[1] for _ in range(n)]


def random_controllers(plan: BodyPlan, k: int, stream: str, index: int, seed: int = 2024) -> np.ndarray:
    """``k`` controller parameter vectors, uniform in [-1, 1], for body number ``index`` of a stream."""
    rng = SeedTree(seed).rng("bench", stream, "controllers", index)
    return rng.uniform(-1.0, 1.0, (k, n_params(*plan.controller_shape)))
