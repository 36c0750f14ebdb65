from dataclasses import dataclass, field

import numpy as np
import pytest

from asyncevo.engine.queue import ReadyQueue


_ids = iter(range(10**9))


@dataclass
class J:
    name: str
    t_ready: float
    eval_id: int = field(default_factory=lambda: next(_ids))


def drain(q):
    return [q.pop() for _ in range(len(q))]


def test_fifo_takes_earliest_ready_first_and_shuffles_ties_reproducibly():
    jobs = [J(f"b{i}", 2.0, i) for i in range(5)] + [J(f"a{i}", 1.0, 5 + i) for i in range(5)]
    q = ReadyQueue("fifo", np.random.default_rng(1))
    q.push_many(jobs[:5])
    q.push_many(jobs[5:])
    out = drain(q)
    assert [j.t_ready for j in out] == [1.0] * 5 + [2.0] * 5
    q2 = ReadyQueue("fifo", np.random.default_rng(1))
    q2.push_many(jobs[5:])
    q2.push_many(jobs[:5])
    assert [j.name for j in drain(q2)] == [j.name for j in out]


def test_tie_order_of_two_jobs_does_not_depend_on_what_else_is_queued():
    a, b = J("a", 0.0, 11), J("b", 0.0, 12)
    q1 = ReadyQueue("fifo", np.random.default_rng(4))
    q1.push_many([a, b])
    first = q1.pop().name
    q2 = ReadyQueue("fifo", np.random.default_rng(4))
    q2.push_many([J("x", 0.0, 99), b, J("y", 0.0, 98), a])
    order = [j.name for j in drain(q2) if j.name in "ab"]
    assert order[0] == first


def test_tie_keys_are_uniform():
    from asyncevo.engine.queue import tie_key

    keys = np.array([tie_key(123, i) for i in range(20000)])
    assert 0.0 <= keys.min() and keys.max() < 1.0
    assert abs(keys.mean() - 0.5) < 0.01
    assert np.histogram(keys, bins=10, range=(0, 1))[0].min() > 1800


def test_tie_keys_keep_their_values():
    """The keys of runs recorded before (splitmix64 of seed and eval id); an order's precomputed base
    gives the same ones."""
    from asyncevo.engine.queue import tie_base, tie_key, tie_key_at

    cases = [(0, 0), (123, 7), (2**63 - 2, 10**9), (987654321, 5)]
    expected = ["0x1.5a485874402c0p-2", "0x1.f860c39a89920p-6", "0x1.d33cf330f5c00p-3", "0x1.ecdc31f4e6c30p-3"]
    assert [tie_key(s, e).hex() for s, e in cases] == expected
    assert [tie_key_at(tie_base(s), e).hex() for s, e in cases] == expected


def test_fifo_ties_are_not_always_in_insertion_order():
    orders = set()
    for seed in range(10):
        q = ReadyQueue("fifo", np.random.default_rng(seed))
        q.push_many([J(str(i), 0.0) for i in range(6)])
        orders.add(tuple(j.name for j in drain(q)))
    assert len(orders) > 1


def test_lifo_takes_latest_ready_first():
    q = ReadyQueue("lifo", np.random.default_rng(0))
    q.push_many([J("old", 1.0), J("older", 0.5)])
    q.push_many([J("new", 3.0)])
    assert [j.name for j in drain(q)] == ["new", "old", "older"]


def test_random_is_uniform_enough_and_seeded():
    counts = np.zeros(4)
    for seed in range(400):
        q = ReadyQueue("random", np.random.default_rng(seed))
        q.push_many([J(str(i), float(i)) for i in range(4)])
        counts[int(q.pop().name)] += 1
    assert counts.min() > 60  # each of 4 is picked about 100 times out of 400
    a = ReadyQueue("random", np.random.default_rng(3))
    b = ReadyQueue("random", np.random.default_rng(3))
    for q in (a, b):
        q.push_many([J(str(i), 0.0) for i in range(8)])
    assert [j.name for j in drain(a)] == [j.name for j in drain(b)]


def test_unknown_order_is_rejected():
    with pytest.raises(ValueError, match="unknown dispatch order"):
        ReadyQueue("sjf", np.random.default_rng(0))


def test_a_new_dispatch_order_is_one_class_and_one_registration(monkeypatch, tmp_path):
    import heapq

    from asyncevo.engine import queue
    from engine_helpers import run_trivial, small_config

    monkeypatch.setattr(queue, "DISPATCH_ORDERS", queue.DISPATCH_ORDERS.copy())

    @queue.DISPATCH_ORDERS.register("lowest_id")
    class LowestId:  # no base class: the DispatchOrder protocol is structural
        def __init__(self, rng):
            self._heap = []

        def __len__(self):
            return len(self._heap)

        def push_many(self, jobs):
            for job in jobs:
                heapq.heappush(self._heap, (job.eval_id, job))

        def pop(self):
            return heapq.heappop(self._heap)[1]

    config = small_config(cluster={"dispatch": "lowest_id", "cores": 2}, stop={"robots": 8})  # validation reads the registry
    engine, outcome = run_trivial(config, tmp_path / "run")
    assert outcome.counts["robots_finished"] >= 8
    assert isinstance(engine.cluster.queue, LowestId)


def test_unknown_dispatch_order_names_the_registered_ones():
    with pytest.raises(ValueError, match="choose from fifo, lifo, random"):
        ReadyQueue("sideways", np.random.default_rng(0))


def test_tie_keys_of_a_block_are_the_keys_one_by_one():
    """``TieKeys`` (1024 ids at once, numpy) gives ``tie_key``'s bits for ids in any order, across blocks."""
    from asyncevo.engine.queue import TIE_BLOCK, TIE_BLOCKS_KEPT, TieKeys, tie_key

    rng = np.random.default_rng(5)
    for seed in (0, 123, 2**63 - 2, int(rng.integers(0, 2**63 - 1))):
        keys = TieKeys(seed)
        ids = [0, 1, TIE_BLOCK - 1, TIE_BLOCK, 10**9, 2**40 + 3, *rng.integers(0, 10**7, 300).tolist(), 5]
        assert [keys(i).hex() for i in ids] == [tie_key(seed, i).hex() for i in ids]
        assert len(keys._blocks) <= TIE_BLOCKS_KEPT
