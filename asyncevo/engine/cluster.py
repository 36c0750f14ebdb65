"""M virtual cores taking evaluations from the ready queue (SimPy is used only here, in the driver and
in the re-timer, :mod:`asyncevo.engine.retime`).

A job holds an evaluation's request, its pending real result and its virtual times. When a core takes
a job, the cluster waits in real time for the job's result, asks the cost model for the virtual
duration and schedules the completion; on completion the core takes the next job at once. Cores are
numbered 0..M-1 and a free core with the lowest number is taken first (a deterministic rule).
"""

from __future__ import annotations

import heapq
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import simpy

from asyncevo.protocols import CostModel, DispatchOrder
from asyncevo.evaluators.protocol import EvalResult

MIN_DURATION = 1e-9  # seconds: an evaluation always takes some virtual time (t_start < t_end)


@dataclass(eq=False, slots=True)
class Job:
    """One evaluation moving through the virtual cluster."""

    eval_id: int
    robot_id: int
    candidate: Any  # the learner's candidate (id, params, generation, restart)
    pending: Any  # the executor's handle: ``.result() -> (EvalResult, cpu_seconds)``
    t_ready: float
    on_done: Callable[["Job"], None]
    seed: int = 0
    core: int = -1
    t_start: float = -1.0
    t_end: float = -1.0
    result: EvalResult | None = None
    cpu_s: float = 0.0
    request: Any = None


class VirtualCluster:
    """``cores`` virtual cores fed by a ready queue (a :class:`DispatchOrder`)."""

    def __init__(self, env: simpy.Environment, cores: int, queue: DispatchOrder, cost: CostModel) -> None:
        if cores < 1:
            raise ValueError(f"a cluster needs at least one core, got {cores}")
        self.env = env
        self.cores = cores
        self.queue = queue
        self.cost = cost
        self._idle = list(range(cores))  # a heap: lowest-numbered free core first
        self.busy_time = 0.0  # virtual core-seconds spent evaluating
        self.completed = 0
        self.stopped = False  # set when a stop rule fired: nothing starts or completes any more
        self._running: dict[int, Job] = {}

    def running_jobs(self) -> list[Job]:
        """Jobs holding a core now, by eval id."""
        return [self._running[k] for k in sorted(self._running)]

    @property
    def idle_cores(self) -> int:
        return len(self._idle)

    def submit(self, jobs: list[Job]) -> None:
        """Queue jobs that became ready now, then give free cores work."""
        self.queue.push_many(jobs)
        self._dispatch()

    def _dispatch(self) -> None:
        while self._idle and len(self.queue) and not self.stopped:
            job = self.queue.pop()
            core = heapq.heappop(self._idle)
            self._start(job, core)

    def _start(self, job: Job, core: int) -> None:
        job.core = core
        job.t_start = self.env.now
        job.result, job.cpu_s = job.pending.result()  # real wait: the only place real compute is awaited
        body = job.request.body if job.request is not None else None
        duration = max(self.cost.duration(job.eval_id, body, job.result, job.cpu_s), MIN_DURATION)
        job.t_end = self.env.now + duration  # planned; the completion event fires then
        self._running[job.eval_id] = job
        event = self.env.timeout(duration, value=job)
        event.callbacks.append(self._finish)

    def _finish(self, event: simpy.Event) -> None:
        job: Job = event.value
        if self.stopped:
            return  # completions after a stop rule fired do not count
        del self._running[job.eval_id]
        self.busy_time += job.t_end - job.t_start
        self.completed += 1
        heapq.heappush(self._idle, job.core)
        job.on_done(job)
        self._dispatch()
