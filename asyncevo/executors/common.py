"""What every executor shares: the work function, the future handle, chunks and failure accounting.

A leaf module (it imports no other executor), so the inline, process, Ray and recorded executors each
import it and never one another.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any

from asyncevo.evaluators.protocol import EvalRequest, EvalResult
from asyncevo.protocols import Evaluator, EvaluatorFactory

DEFAULT_RETRIES = 2  # retries of an evaluation chunk whose worker raised, died or hung
DEFAULT_TIMEOUT_S = 600.0  # real seconds one evaluation chunk may take before its worker is replaced


@dataclass(frozen=True)
class ExecutorOptions:
    """How an executor is set up: ``workers`` (None: one per core or Ray CPU), ``retries`` of a failed
    chunk, the real-time limit of one chunk in seconds (None: no limit), the Ray ``address``."""

    workers: int | None = None
    retries: int = DEFAULT_RETRIES
    timeout_s: float | None = DEFAULT_TIMEOUT_S
    address: str | None = None


def evaluate_group(evaluator: Evaluator, requests: list[EvalRequest]) -> list[tuple[EvalResult, float]]:
    """Evaluate requests with one evaluator, batched when it batches; returns (result, CPU seconds)
    each (a batch's CPU time is shared equally)."""
    if evaluator.batch_size > 1 and len(requests) > 1:
        t0 = time.process_time()
        results = list(evaluator.evaluate_many(requests))
        share = (time.process_time() - t0) / len(requests)
        return [(r, share) for r in results]
    out = []
    for request in requests:
        t1 = time.process_time()
        result = evaluator.evaluate(request)
        out.append((result, time.process_time() - t1))
    return out


def batch_size_of(make_evaluator: EvaluatorFactory) -> int:
    """The batch size of the evaluators ``make_evaluator`` builds (it builds one to ask)."""
    return int(make_evaluator().batch_size)


class ClosingContext:
    """``with executor:`` closes it at the end (an executor defines ``close``)."""

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self) -> Any:  # the executor itself
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class FutureHandle:
    """The handle of request ``index`` of a chunk whose results a future will hold."""

    __slots__ = ("_future", "_index")

    def __init__(self, future: Future, index: int) -> None:
        self._future, self._index = future, index

    def result(self) -> tuple[EvalResult, float]:
        return self._future.result()[self._index]


class EvaluationFailed(RuntimeError):
    """A request failed every attempt; the message lists the eval ids and the reasons."""


def gave_up(eval_ids: list[int], reasons: list[str]) -> EvaluationFailed:
    """The error of requests that failed every attempt, with every reason."""
    return EvaluationFailed(f"evaluation(s) {eval_ids} failed {len(reasons)} time(s): {'; '.join(reasons)}")


@dataclass
class Chunk:
    """Requests evaluated together by one worker, the future of their results and their attempts."""

    chunk_id: int
    requests: list[EvalRequest]
    future: Future
    attempts: int = 0
    reasons: list[str] = field(default_factory=list)


class ChunkQueue:
    """Chunks waiting for a worker (first in, first out; a retried chunk goes first), with the retry
    rule and the log of failed attempts (``failures``, which the manifest records). ``lock`` guards
    ``pending``: the submitting thread and an executor's feeder thread share it."""

    def __init__(self, retries: int) -> None:
        self.retries = retries
        self.failures: list[dict[str, Any]] = []
        self.pending: deque[Chunk] = deque()
        self.lock = threading.RLock()
        self._next_id = 0

    def add(self, requests: list[EvalRequest]) -> Future:
        """Queue one chunk; its future will hold ``[(EvalResult, cpu_s), ...]``."""
        future: Future = Future()
        with self.lock:
            self.pending.append(Chunk(self._next_id, list(requests), future))
            self._next_id += 1
        return future

    def retry(self, chunk: Chunk, reason: str) -> None:
        """Record a failed attempt of ``chunk``: queue it again (first), or, after ``1 + retries``
        attempts, fail its future with :class:`EvaluationFailed` listing every reason."""
        ids = [r.eval_id for r in chunk.requests]
        chunk.reasons.append(reason)
        self.failures.append({"eval_ids": ids, "attempt": chunk.attempts, "reason": reason})
        if chunk.attempts > self.retries:
            chunk.future.set_exception(gave_up(ids, chunk.reasons))
            return
        with self.lock:
            self.pending.appendleft(chunk)

    def fail_all(self, reason: str) -> None:
        """Fail every waiting chunk (nothing can compute them any more)."""
        with self.lock:
            waiting, self.pending = list(self.pending), deque()
        for chunk in waiting:
            chunk.future.set_exception(EvaluationFailed(reason))

    def cancel_all(self) -> None:
        with self.lock:
            for chunk in self.pending:
                chunk.future.cancel()


def submit_in_chunks(add: Callable[[list[EvalRequest]], Future], requests: list[EvalRequest], size: int) -> list[FutureHandle]:
    """Split ``requests`` into chunks of ``size``, ``add`` each (it returns the chunk's future) and
    return one handle per request, in order."""
    handles: list[FutureHandle] = []
    for start in range(0, len(requests), size):
        chunk = requests[start : start + size]
        future = add(chunk)
        handles.extend(FutureHandle(future, i) for i in range(len(chunk)))
    return handles
