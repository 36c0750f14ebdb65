"""Benchmark ``cost``: fit the ``body`` cost model to PyBullet CPU time, and test it on held-out bodies.

Random viable bodies are evaluated in PyBullet with random controllers, the not-moved stop disabled:
60 fit bodies each with two controllers for the full 60 s and one for 10 s (the length of a dropped
evaluation, which separates the set-up from the per-second cost), and 30 held-out bodies each with
``CONTROLLERS_HELD`` controllers for 60 s. The process CPU time of each evaluation is fitted by least
squares to

    cpu_s = setup_s + sim_time * (s_per_sim_s + sum_f c_f * count_f),   f in legs, wheels, casters, sensors

(the :class:`~asyncevo.costs.body.BodyCost` model). ``r2_holdout`` and ``median_rel_error_holdout``
compare the model's prediction with the held-out bodies' mean CPU time over their controllers (R^2
over bodies: how much of the body-to-body spread the model explains; a body-blind model such as
``sim_time`` scores <= 0 there). ``r2_holdout_voxels`` and ``median_rel_error_holdout_voxels`` are the
same for the model with a voxel-count term added (not a term of the cost model: it gained about 0.015
of R^2 in five runs, 0.847-0.865 against 0.831-0.848, not enough to change every default run's records).

What made the figure unstable (0.60-0.77 over four runs of the earlier version) and how it is
measured now:

- **Load drift between the phases.** The earlier version timed every fit body first and every held-out
  body after, once each. A shared machine's load changes over a minute, and process CPU time grows
  with it (caches and cores are shared), so the held-out bodies were measured at another "price" than
  the fit: an offset that R^2 counts in full. Now every evaluation is timed ``REPEATS`` times in
  passes over the whole set, fit and held-out bodies interleaved in one order, and each evaluation
  keeps the *minimum* of its timings: the quietest pass, and both sets see the same passes.
- **A slow pass.** Even on a quiet machine one pass can run slower than the others: in two of five
  runs the first pass's median timing was 8-10 % above the second's. With two passes the evaluations
  hit by it then have one good timing, and ``r2_holdout`` fell to 0.783 once in five runs (0.783-0.843,
  2026-12-17, 41a737d). Three passes: 0.810-0.855 in ten runs (0.838-0.855, then 0.810-0.832 at
  9950457); over the first five's timings, the minimum of their first two passes gave 0.804-0.858 and
  a single pass 0.725-0.845.
- **The model.** The organ counts alone explain about 0.7 of the body-to-body spread even with
  clean timings (leave-one-out on 24 bodies, min of 3 timings, 4 controllers each) and about 0.85 on
  the 30 held-out bodies here; the chassis' voxel count adds little (see ``r2_holdout_voxels``). The
  controller's share is small: repeated timings of one (body, controller) spread by ~3 %, and
  controllers on one body account for ~2 % of the variance across bodies, so two controllers per
  held-out body suffice.

``corr_<feature>`` is the correlation of the held-out bodies' mean CPU time with each feature. The
fitted coefficients are the figures ``setup_s``, ``s_per_sim_s`` and ``s_per_sim_s_per_<feature>``:
the ``[cost.body]`` defaults (:mod:`asyncevo.costs.body`) come from this benchmark on the reference
machine (the JSON file of ``asyncevo bench --json`` records which machine).
"""

from __future__ import annotations

import time

import numpy as np

from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.costs import BODY_ORGANS, body_features
from asyncevo.evaluators.protocol import EvalRequest, TaskSettings
from asyncevo.evaluators.pybullet.evaluator import PyBulletEvaluator

LONG_S, SHORT_S = 60.0, 10.0
CONTROLLERS_HELD = 2  # random controllers per held-out body, whose mean CPU time the model predicts
REPEATS = 3  # timings per evaluation, in passes over the whole set; the minimum is kept (2: r2_holdout 0.783 in one of five quiet runs)
FIT_FEATURES = tuple(f"{organ}s" for organ in BODY_ORGANS) + ("voxels",)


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


def fit_features(plan) -> np.ndarray:
    """The fitted features of a body: its organ counts then its voxel count (:data:`FIT_FEATURES`)."""
    return np.append(body_features(plan), float(plan.n_voxels))


