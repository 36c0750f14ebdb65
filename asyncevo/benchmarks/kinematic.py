"""Benchmark ``kinematic``: real seconds per 60 s evaluation with the planar model, batched."""

from __future__ import annotations

import time

import numpy as np

from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.evaluators.kinematic import KinematicEvaluator
from asyncevo.evaluators.protocol import EvalRequest, TaskSettings

BATCH = 20  # controllers per body per batch: a NIP-ES population after its first restart


def run(quick: bool) -> dict[str, float]:
    """``BATCH`` random controllers on each of 20 random viable bodies (4 when ``quick``), full 60 s
    each (not-moved stop disabled, as in the ``pybullet`` benchmark).

    Figures: ``median_s_per_eval`` (median over bodies of one body's batch wall-clock time / ``BATCH``:
    what a learner's generation costs), ``s_per_eval_mixed`` (all bodies' requests in one
    ``evaluate_many`` call, which batches across bodies), ``s_per_eval_unbatched`` (median of single
    requests), ``cpu_s_per_eval_mixed``, ``batch``, ``moved_share``.
    """
    n = 4 if quick else 20
    task = TaskSettings(stop_if_still_after=60.0)
    evaluator = KinematicEvaluator()
    bodies = random_bodies(n, "kinematic")
    requests = []
    per_eval, alone, moved = [], [], 0
    for i, plan in enumerate(bodies):
        params = random_controllers(plan, BATCH, "kinematic", i)
        group = [EvalRequest(plan, params[j], seed=j, task=task) for j in range(BATCH)]
        requests += group
        t0 = time.perf_counter()
        results = evaluator.evaluate_many(group)
        per_eval.append((time.perf_counter() - t0) / BATCH)
        t0 = time.perf_counter()
        evaluator.evaluate(group[0])
        alone.append(time.perf_counter() - t0)
        moved += sum(r.moved for r in results)
    t0, c0 = time.perf_counter(), time.process_time()
    evaluator.evaluate_many(requests)
    mixed, mixed_cpu = time.perf_counter() - t0, time.process_time() - c0
    return {
        "median_s_per_eval": float(np.median(per_eval)),
        "s_per_eval_mixed": mixed / len(requests),
        "cpu_s_per_eval_mixed": mixed_cpu / len(requests),
        "s_per_eval_unbatched": float(np.median(alone)),
        "batch": float(BATCH),
        "moved_share": moved / len(requests),
    }
