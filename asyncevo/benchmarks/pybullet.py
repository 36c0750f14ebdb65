"""Benchmark ``pybullet``: real seconds per 60 s evaluation of random viable robots, and steps/s."""

from __future__ import annotations

import time

import numpy as np

from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.evaluators.protocol import EvalRequest, TaskSettings
from asyncevo.evaluators.pybullet.evaluator import PyBulletEvaluator


def run(quick: bool) -> dict[str, float]:
    """Evaluate 30 random viable robots (6 when ``quick``), each with one random controller, for the
    full 60 s (the not-moved stop disabled, so each evaluation costs a whole 60 s episode).

    Figures: ``median_s_per_eval`` (wall-clock s per evaluation, connect/build/settle included),
    ``p90_s_per_eval``, ``median_cpu_s_per_eval`` (process CPU time: less sensitive to a shared machine),
    ``steps_per_s`` (physics steps per wall-clock second over all evaluations), ``moved_share``.
    """
    n = 6 if quick else 30
    task = TaskSettings(stop_if_still_after=60.0)
    evaluator = PyBulletEvaluator()
    bodies = random_bodies(n, "pybullet")
    evaluator.evaluate(EvalRequest(bodies[0], random_controllers(bodies[0], 1, "pybullet", 0)[0], 0, task))  # warm-up
    wall, cpu, steps, moved = [], [], 0, 0
    for i, plan in enumerate(bodies):
        request = EvalRequest(plan, random_controllers(plan, 1, "pybullet", i)[0], seed=i, task=task)
        t0, c0 = time.perf_counter(), time.process_time()
        result = evaluator.evaluate(request)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        steps += result.steps
        moved += result.moved
    return {
        "median_s_per_eval": float(np.median(wall)),
        "p90_s_per_eval": float(np.percentile(wall, 90)),
        "median_cpu_s_per_eval": float(np.median(cpu)),
        "steps_per_s": steps / float(np.sum(wall)),
        "moved_share": moved / n,
        "evaluations": float(n),
    }