def min_cpu_seconds(evaluator: PyBulletEvaluator, requests: list[EvalRequest], repeats: int) -> np.ndarray:
    """Process CPU seconds of each request: the minimum over ``repeats`` passes through the list."""
    best = np.full(len(requests), np.inf)
    for _ in range(repeats):
        for i, request in enumerate(requests):
            c0 = time.process_time()
            evaluator.evaluate(request)
            best[i] = min(best[i], time.process_time() - c0)
    return best


def _requests(bodies: list, n_fit: int) -> tuple[list[EvalRequest], list[tuple[str, int, float]]]:
    """Every timed request, fit and held-out bodies interleaved; ``(set, body index, sim_time)`` each."""
    long_task = TaskSettings(duration=LONG_S, stop_if_still_after=LONG_S)
    short_task = TaskSettings(duration=SHORT_S, stop_if_still_after=LONG_S)
    n_held = len(bodies) - n_fit
    order = [("fit", i) for i in range(n_fit)] + [("held", n_fit + i) for i in range(n_held)]
    order.sort(key=lambda item: (item[1] - (0 if item[0] == "fit" else n_fit)) / (n_fit if item[0] == "fit" else n_held))
    requests, tags = [], []
    for kind, i in order:
        plan = bodies[i]
        params = random_controllers(plan, max(2, CONTROLLERS_HELD), "cost", i)
        tasks = [long_task, long_task, short_task] if kind == "fit" else [long_task] * CONTROLLERS_HELD
        for j, task in enumerate(tasks):  # fit: two controllers for 60 s, the first again for 10 s
            requests.append(EvalRequest(plan, params[j % 2 if kind == "fit" else j], seed=i, task=task))
            tags.append((kind, i, task.duration))
    return requests, tags


def run(quick: bool) -> dict[str, float]:
    """Fit on 60 bodies (10 when ``quick``), test on 30 more (5); see the module docstring."""
    n_fit, n_held = (10, 5) if quick else (60, 30)
    bodies = random_bodies(n_fit + n_held, "cost")
    evaluator = PyBulletEvaluator()
    requests, tags = _requests(bodies, n_fit)
    min_cpu_seconds(evaluator, requests[:1], 1)  # warm-up (imports, caches)
    cpu = min_cpu_seconds(evaluator, requests, 1 if quick else REPEATS)
    is_fit = np.array([t[0] == "fit" for t in tags])
    feats_a = np.array([fit_features(bodies[t[1]]) for t in tags])
    times_a = np.array([t[2] for t in tags])
    held = list(range(n_fit, n_fit + n_held))
    held_cpu = np.array([cpu[[t[1] == i for t in tags]].mean() for i in held])
    held_feats = np.array([fit_features(bodies[i]) for i in held])
    out: dict[str, float] = {}
    for suffix, cols in (("", slice(0, len(BODY_ORGANS))), ("_voxels", slice(None))):
        coef = fit(feats_a[is_fit][:, cols], times_a[is_fit], cpu[is_fit])
        predicted = design(held_feats[:, cols], np.full(n_held, LONG_S)) @ coef
        out[f"r2_holdout{suffix}"] = r_squared(held_cpu, predicted)
        out[f"median_rel_error_holdout{suffix}"] = float(np.median(np.abs(predicted - held_cpu) / held_cpu))
        if not suffix:
            out["r2_fit"] = r_squared(cpu[is_fit], design(feats_a[is_fit][:, cols], times_a[is_fit]) @ coef)
            out["setup_s"], out["s_per_sim_s"] = float(coef[0]), float(coef[1])
            for name, value in zip(FIT_FEATURES[cols], coef[2:]):
                out[f"s_per_sim_s_per_{name[:-1]}"] = float(value)
    long = is_fit & (times_a == LONG_S)
    out["min_cpu_s_60s"] = float(cpu[long].min())
    out["max_cpu_s_60s"] = float(cpu[long].max())
    out["median_cpu_s_60s"] = float(np.median(cpu[long]))
    for j, name in enumerate(FIT_FEATURES):
        values = held_feats[:, j]
        out[f"corr_{name}"] = float(np.corrcoef(values, held_cpu)[0, 1]) if np.ptp(values) > 0 else float("nan")
    out["bodies_fit"], out["bodies_held_out"] = float(n_fit), float(n_held)
    out["repeats"] = float(1 if quick else REPEATS)
    return out
