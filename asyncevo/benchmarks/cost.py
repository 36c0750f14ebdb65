"""Benchmark ``cost``: fit the ``body`` cost model to PyBullet CPU time, and test it on held-out bodies.

Random viable bodies are evaluated in PyBullet with random controllers, the not-moved stop disabled:
60 bodies each with two controllers for the full 60 s and one for 10 s (the length of a dropped
evaluation, which separates the set-up from the per-second cost). The process CPU time of each
evaluation (less sensitive than wall time to a shared machine) is fitted by least squares to

    cpu_s = setup_s + sim_time * (s_per_sim_s + sum_f c_f * count_f),   f in legs, wheels, casters, sensors

(the :class:`~asyncevo.costs.body.BodyCost` model). 30 more bodies are held out, each evaluated
for 60 s with 4 random controllers: ``r2_holdout`` and ``median_rel_error_holdout`` compare the
model's prediction with their mean CPU time (R^2 over bodies: how much of the body-to-body spread the
model explains; a body-blind model such as ``sim_time`` scores <= 0 there). A cost model sees the
body, not the controller, and one controller's cost differs from another's on the same body (two
random controllers' CPU times correlate at about 0.83), hence the mean over controllers.
``corr_<feature>`` is the correlation of the held-out bodies' mean CPU time with each candidate
feature (voxels included, to show why it is not in the model). The fitted coefficients are the figures ``setup_s``, ``s_per_sim_s`` and
``s_per_sim_s_per_<organ>``: the ``cost.body_*`` defaults in :mod:`asyncevo.config` come from this
benchmark on the reference machine (the JSON file of ``asyncevo bench --json`` records which machine).
"""

from __future__ import annotations

import time

import numpy as np

from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.costs import BODY_ORGANS, body_features
from asyncevo.evaluators.protocol import EvalRequest, TaskSettings
from asyncevo.evaluators.pybullet.evaluator import PyBulletEvaluator

LONG_S, SHORT_S = 60.0, 10.0
CONTROLLERS_HELD = 4  # random controllers per held-out body, whose mean CPU time the model predicts


def design(features: np.ndarray, sim_time: np.ndarray) -> np.ndarray:
    """Rows ``[1, T, T * f_1, ..., T * f_k]`` of the least-squares problem (features ``(n, k)``)."""
    t = np.asarray(sim_time, dtype=np.float64)[:, None]
    return np.hstack([np.ones_like(t), t, t * features])


def fit(features: np.ndarray, sim_time: np.ndarray, cpu_s: np.ndarray) -> np.ndarray:
    """Least-squares coefficients ``[setup_s, s_per_sim_s, c_1, ..., c_k]``."""
    coef, *_ = np.linalg.lstsq(design(features, sim_time), np.asarray(cpu_s, dtype=np.float64), rcond=None)
    return coef


def r_squared(measured: np.ndarray, predicted: np.ndarray) -> float:
    """Coefficient of determination of ``predicted`` against ``measured``."""
    measured, predicted = np.asarray(measured, dtype=np.float64), np.asarray(predicted, dtype=np.float64)
    total = float(((measured - measured.mean()) ** 2).sum())
    return 1.0 - float(((measured - predicted) ** 2).sum()) / total if total > 0 else float("nan")


def _cpu_seconds(evaluator: PyBulletEvaluator, request: EvalRequest) -> float:
    c0 = time.process_time()
    evaluator.evaluate(request)
    return time.process_time() - c0


def run(quick: bool) -> dict[str, float]:
    """Fit on 60 bodies (10 when ``quick``), test on 30 more (5); see the module docstring."""
    n_fit, n_held = (10, 5) if quick else (60, 30)
    bodies = random_bodies(n_fit + n_held, "cost")
    evaluator = PyBulletEvaluator()
    long_task = TaskSettings(duration=LONG_S, stop_if_still_after=LONG_S)
    short_task = TaskSettings(duration=SHORT_S, stop_if_still_after=LONG_S)
    params = [random_controllers(plan, CONTROLLERS_HELD, "cost", i) for i, plan in enumerate(bodies)]
    _cpu_seconds(evaluator, EvalRequest(bodies[0], params[0][0], 0, short_task))  # warm-up (imports, caches)
    feats, times, cpu = [], [], []
    for i, plan in enumerate(bodies[:n_fit]):
        for j, task in enumerate((long_task, long_task, short_task)):  # two controllers for 60 s, one for 10 s
            feats.append(body_features(plan))
            times.append(task.duration)
            cpu.append(_cpu_seconds(evaluator, EvalRequest(plan, params[i][j % 2], seed=i, task=task)))
    feats_a, times_a, cpu_a = np.array(feats), np.array(times), np.array(cpu)
    coef = fit(feats_a, times_a, cpu_a)
    held = bodies[n_fit:]
    held_cpu = np.array([np.mean([_cpu_seconds(evaluator, EvalRequest(plan, params[n_fit + i][j], seed=i, task=long_task))
                                  for j in range(CONTROLLERS_HELD)]) for i, plan in enumerate(held)])
    held_feats = np.array([body_features(plan) for plan in held])
    predicted = design(held_feats, np.full(len(held), LONG_S)) @ coef
    long = times_a == LONG_S
    out: dict[str, float] = {
        "r2_holdout": r_squared(held_cpu, predicted),
        "median_rel_error_holdout": float(np.median(np.abs(predicted - held_cpu) / held_cpu)),
        "r2_fit": r_squared(cpu_a, design(feats_a, times_a) @ coef),
        "min_cpu_s_60s": float(cpu_a[long].min()),
        "max_cpu_s_60s": float(cpu_a[long].max()),
        "median_cpu_s_60s": float(np.median(cpu_a[long])),
        "setup_s": float(coef[0]),
        "s_per_sim_s": float(coef[1]),
    }
    for organ, value in zip(BODY_ORGANS, coef[2:]):
        out[f"s_per_sim_s_per_{organ}"] = float(value)
    candidates = {f"{organ}s": held_feats[:, j] for j, organ in enumerate(BODY_ORGANS)}
    candidates["voxels"] = np.array([plan.n_voxels for plan in held], dtype=np.float64)
    for name, values in candidates.items():
        out[f"corr_{name}"] = float(np.corrcoef(values, held_cpu)[0, 1]) if np.ptp(values) > 0 else float("nan")
    out["bodies_fit"], out["bodies_held_out"] = float(n_fit), float(n_held)
    return out
