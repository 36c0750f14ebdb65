"""The shortest_first dispatch order: smallest expected duration first, then earliest ready, then the
seeded tie key; it reads only what a QueuedJob offers (its contract and re-timing: test_contracts.py)."""

from dataclasses import dataclass

import numpy as np

from asyncevo.engine.queue import ReadyQueue


@dataclass(frozen=True)
class Waiting:
    eval_id: int
    robot_id: int
    t_ready: float
    expected_s: float


def drain(q):
    return [q.pop().eval_id for _ in range(len(q))]


def test_the_smallest_expected_duration_goes_first_then_the_earliest_ready():
    q = ReadyQueue("shortest_first", np.random.default_rng(0))
    q.push_many([Waiting(0, 0, 0.0, 3.0), Waiting(1, 1, 0.0, 1.0), Waiting(2, 2, 2.0, 1.0), Waiting(3, 0, 1.0, 0.5)])
    assert drain(q) == [3, 1, 2, 0]


def test_ties_are_seeded_and_do_not_depend_on_what_else_is_queued():
    same = [Waiting(i, 0, 0.0, 1.0) for i in range(8)]
    orders = {tuple(drain(_filled(seed, same))) for seed in range(6)}
    assert len(orders) > 1  # not insertion order
    alone = drain(_filled(4, same[:2]))
    crowded = [e for e in drain(_filled(4, [Waiting(50, 1, 0.0, 1.0), *reversed(same[:2]), Waiting(51, 2, 0.0, 1.0)])) if e < 2]
    assert alone == crowded


def test_a_cost_model_that_cannot_tell_jobs_apart_makes_it_fifo():
    jobs = [Waiting(i, i % 3, float(i // 3), 0.0) for i in range(9)]
    assert drain(_filled(2, jobs)) == drain(_filled(2, jobs, order="fifo"))


def _filled(seed, jobs, order="shortest_first"):
    q = ReadyQueue(order, np.random.default_rng(seed))
    q.push_many(list(jobs))
    return q
