"""``executor`` benchmark: speed-up of the ``process`` executor (2 workers) over ``inline`` on PyBullet.

The same requests (random viable robots, random controllers, one generation of 10 per robot, as a
learner would submit them) are evaluated by both executors; the results must be identical.
"""

from __future__ import annotations

import functools
import time

import numpy as np

from asyncevo.body import decode, random_genome
from asyncevo.control import n_params
from asyncevo.executors.inline import InlineExecutor
from asyncevo.executors.process import ProcessExecutor
from asyncevo.evaluators.protocol import EvalRequest, TaskSettings
from asyncevo.runner import make_evaluator
from asyncevo.seeding import SeedTree


def bench_requests(n_robots: int, per_robot: int, seed: int = 0) -> list[EvalRequest]:
    """``n_robots`` random viable robots x ``per_robot`` random controllers each."""
    tree = SeedTree(seed)
    rng = tree.rng("bench", "bodies")
    requests: list[EvalRequest] = []
    while len(requests) < n_robots * per_robot:
        plan = decode(random_genome(rng))
        if not plan.viable:
            continue
        size = n_params(*plan.controller_shape)
        for _ in range(per_robot):
            requests.append(
                EvalRequest(body=plan, params=rng.uniform(-1, 1, size), seed=int(rng.integers(2**31)), task=TaskSettings(), eval_id=len(requests))
            )
    return requests


def _timed(executor, requests: list[EvalRequest]) -> tuple[float, list]:
    t0 = time.perf_counter()
    handles = executor.submit(requests)
    results = [h.result()[0] for h in handles]
    return time.perf_counter() - t0, results


def same_results(a: list, b: list) -> bool:
    """Whether two result lists agree (fitness, moved, steps and trajectory, in order)."""
    return all(
        x.fitness == y.fitness and x.moved == y.moved and x.steps == y.steps and np.array_equal(x.trajectory, y.trajectory)
        for x, y in zip(a, b)
    )


def _spin(n: int) -> float:
    t0 = time.perf_counter()
    x = 0
    for i in range(n):
        x += i
    return time.perf_counter() - t0


def parallel_ceiling(workers: int = 2, n: int = 6_000_000) -> float:
    """Throughput of ``workers`` processes spinning at once over one process alone: what this
    machine's cores can give at best (shared or hyper-threaded vCPUs give less than ``workers``)."""
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    alone = min(_spin(n) for _ in range(2))
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        list(pool.map(_spin, [1000] * workers))  # start the processes
        together = max(pool.map(_spin, [n] * workers))
    return workers * alone / together


def run(quick: bool = False) -> dict[str, float]:
    requests = bench_requests(2 if quick else 6, 10)
    factory = functools.partial(make_evaluator, "pybullet")
    inline = InlineExecutor(factory)
    inline.submit(requests[:1])[0].result()  # warm-up
    t_inline, r_inline = _timed(inline, requests)
    with ProcessExecutor(factory, workers=2) as pool:
        pool.wait_ready()
        _timed(pool, requests[:2])  # warm the workers
        t_pool, r_pool = _timed(pool, requests)
    if not same_results(r_inline, r_pool):
        raise RuntimeError("executor benchmark: process results differ from inline results")
    return {
        "speedup_2_workers": t_inline / t_pool,
        "machine_parallel_ceiling_2": parallel_ceiling(2),
        "inline_s_per_eval": t_inline / len(requests),
        "process_s_per_eval": t_pool / len(requests),
        "identical_results": 1.0,
    }
