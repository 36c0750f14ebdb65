"""Executors: where evaluation requests are really computed.

``submit(requests)`` is called the moment a learner asks (all of a generation at once) and returns one
handle per request; ``handle.result()`` gives ``(EvalResult, cpu_seconds)`` and blocks only if the
result is not there yet. Results depend only on the requests, so the executor and its number of
workers change speed, never results.

- ``inline``: computes in this process, lazily, when a result is first needed (a batching evaluator
  computes the whole submitted group then).
- ``process``: a pool of local worker processes (default: one per core), each building its evaluator
  once and keeping it warm, retrying evaluations whose worker failed (:mod:`asyncevo.engine.pool`).
  Evaluators that batch (``batch_size > 1``, e.g. the kinematic one) get requests in chunks of that
  size; others one request per task.
- ``ray``: the same over a Ray cluster (:mod:`asyncevo.engine.ray_executor`, optional extra).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

from asyncevo.engine.limits import DEFAULT_RETRIES, DEFAULT_TIMEOUT_S  # re-exported for the runner
from asyncevo.errors import UserError
from asyncevo.evaluators.protocol import EvalRequest, EvalResult

EvaluatorFactory = Callable[[], Any]


def evaluate_group(evaluator: Any, requests: list[EvalRequest]) -> list[tuple[EvalResult, float]]:
    """Evaluate requests with one evaluator, batching when it can; returns (result, cpu seconds) each."""
    t0 = time.process_time()
    many = getattr(evaluator, "evaluate_many", None)
    if many is not None and len(requests) > 1:
        results = list(many(requests))
        share = (time.process_time() - t0) / len(requests)
        return [(r, share) for r in results]
    out = []
    for request in requests:
        t1 = time.process_time()
        result = evaluator.evaluate(request)
        out.append((result, time.process_time() - t1))
    return out


class _Lazy:
    """A handle whose request is computed on first use (inline executor)."""

    __slots__ = ("_group", "_index")

    def __init__(self, group: "_LazyGroup", index: int) -> None:
        self._group, self._index = group, index

    def result(self) -> tuple[EvalResult, float]:
        return self._group.results()[self._index]


class _LazyGroup:
    __slots__ = ("_owner", "requests", "_results")

    def __init__(self, owner: "InlineExecutor", requests: list[EvalRequest]) -> None:
        self._owner, self.requests, self._results = owner, requests, None

    def results(self) -> list[tuple[EvalResult, float]]:
        if self._results is None:
            self._owner._compute(self)
        return self._results  # type: ignore[return-value]

    def set(self, results: list[tuple[EvalResult, float]]) -> None:
        self._results, self.requests = results, []


class InlineExecutor:
    """Evaluates in this process when a virtual core takes the evaluation. A batching evaluator
    (``batch_size > 1``) then computes the needed group together with other pending groups, up to
    ``batch_size`` requests, so its numpy batches span many learners."""

    name = "inline"

    def __init__(self, make_evaluator: EvaluatorFactory) -> None:
        self.evaluator = make_evaluator()
        self.batch_size = int(getattr(self.evaluator, "batch_size", 1))
        self.workers = 1
        self.failures: list[dict[str, Any]] = []
        self._waiting: dict[int, _LazyGroup] = {}  # insertion-ordered: oldest first

    def submit(self, requests: list[EvalRequest]) -> list[Any]:
        handles: list[Any] = []
        step = self.batch_size if self.batch_size > 1 else 1
        for start in range(0, len(requests), step):
            group = _LazyGroup(self, requests[start : start + step])
            self._waiting[id(group)] = group
            handles.extend(_Lazy(group, i) for i in range(len(group.requests)))
        return handles

    def _compute(self, needed: _LazyGroup) -> None:
        groups = [self._waiting.pop(id(needed))]
        size = len(needed.requests)
        if self.batch_size > 1:
            taken = []
            for key, group in self._waiting.items():  # oldest first; stop at the first that overflows
                if size + len(group.requests) > self.batch_size:
                    break
                taken.append(key)
                size += len(group.requests)
            groups.extend(self._waiting.pop(key) for key in taken)
        results = evaluate_group(self.evaluator, [r for g in groups for r in g.requests])
        start = 0
        for group in groups:
            size = len(group.requests)
            group.set(results[start : start + size])
            start += size

    def close(self) -> None:
        self._waiting.clear()

    def __enter__(self) -> "InlineExecutor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# -- process pool --------------------------------------------------------------------------------
class _FromFuture:
    __slots__ = ("_future", "_index")

    def __init__(self, future: Future, index: int) -> None:
        self._future, self._index = future, index

    def result(self) -> tuple[EvalResult, float]:
        return self._future.result()[self._index]


class ProcessExecutor:
    """A pool of ``workers`` local processes (spawned, so nothing leaks from the parent's state) that
    retries evaluations whose worker raised, died or exceeded ``timeout_s`` (see :mod:`.pool`)."""

    name = "process"

    def __init__(
        self,
        make_evaluator: EvaluatorFactory,
        workers: int | None = None,
        batch_size: int | None = None,
        retries: int = DEFAULT_RETRIES,
        timeout_s: float | None = DEFAULT_TIMEOUT_S,
    ) -> None:
        from asyncevo.engine.pool import WorkerPool

        workers = workers or os.cpu_count() or 1
        if workers < 1:
            raise UserError(f"--workers {workers}: need at least one worker")
        self.workers = workers
        probe = make_evaluator()
        self.batch_size = int(batch_size or getattr(probe, "batch_size", 1))
        del probe
        self._pool = WorkerPool(make_evaluator, workers, retries=retries, timeout_s=timeout_s, max_batch=self.batch_size)

    @property
    def failures(self) -> list[dict[str, Any]]:
        return self._pool.failures

    def wait_ready(self, timeout_s: float = 120.0) -> bool:
        """Block until every worker is warm (for benchmarks: start-up is not part of throughput)."""
        return self._pool.wait_ready(timeout_s)

    def submit(self, requests: list[EvalRequest]) -> list[Any]:
        handles = []
        for start in range(0, len(requests), self.batch_size):
            chunk = requests[start : start + self.batch_size]
            future = self._pool.submit(chunk)
            handles.extend(_FromFuture(future, i) for i in range(len(chunk)))
        return handles

    def close(self) -> None:
        self._pool.close()

    def __enter__(self) -> "ProcessExecutor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def make_executor(
    kind: str,
    make_evaluator: EvaluatorFactory,
    workers: int | None = None,
    retries: int = DEFAULT_RETRIES,
    timeout_s: float | None = DEFAULT_TIMEOUT_S,
    ray_address: str | None = None,
):
    """The executor named ``kind`` (inline | process | ray)."""
    if kind == "inline":
        return InlineExecutor(make_evaluator)
    if kind == "process":
        return ProcessExecutor(make_evaluator, workers, retries=retries, timeout_s=timeout_s)
    if kind == "ray":
        from asyncevo.engine.ray_executor import RayExecutor

        return RayExecutor(make_evaluator, workers, retries=retries, timeout_s=timeout_s, address=ray_address)
    raise UserError(f"unknown executor {kind!r}; choose inline, process or ray")
