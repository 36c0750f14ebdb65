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
    ``steps_per_s`` (physics steps per wall-clock second over all evaluations), ``moved_share``, and
    ``calibrated_setup_s`` / ``calibrated_s_per_sim_s``: the ``sim_time`` cost model's two constants
    (the ``[cost.sim_time]`` defaults, :mod:`asyncevo.costs.simple`, come from this benchmark).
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
    # calibration of the sim_time cost model: the same robots for 5 simulated seconds give the set-up
    # cost (connect, build, settle) by linear extrapolation; the slope is the cost per simulated second
    short_task = TaskSettings(duration=5.0, stop_if_still_after=60.0)
    short = []
    for i, plan in enumerate(bodies):
        request = EvalRequest(plan, random_controllers(plan, 1, "pybullet", i)[0], seed=i, task=short_task)
        t0 = time.perf_counter()
        evaluator.evaluate(request)
        short.append(time.perf_counter() - t0)
    slope = (float(np.median(wall)) - float(np.median(short))) / (task.duration - short_task.duration)
    setup = max(float(np.median(short)) - slope * short_task.duration, 0.0)
    return {
        "median_s_per_eval": float(np.median(wall)),
        "calibrated_setup_s": setup,
        "calibrated_s_per_sim_s": slope,
        "p90_s_per_eval": float(np.percentile(wall, 90)),
        "median_cpu_s_per_eval": float(np.median(cpu)),
        "steps_per_s": steps / float(np.sum(wall)),
        "moved_share": moved / n,
        "evaluations": float(n),
    }
