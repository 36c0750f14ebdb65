"""``ray`` benchmark: evaluations/s of the Ray executor against the process executor on this machine,
for the kinematic and the PyBullet evaluators (same requests, same number of workers, identical
results required). Figure ``speedup_vs_process`` is the PyBullet ratio (Ray / process), the one
that matters for real studies; the kinematic ratio shows Ray's per-task overhead on cheap work."""

from __future__ import annotations

import functools
import os
import time

from asyncevo.benchmarks.executor import same_results, bench_requests
from asyncevo.executors.process import ProcessExecutor
from asyncevo.runner import make_evaluator


def _rate(executor, requests) -> tuple[float, list]:
    executor.submit(requests[:2])[0].result()  # warm the workers
    t0 = time.perf_counter()
    results = [h.result()[0] for h in executor.submit(requests)]
    return len(requests) / (time.perf_counter() - t0), results


def run(quick: bool = False) -> dict[str, float]:
    from asyncevo.executors.ray_actors import RayExecutor, init_ray

    workers = os.cpu_count() or 1
    ray = init_ray(None, workers)
    figures: dict[str, float] = {}
    try:
        for name, robots, per_robot in (("kinematic", 8 if quick else 30, 32), ("pybullet", 2 if quick else 6, 10)):
            requests = bench_requests(robots, per_robot, seed=3)
            factory = functools.partial(make_evaluator, name)
            with ProcessExecutor(factory, workers=workers) as pool:
                pool.wait_ready()
                process_rate, process_results = _rate(pool, requests)
            with RayExecutor(factory, workers=workers) as rex:
                ray_rate, ray_results = _rate(rex, requests)
            if not same_results(process_results, ray_results):
                raise RuntimeError(f"ray benchmark: {name} results differ between ray and process")
            figures[f"{name}_process_evals_per_s"] = process_rate
            figures[f"{name}_ray_evals_per_s"] = ray_rate
            figures[f"{name}_speedup_vs_process"] = ray_rate / process_rate
    finally:
        ray.shutdown()
    figures["speedup_vs_process"] = figures["pybullet_speedup_vs_process"]
    return figures
