"""The Ray executor: evaluation requests go to Ray actors that each keep a warm evaluator.

Optional (``pip install 'asyncevo[ray]'``). Without an address it starts a local Ray on this
machine's cores; with ``--ray-address auto`` it joins the cluster this machine belongs to (started with
``ray start --head`` on the head node and ``ray start --address HEAD:6379`` on the others), or give
``HOST:PORT`` of the head node. Every node needs the same asyncevo installed.

Faults are handled as in the process pool (:mod:`asyncevo.executors.worker_pool`): a chunk whose actor raised,
died (node lost, process killed) or ran longer than ``timeout_s`` is retried on a fresh actor, at most
``retries`` times; its handles then raise :class:`~asyncevo.executors.common.EvaluationFailed`. Results depend only on the
requests, so where they were computed never changes them.
"""

from __future__ import annotations

import os
import pickle
import threading
import time
from collections import deque
from typing import Any

from asyncevo.errors import UserError
from asyncevo.evaluators.protocol import EvalRequest
from asyncevo.executors.common import (
    DEFAULT_RETRIES,
    DEFAULT_TIMEOUT_S,
    Chunk,
    ChunkQueue,
    ClosingContext,
    ExecutorOptions,
    batch_size_of,
    evaluate_group,
    submit_in_chunks,
)
from asyncevo.protocols import EvaluatorFactory, Handle


def import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise UserError("the ray executor needs Ray: pip install 'asyncevo[ray]' (or use --executor process)") from None
    return ray


def init_ray(address: str | None, cpus: int | None) -> Any:
    """Connect to (``address``) or start (None) Ray, once per process."""
    ray = import_ray()
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
        if address:
            kwargs["address"] = address
        else:
            # every CPU of the machine (or more, if more workers are asked for): a later executor in the
            # same process must not find fewer CPUs than workers and wait for an actor that never starts
            kwargs["num_cpus"] = max(cpus or 1, os.cpu_count() or 1)
        try:
            ray.init(**kwargs)
        except (ConnectionError, ValueError, RuntimeError) as exc:
            raise UserError(f"cannot start or reach Ray{' at ' + address if address else ''}: {str(exc).splitlines()[0]}") from None
    return ray


class _Evaluating:
    """The actor's body: one warm evaluator. ``plugins``: the driver's plug-ins
    (:func:`asyncevo.plugins.plugins_for_workers`), loaded before the pickled ``factory`` is read (it
    may name a plug-in's classes, e.g. its settings)."""

    def __init__(self, plugins: str, factory: bytes) -> None:
        from asyncevo.plugins import load_worker_plugins

        load_worker_plugins(plugins)
        self.evaluator = pickle.loads(factory)()

    def evaluate(self, requests: list[EvalRequest]) -> list[Any]:
        return evaluate_group(self.evaluator, requests)

    def pid(self) -> int:
        return os.getpid()


