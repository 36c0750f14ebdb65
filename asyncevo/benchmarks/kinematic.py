"""Benchmark ``kinematic``: real seconds per 60 s evaluation with the planar model (the compiled
kernel), alone and in batches, and what compiling the kernel costs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.evaluators.kinematic import KinematicEvaluator
from asyncevo.evaluators.kinematic_settings import ARITHMETICS, KinematicSettings
from asyncevo.evaluators.protocol import EvalRequest, TaskSettings

BATCH = 20  # controllers per body per batch: a NIP-ES population after its first restart


def run(quick: bool) -> dict[str, float]:
    """``BATCH`` random controllers on each of 20 random viable bodies (4 when ``quick``), full 60 s
    each (not-moved stop disabled, as in the ``pybullet`` benchmark).

    Figures: ``median_s_per_eval`` (median over bodies of one body's batch wall-clock time / ``BATCH``:
    what a learner's generation costs), ``s_per_eval_mixed`` (all bodies' requests in one
    ``evaluate_many`` call), ``s_per_eval_single`` (median of one request alone, its body seen before
    and the request before it a single one of the same body: the usual case, a learner evaluates one
    body 200 times; ``s_per_eval_single_numpy``, ``s_per_eval_single_fast``: the same with each
    ``[task.kinematic]`` arithmetic, measured interleaved with it), ``s_per_eval_single_after_group``
    (one request alone right after the lane kernel ran the body's group: ~0.1 ms more, the scalar
    kernel's code and data fetched again), ``s_per_eval_single_new_body`` (one
    request of a body never seen: building the body's model included), ``cpu_s_per_eval_mixed``,
    ``batch``, ``moved_share``; and, in fresh processes, ``compile_s_first_call`` (the first evaluation
    with an empty numba cache: compiling the scalar kernel), ``compile_s_first_group`` (then, in the
    same process, the first generation of ``BATCH`` members of one body: compiling the lane
    kernel, :mod:`~asyncevo.evaluators.kinematic_jit_lanes`), ``cached_first_call_s`` and
    ``cached_first_group_s`` (the same calls in a new process with the cache filled) and
    ``cached_import_s`` (importing the kernel then).
    """
    n = 4 if quick else 20
    task = TaskSettings(stop_if_still_after=60.0)
    compile_figures = _fresh_process_figures()
    evaluator = KinematicEvaluator()
    other = {a: KinematicEvaluator(KinematicSettings(arithmetic=a)) for a in ARITHMETICS}  # each arithmetic alone
    bodies = random_bodies(n, "kinematic")
    warm = random_bodies(1, "kinematic-warm-up")[0]
    for ev in (evaluator, *other.values()):
        ev.evaluate(EvalRequest(warm, random_controllers(warm, 1, "kinematic-warm-up", 0)[0], 0, task))
    requests = []
    per_eval, alone, after_group, new_body, moved = [], [], [], [], 0
    alone_in: dict[str, list[float]] = {a: [] for a in ARITHMETICS}
    for i, plan in enumerate(bodies):
        params = random_controllers(plan, BATCH, "kinematic", i)
        group = [EvalRequest(plan, params[j], seed=j, task=task) for j in range(BATCH)]
        requests += group
        t0 = time.perf_counter()
        KinematicEvaluator().evaluate(group[0])  # a fresh model cache: the body is new to it
        new_body.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        results = evaluator.evaluate_many(group)
        per_eval.append((time.perf_counter() - t0) / BATCH)
        t0 = time.perf_counter()
        evaluator.evaluate(group[1])  # right after the lane kernel's group: the scalar kernel's caches cold
        after_group.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        evaluator.evaluate(group[2])  # after a single request of the body, as the arithmetics' figures below
        alone.append(time.perf_counter() - t0)
        for a, ev in other.items():  # interleaved with the default's: the same load
            ev.evaluate(group[0])  # its model built
            t0 = time.perf_counter()
            ev.evaluate(group[1])
            alone_in[a].append(time.perf_counter() - t0)
        moved += sum(r.moved for r in results)
    t0, c0 = time.perf_counter(), time.process_time()
    evaluator.evaluate_many(requests)
    mixed, mixed_cpu = time.perf_counter() - t0, time.process_time() - c0
    return {
        "median_s_per_eval": float(np.median(per_eval)),
        "s_per_eval_mixed": mixed / len(requests),
        "cpu_s_per_eval_mixed": mixed_cpu / len(requests),
        "s_per_eval_single": float(np.median(alone)),
        "s_per_eval_single_after_group": float(np.median(after_group)),
        "s_per_eval_single_new_body": float(np.median(new_body)),
        **{f"s_per_eval_single_{a}": float(np.median(t)) for a, t in alone_in.items()},
        "batch": float(BATCH),
        "moved_share": moved / len(requests),
        **compile_figures,
    }


_FIRST_CALL = """
import json, time
t0 = time.perf_counter()
from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.evaluators.kinematic import KinematicEvaluator
from asyncevo.evaluators.protocol import EvalRequest
import asyncevo.evaluators.kinematic_jit
t1 = time.perf_counter()
plan = random_bodies(1, "kinematic-warm-up")[0]
KinematicEvaluator().evaluate(EvalRequest(plan, random_controllers(plan, 1, "kinematic-warm-up", 0)[0], 0))
t2 = time.perf_counter()
group = [EvalRequest(plan, p, j) for j, p in enumerate(random_controllers(plan, {batch}, "kinematic-warm-up", 1))]
KinematicEvaluator().evaluate_many(group)
print(json.dumps({{"import_s": t1 - t0, "first_call_s": t2 - t1, "first_group_s": time.perf_counter() - t2}}))
"""


def _fresh_process_figures() -> dict[str, float]:
    """The kernel's first call in new processes: with an empty numba cache, then with it filled."""
    with tempfile.TemporaryDirectory(prefix="asyncevo-numba-cache-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)

        def once() -> dict[str, float]:
            done = subprocess.run([sys.executable, "-c", _FIRST_CALL.format(batch=BATCH)], env=env, capture_output=True,
                                  text=True, check=True)
            return json.loads(done.stdout.strip().splitlines()[-1])

        cold, warm = once(), once()
    return {"compile_s_first_call": cold["first_call_s"], "compile_s_first_group": cold["first_group_s"],
            "cached_first_call_s": warm["first_call_s"], "cached_first_group_s": warm["first_group_s"],
            "cached_import_s": warm["import_s"]}
