"""The process executor: a pool of local worker processes (default: one per core), each building its
evaluator once and keeping it warm, retrying evaluations whose worker failed (:mod:`.worker_pool`).

Evaluators that batch (``batch_size > 1``, e.g. the kinematic one) get requests in chunks of that
size; others one request per chunk.
"""

from __future__ import annotations

import os
from typing import Any

from asyncevo.errors import UserError
from asyncevo.evaluators.protocol import EvalRequest
from asyncevo.executors.common import (
    DEFAULT_RETRIES,
    DEFAULT_TIMEOUT_S,
    ClosingContext,
    ExecutorOptions,
    batch_size_of,
    submit_in_chunks,
)
from asyncevo.executors.worker_pool import WorkerPool
from asyncevo.protocols import EvaluatorFactory, Handle


class ProcessExecutor(ClosingContext):
    """A pool of ``workers`` local processes (spawned, so nothing leaks from the parent's state) that
    retries evaluations whose worker raised, died or exceeded ``timeout_s``."""

    name = "process"

    @classmethod
    def from_options(cls, make_evaluator: EvaluatorFactory, options: ExecutorOptions) -> "ProcessExecutor":
        return cls(make_evaluator, options.workers, retries=options.retries, timeout_s=options.timeout_s)

    def __init__(
        self,
        make_evaluator: EvaluatorFactory,
        workers: int | None = None,
        batch_size: int | None = None,
        retries: int = DEFAULT_RETRIES,
        timeout_s: float | None = DEFAULT_TIMEOUT_S,
    ) -> None:
        workers = workers or os.cpu_count() or 1
        if workers < 1:
            raise UserError(f"--workers {workers}: need at least one worker")
        self.workers = workers
        self.batch_size = int(batch_size or batch_size_of(make_evaluator))
        self._pool = WorkerPool(make_evaluator, workers, retries=retries, timeout_s=timeout_s, max_batch=self.batch_size)

    @property
    def failures(self) -> list[dict[str, Any]]:
        return self._pool.failures

    def wait_ready(self, timeout_s: float = 120.0) -> bool:
        """Block until every worker is warm (for benchmarks: start-up is not part of throughput)."""
        return self._pool.wait_ready(timeout_s)

    def submit(self, requests: list[EvalRequest]) -> list[Handle]:
        return list(submit_in_chunks(self._pool.submit, requests, self.batch_size))

    def close(self) -> None:
        self._pool.close()
