"""A pool of local worker processes that survives failing workers.

Each worker is a spawned process that builds its evaluator once and then evaluates the chunks of
requests it is sent over a pipe. A feeder thread in the parent keeps every worker busy, collects
results, and handles faults:

- an evaluation that raises: the chunk is retried (on any worker);
- a worker that dies (segfault, SIGKILL, out of memory): it is replaced and its chunk retried;
- a chunk that runs longer than ``timeout_s`` real seconds: its worker is killed and replaced, the
  chunk retried.

For a batching evaluator (``max_batch > 1``) an idle worker gets several pending chunks at once (up to
``max_batch`` requests, a fair share of what waits), so that e.g. the kinematic model's numpy batches
span many learners' generations; a chunk that failed once is retried on its own.
A chunk is tried at most ``1 + retries`` times; after that its handles raise
:class:`~asyncevo.executors.common.EvaluationFailed` with every reason. Every failure is kept in ``failures`` (the manifest records them). Results depend
only on the requests, so a retry gives the result the first attempt would have given.
"""

from __future__ import annotations

import os
import threading
import time
import traceback
from collections.abc import Callable
from concurrent.futures import Future
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from typing import Any

from asyncevo.evaluators.protocol import EvalRequest
from asyncevo.interrupts import child_setup, sigint_blocked, stop_helper_processes
from asyncevo.executors.common import DEFAULT_RETRIES, DEFAULT_TIMEOUT_S, Chunk, ChunkQueue, evaluate_group


