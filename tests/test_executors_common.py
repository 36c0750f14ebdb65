"""The executors' shared leaf: the work function, chunked submission, and the retry rule."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.evaluators import EvalRequest, TaskSettings
from asyncevo.evaluators.trivial import TrivialEvaluator
from asyncevo.executors.common import ChunkQueue, EvaluationFailed, evaluate_group, submit_in_chunks


def requests(n: int) -> list[EvalRequest]:
    return [EvalRequest(body=None, params=np.full(3, 0.1 * i), seed=i, task=TaskSettings(), eval_id=i) for i in range(n)]


class Batching(TrivialEvaluator):
    batch_size = 4

    def __init__(self) -> None:
        super().__init__()
        self.batches: list[int] = []

    def evaluate_many(self, reqs):
        self.batches.append(len(reqs))
        return super().evaluate_many(reqs)


def test_evaluate_group_batches_only_for_a_batching_evaluator():
    plain, batching = TrivialEvaluator(), Batching()
    out_plain, out_batched = evaluate_group(plain, requests(3)), evaluate_group(batching, requests(3))
    assert batching.batches == [3]
    assert [r.fitness for r, _ in out_plain] == [r.fitness for r, _ in out_batched]
    assert all(cpu >= 0.0 for _, cpu in out_plain + out_batched)


def test_submit_in_chunks_keeps_request_order():
    queue = ChunkQueue(retries=0)
    handles = submit_in_chunks(queue.add, requests(7), 3)
    assert [len(c.requests) for c in queue.pending] == [3, 3, 1]
    for chunk in queue.pending:
        chunk.future.set_result([(r.eval_id, 0.0) for r in chunk.requests])
    assert [h.result() for h in handles] == [(i, 0.0) for i in range(7)]


def test_a_chunk_is_retried_first_then_fails_with_every_reason():
    queue = ChunkQueue(retries=1)
    queue.add(requests(1))
    queue.add(requests(2)[1:])
    chunk = queue.pending.popleft()
    chunk.attempts += 1
    queue.retry(chunk, "worker died")
    assert queue.pending[0] is chunk  # a retried chunk goes first
    chunk = queue.pending.popleft()
    chunk.attempts += 1
    queue.retry(chunk, "timed out")
    assert chunk not in queue.pending
    with pytest.raises(EvaluationFailed, match=r"evaluation\(s\) \[0\] failed 2 time\(s\): worker died; timed out"):
        chunk.future.result()
    assert [f["reason"] for f in queue.failures] == ["worker died", "timed out"]
    queue.fail_all("no worker could start")
    assert not queue.pending
