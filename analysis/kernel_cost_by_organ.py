"""What a single kinematic request's real time follows: a least-squares fit of it against the body's organ counts.

    OPENBLAS_NUM_THREADS=1 python analysis/kernel_cost_by_organ.py [BODIES]

BODIES (default 60) random viable bodies (``benchmarks._robots.random_bodies``, stream
"organ-regression"), each with 4 random controllers and a 60 s task without the not-moved stop, as
``asyncevo bench kinematic``'s ``s_per_eval_single``: the first request builds the body's model, the
other three are timed alone (``KinematicEvaluator.evaluate``, the scalar kernel), and the least of the
three is kept. Printed: the timings' median and range, the fit ``base + c_leg legs + c_wheel wheels +
c_caster casters + c_sensor sensors`` (microseconds, with its R^2) and the median of legless and legged
bodies apart. At 41a737d on the quiet 2-core machine: base 150 us, 62 us per leg, 19 per sensor, 6 per
wheel, 2.5 per caster (R^2 0.96), medians 202 us legless and 382 legged.
"""
from __future__ import annotations

import sys
import time

import numpy as np

from asyncevo.benchmarks._robots import random_bodies, random_controllers
from asyncevo.costs.body import body_features
from asyncevo.evaluators.kinematic import KinematicEvaluator
from asyncevo.evaluators.protocol import EvalRequest, TaskSettings


def main(n_bodies: int = 60) -> None:
    task = TaskSettings(stop_if_still_after=60.0)
    evaluator = KinematicEvaluator()
    features, micros = [], []
    for i, plan in enumerate(random_bodies(n_bodies, "organ-regression")):
        params = random_controllers(plan, 4, "organ-regression", i)
        requests = [EvalRequest(plan, params[j], seed=j, task=task) for j in range(4)]
        evaluator.evaluate(requests[0])  # the body's model built, the kernel loaded
        timings = []
        for request in requests[1:]:
            t0 = time.perf_counter()
            evaluator.evaluate(request)
            timings.append(time.perf_counter() - t0)
        features.append(body_features(plan))
        micros.append(min(timings) * 1e6)
    x, y = np.array(features), np.array(micros)
    design = np.column_stack([np.ones(len(y)), x])
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    r2 = 1.0 - float(((y - design @ coef) ** 2).sum()) / float(((y - y.mean()) ** 2).sum())
    print(f"us per single evaluation: median {np.median(y):.1f}, mean {y.mean():.1f}, {y.min():.1f} - {y.max():.1f}")
    print("fit: base %.1f us + per leg %.1f, wheel %.1f, caster %.1f, sensor %.1f (R^2 %.2f)" % (*coef, r2))
    legless = x[:, 0] == 0
    print(f"median: legless {np.median(y[legless]):.1f} us ({legless.sum()} bodies), "
          f"legged {np.median(y[~legless]):.1f} us ({(~legless).sum()} bodies)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 60)