def _worker_main(conn: Connection, make_evaluator: Callable[[], Any], parent_pid: int) -> None:
    child_setup(parent_pid)  # dies with the parent; a Ctrl-C is the parent's to handle
    try:
        evaluator = make_evaluator()
    except Exception as exc:  # reported: the parent cannot use this worker at all
        conn.send(("failed", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("ready", ""))
    while True:
        try:
            message = conn.recv()
        except EOFError:
            return
        if message is None:
            return
        chunk_id, requests = message
        try:
            results = evaluate_group(evaluator, requests)
        except Exception as exc:  # reported to the parent, which retries or fails the chunk
            conn.send((chunk_id, False, f"{type(exc).__name__}: {exc} [{traceback.format_exc(limit=3).splitlines()[-1]}]"))
        else:
            conn.send((chunk_id, True, results))


class _Worker:
    def __init__(self, ctx: Any, make_evaluator: Callable[[], Any], index: int) -> None:
        parent, child = ctx.Pipe(duplex=True)
        self.index = index
        self.conn = parent
        self.process = ctx.Process(target=_worker_main, args=(child, make_evaluator, os.getpid()), daemon=True, name=f"asyncevo-worker-{index}")
        with sigint_blocked():  # a Ctrl-C is the parent's, even while the worker starts
            self.process.start()
        child.close()
        self.chunks: list[Chunk] = []  # what it is evaluating now (several chunks when coalesced)
        self.started = 0.0
        self.ready = False  # the evaluator is built; the real-time limit counts from here
        self.dead = False  # given up on: never restarted

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join()  # SIGKILLed: it ends; waiting for it means none outlives the pool
        self.conn.close()


class WorkerPool:
    """``submit(requests) -> Future`` of ``[(EvalResult, cpu_s), ...]``; see the module docstring."""

    def __init__(
        self,
        make_evaluator: Callable[[], Any],
        workers: int,
        retries: int = DEFAULT_RETRIES,
        timeout_s: float | None = DEFAULT_TIMEOUT_S,
        max_batch: int = 1,
    ) -> None:
        if workers < 1:
            raise ValueError(f"a worker pool needs at least one worker, got {workers}")
        self._ctx = get_context("spawn")
        self._make = make_evaluator
        self.timeout_s = timeout_s
        self.max_batch = max(1, int(max_batch))
        self._queue = ChunkQueue(retries)
        self.failures = self._queue.failures
        self._lock = self._queue.lock
        self._closed = False
        self._startup_failures = 0
        self._wake_r, self._wake_w = self._ctx.Pipe(duplex=False)
        self._workers = [_Worker(self._ctx, make_evaluator, i) for i in range(workers)]
        self._thread = threading.Thread(target=self._loop, name="asyncevo-pool-feeder", daemon=True)
        self._thread.start()

    # -- API --------------------------------------------------------------------------------------
    def submit(self, requests: list[EvalRequest]) -> Future:
        with self._lock:
            if self._closed:
                raise RuntimeError("the worker pool is closed")
            future = self._queue.add(requests)
        self._wake_w.send(b"")
        return future

    def wait_ready(self, timeout_s: float = 120.0) -> bool:
        """Block until every worker has built its evaluator (True) or ``timeout_s`` passed (False)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if all(w.ready or w.dead for w in self._workers):
                return True
            time.sleep(0.02)
        return False

    def close(self) -> None:
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._wake_w.send(b"")
        self._thread.join(timeout=30)
        for w in self._workers:
            try:
                w.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            w.process.join(timeout=2)
            w.kill()
        self._queue.cancel_all()
        stop_helper_processes()

    # -- the feeder thread ------------------------------------------------------------------------
    def _loop(self) -> None:
        while True:
            for w in [w for w in self._workers if not w.ready and not w.dead]:
                if w.conn.poll():
                    self._hello(w)
                elif not w.process.is_alive():
                    self._broken(w, f"worker {w.index} died while starting (exit code {w.process.exitcode})")
            with self._lock:
                if self._closed:
                    return
                idle = [w for w in self._workers if w.ready and not w.chunks]
                for i, w in enumerate(idle):
                    if not self._queue.pending:
                        break
                    self._start(w, self._take(len(idle) - i))
            busy = [w for w in self._workers if w.chunks]
            starting = [w for w in self._workers if not w.ready and not w.dead]
            waitables: list[Any] = [self._wake_r] + [w.conn for w in busy + starting] + [w.process.sentinel for w in busy + starting]
            timeout = None
            if self.timeout_s is not None and busy:
                now = time.monotonic()
                timeout = max(0.0, min(w.started + self.timeout_s - now for w in busy))
            ready = wait(waitables, timeout=timeout)
            if self._wake_r in ready:
                while self._wake_r.poll():
                    self._wake_r.recv_bytes()
            for w in busy:
                if w.conn in ready:
                    self._receive(w)
                elif w.process.sentinel in ready:
                    self._fail(w, f"worker {w.index} died (exit code {w.process.exitcode})")
                elif self.timeout_s is not None and time.monotonic() - w.started >= self.timeout_s:
                    self._fail(w, f"evaluation exceeded the real-time limit of {self.timeout_s:g} s")

    def _hello(self, worker: _Worker) -> None:
        try:
            kind, detail = worker.conn.recv()
        except (EOFError, OSError):
            self._broken(worker, f"worker {worker.index} died while starting (exit code {worker.process.exitcode})")
            return
        if kind == "ready":
            worker.ready = True
            self._startup_failures = 0
        else:
            self._broken(worker, f"worker {worker.index} could not build its evaluator: {detail}")

    def _broken(self, worker: _Worker, reason: str) -> None:
        """A worker that never became ready: replace it, unless workers keep failing to start."""
        self._startup_failures += 1
        self.failures.append({"eval_ids": [], "attempt": self._startup_failures, "reason": reason})
        worker.kill()
        if self._startup_failures > 3 * len(self._workers):
            self._queue.fail_all(f"no worker could start: {reason}")
            worker.dead = True  # nothing more is sent to it
            return
        self._workers[worker.index] = _Worker(self._ctx, self._make, worker.index)

    def _take(self, idle_workers: int) -> list[Chunk]:
        """Pending chunks for one idle worker. A batching evaluator gets first-attempt chunks coalesced,
        up to ``max_batch`` requests and a fair share of what is pending; a retried chunk goes alone,
        so a failing request never costs its neighbours an attempt. Caller holds the lock."""
        pending = self._queue.pending
        first = pending.popleft()
        taken = [first]
        if self.max_batch == 1 or first.attempts:
            return taken
        waiting = len(first.requests) + sum(len(t.requests) for t in pending)
        share = max(len(first.requests), min(self.max_batch, -(-waiting // idle_workers)))
        size = len(first.requests)
        while pending and not pending[0].attempts and size + len(pending[0].requests) <= share:
            chunk = pending.popleft()
            taken.append(chunk)
            size += len(chunk.requests)
        return taken

    def _start(self, worker: _Worker, chunks: list[Chunk]) -> None:
        for chunk in chunks:
            chunk.attempts += 1
        worker.chunks = chunks
        worker.started = time.monotonic()
        requests = [r for chunk in chunks for r in chunk.requests]
        try:
            worker.conn.send((chunks[0].chunk_id, requests))
        except (BrokenPipeError, OSError):
            self._fail(worker, f"worker {worker.index} could not be reached")

    def _receive(self, worker: _Worker) -> None:
        try:
            chunk_id, ok, payload = worker.conn.recv()
        except (EOFError, OSError):
            self._fail(worker, f"worker {worker.index} died (exit code {worker.process.exitcode})")
            return
        chunks, worker.chunks = worker.chunks, []
        assert chunks and chunks[0].chunk_id == chunk_id
        if ok:
            start = 0
            for chunk in chunks:
                chunk.future.set_result(payload[start : start + len(chunk.requests)])
                start += len(chunk.requests)
        else:
            for chunk in reversed(chunks):
                self._queue.retry(chunk, payload)

    def _fail(self, worker: _Worker, reason: str) -> None:
        chunks, worker.chunks = worker.chunks, []
        worker.kill()
        self._workers[worker.index] = _Worker(self._ctx, self._make, worker.index)
        for chunk in reversed(chunks):
            self._queue.retry(chunk, reason)
