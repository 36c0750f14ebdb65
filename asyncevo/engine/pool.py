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
span many learners' generations; a chunk that failed once is retried on its own. A chunk is tried at most ``1 + retries`` times; after that its handles raise :class:`EvaluationFailed`
with every reason. Every failure is kept in ``failures`` (the manifest records them). Results depend
only on the requests, so a retry gives the result the first attempt would have given.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from typing import Any

from asyncevo.engine.limits import DEFAULT_RETRIES, DEFAULT_TIMEOUT_S
from asyncevo.evaluators.protocol import EvalRequest


class EvaluationFailed(RuntimeError):
    """A request failed every attempt; the message lists the eval ids and the reasons."""


@dataclass
class _Task:
    task_id: int
    requests: list[EvalRequest]
    future: Future
    attempts: int = 0
    reasons: list[str] = field(default_factory=list)


def note_failure(task: _Task, reason: str, failures: list[dict[str, Any]], retries: int) -> bool:
    """Record a failed attempt of ``task``; True if it may be retried, else its future gets
    :class:`EvaluationFailed` listing every reason."""
    ids = [r.eval_id for r in task.requests]
    task.reasons.append(reason)
    failures.append({"eval_ids": ids, "attempt": task.attempts, "reason": reason})
    if task.attempts > retries:
        task.future.set_exception(EvaluationFailed(f"evaluation(s) {ids} failed {task.attempts} time(s): {'; '.join(task.reasons)}"))
        return False
    return True


def _worker_main(conn: Connection, make_evaluator: Callable[[], Any]) -> None:
    from asyncevo.engine.executors import evaluate_group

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
        task_id, requests = message
        try:
            results = evaluate_group(evaluator, requests)
        except Exception as exc:  # reported to the parent, which retries or fails the task
            conn.send((task_id, False, f"{type(exc).__name__}: {exc} [{traceback.format_exc(limit=3).splitlines()[-1]}]"))
        else:
            conn.send((task_id, True, results))


class _Worker:
    def __init__(self, ctx: Any, make_evaluator: Callable[[], Any], index: int) -> None:
        parent, child = ctx.Pipe(duplex=True)
        self.index = index
        self.conn = parent
        self.process = ctx.Process(target=_worker_main, args=(child, make_evaluator), daemon=True, name=f"asyncevo-worker-{index}")
        self.process.start()
        child.close()
        self.tasks: list[_Task] = []  # what it is evaluating now (several tasks when coalesced)
        self.started = 0.0
        self.ready = False  # the evaluator is built; the real-time limit counts from here
        self.dead = False  # given up on: never restarted

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=5)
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
        self.retries = retries
        self.timeout_s = timeout_s
        self.max_batch = max(1, int(max_batch))
        self.failures: list[dict[str, Any]] = []
        self._lock = threading.RLock()
        self._pending: deque[_Task] = deque()
        self._next_id = 0
        self._closed = False
        self._startup_failures = 0
        self._wake_r, self._wake_w = self._ctx.Pipe(duplex=False)
        self._workers = [_Worker(self._ctx, make_evaluator, i) for i in range(workers)]
        self._thread = threading.Thread(target=self._loop, name="asyncevo-pool-feeder", daemon=True)
        self._thread.start()

    # -- API --------------------------------------------------------------------------------------
    def submit(self, requests: list[EvalRequest]) -> Future:
        future: Future = Future()
        with self._lock:
            if self._closed:
                raise RuntimeError("the worker pool is closed")
            self._pending.append(_Task(self._next_id, list(requests), future))
            self._next_id += 1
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
        with self._lock:
            for task in self._pending:
                task.future.cancel()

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
                idle = [w for w in self._workers if w.ready and not w.tasks]
                for i, w in enumerate(idle):
                    if not self._pending:
                        break
                    self._start(w, self._take(len(idle) - i))
            busy = [w for w in self._workers if w.tasks]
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
            with self._lock:
                pending, self._pending = list(self._pending), deque()
            for task in pending:
                task.future.set_exception(EvaluationFailed(f"no worker could start: {reason}"))
            worker.dead = True  # nothing more is sent to it
            return
        self._workers[worker.index] = _Worker(self._ctx, self._make, worker.index)

    def _take(self, idle_workers: int) -> list[_Task]:
        """Pending tasks for one idle worker. A batching evaluator gets first-attempt tasks coalesced,
        up to ``max_batch`` requests and a fair share of what is pending; a retried task goes alone,
        so a failing request never costs its neighbours an attempt. Caller holds the lock."""
        first = self._pending.popleft()
        taken = [first]
        if self.max_batch == 1 or first.attempts:
            return taken
        waiting = len(first.requests) + sum(len(t.requests) for t in self._pending)
        share = max(len(first.requests), min(self.max_batch, -(-waiting // idle_workers)))
        size = len(first.requests)
        while self._pending and not self._pending[0].attempts and size + len(self._pending[0].requests) <= share:
            task = self._pending.popleft()
            taken.append(task)
            size += len(task.requests)
        return taken

    def _start(self, worker: _Worker, tasks: list[_Task]) -> None:
        for task in tasks:
            task.attempts += 1
        worker.tasks = tasks
        worker.started = time.monotonic()
        requests = [r for task in tasks for r in task.requests]
        try:
            worker.conn.send((tasks[0].task_id, requests))
        except (BrokenPipeError, OSError):
            self._fail(worker, f"worker {worker.index} could not be reached")

    def _receive(self, worker: _Worker) -> None:
        try:
            task_id, ok, payload = worker.conn.recv()
        except (EOFError, OSError):
            self._fail(worker, f"worker {worker.index} died (exit code {worker.process.exitcode})")
            return
        tasks, worker.tasks = worker.tasks, []
        assert tasks and tasks[0].task_id == task_id
        if ok:
            start = 0
            for task in tasks:
                task.future.set_result(payload[start : start + len(task.requests)])
                start += len(task.requests)
        else:
            for task in reversed(tasks):
                self._retry(task, payload)

    def _fail(self, worker: _Worker, reason: str) -> None:
        tasks, worker.tasks = worker.tasks, []
        worker.kill()
        self._workers[worker.index] = _Worker(self._ctx, self._make, worker.index)
        for task in reversed(tasks):
            self._retry(task, reason)

    def _retry(self, task: _Task, reason: str) -> None:
        if note_failure(task, reason, self.failures, self.retries):
            with self._lock:
                self._pending.appendleft(task)