class RayExecutor(ClosingContext):
    """``workers`` Ray actors (default: the cluster's CPUs) fed by a thread, with retries."""

    name = "ray"

    @classmethod
    def from_options(cls, make_evaluator: EvaluatorFactory, options: ExecutorOptions) -> "RayExecutor":
        return cls(make_evaluator, options.workers, retries=options.retries, timeout_s=options.timeout_s, address=options.address)

    def __init__(
        self,
        make_evaluator: EvaluatorFactory,
        workers: int | None = None,
        retries: int = DEFAULT_RETRIES,
        timeout_s: float | None = DEFAULT_TIMEOUT_S,
        address: str | None = None,
        batch_size: int | None = None,
    ) -> None:
        self.ray = init_ray(address, workers)
        self.batch_size = int(batch_size or batch_size_of(make_evaluator))
        cluster_cpus = int(self.ray.cluster_resources().get("CPU", 1))
        self.workers = workers or max(1, cluster_cpus)
        if self.workers > cluster_cpus:
            raise UserError(f"--workers {self.workers}: the Ray cluster has {cluster_cpus} CPU(s) and each evaluation actor "
                            f"takes one, so {self.workers} actors would never all start; give at most --workers {cluster_cpus}")
        self.timeout_s = timeout_s
        self._queue = ChunkQueue(retries)
        self.failures = self._queue.failures
        from asyncevo.plugins import plugins_for_workers

        self._plugins = plugins_for_workers()  # Ray's workers do not inherit $ASYNCEVO_PLUGINS
        self._factory = self.ray.cloudpickle.dumps(make_evaluator)
        self._actor_cls = self.ray.remote(num_cpus=1, max_restarts=0)(_Evaluating)
        self._actors = [self._new_actor() for _ in range(self.workers)]
        try:
            self.ray.get([a.pid.remote() for a in self._actors])  # built and warm: the time limit starts now
        except self.ray.exceptions.RayActorError as exc:  # e.g. a plug-in the workers cannot find
            for actor in self._actors:
                self.ray.kill(actor)
            lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
            raise UserError(f"a Ray evaluation actor could not start: {lines[-1] if lines else type(exc).__name__}") from None
        self._busy: dict[Any, tuple[int, Chunk, float]] = {}  # object ref -> (actor index, chunk, start)
        self._starting: dict[Any, int] = {}  # readiness ref of a replacement actor -> its index
        self._idle = deque(range(self.workers))
        self._lock = self._queue.lock
        self._wake = threading.Event()
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name="asyncevo-ray-feeder", daemon=True)
        self._thread.start()

    def _new_actor(self) -> Any:
        return self._actor_cls.remote(self._plugins, self._factory)

    def submit(self, requests: list[EvalRequest]) -> list[Handle]:
        handles = submit_in_chunks(self._queue.add, requests, self.batch_size)
        self._wake.set()
        return list(handles)

    def _loop(self) -> None:
        ray = self.ray
        while not self._closed:
            with self._lock:
                while self._idle and self._queue.pending:
                    index = self._idle.popleft()
                    chunk = self._queue.pending.popleft()
                    chunk.attempts += 1
                    ref = self._actors[index].evaluate.remote(chunk.requests)
                    self._busy[ref] = (index, chunk, time.monotonic())
            if not self._busy and not self._starting:
                self._wake.wait(timeout=0.5)
                self._wake.clear()
                continue
            ready, _ = ray.wait(list(self._busy) + list(self._starting), num_returns=1, timeout=0.2)
            for ref in ready:
                if ref in self._starting:
                    index = self._starting.pop(ref)
                    try:
                        ray.get(ref)
                        with self._lock:
                            self._idle.append(index)
                    except ray.exceptions.RayError:
                        self._replace(index)
                    continue
                index, chunk, _ = self._busy.pop(ref)
                try:
                    chunk.future.set_result(ray.get(ref))
                    with self._lock:
                        self._idle.append(index)
                except ray.exceptions.RayActorError as exc:
                    self._replace(index)
                    self._queue.retry(chunk, f"ray actor died ({type(exc).__name__})")
                except ray.exceptions.RayTaskError as exc:
                    with self._lock:
                        self._idle.append(index)
                    cause = exc.cause if getattr(exc, "cause", None) is not None else exc
                    self._queue.retry(chunk, f"{type(cause).__name__}: {str(cause).splitlines()[0] if str(cause) else ''}")
            if self.timeout_s is not None:
                now = time.monotonic()
                for ref, (index, chunk, started) in list(self._busy.items()):
                    if now - started >= self.timeout_s:
                        self._busy.pop(ref)
                        ray.kill(self._actors[index])
                        self._replace(index)
                        self._queue.retry(chunk, f"evaluation exceeded the real-time limit of {self.timeout_s:g} s")

    def _replace(self, index: int) -> None:
        """A fresh actor in place of a dead or killed one; it takes work once it is built."""
        self._actors[index] = self._new_actor()
        self._starting[self._actors[index].pid.remote()] = index

    def actor_pids(self) -> list[int]:
        """Process ids of the actors (for fault-injection tests)."""
        return self.ray.get([a.pid.remote() for a in self._actors])

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._wake.set()
        self._thread.join(timeout=10)
        for actor in self._actors:
            try:
                self.ray.kill(actor)
            except Exception:  # an actor already gone is fine at shutdown  # noqa: BLE001
                pass
