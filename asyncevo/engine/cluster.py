"""M virtual cores taking evaluations from the ready queue (SimPy is used only here, in the driver and
in the re-timer, :mod:`asyncevo.engine.retime`).

A job holds an evaluation's candidate, body, pending real result, expected and actual virtual times.
When a core takes a job, the cluster waits in real time for the job's result, asks the cost model for
the virtual duration and schedules the completion; on completion the cluster calls its ``on_done``
(the engine records the evaluation), counts the job off its generation and the core takes the next
job at once. Cores are numbered 0..M-1 and a free core with the lowest number is taken first (a
deterministic rule).

:meth:`VirtualCluster.submit` returns an event that fires once every submitted job has completed;
:func:`generations` is the one SimPy process of a learner that waits on it, generation after
generation: the engine (asking a real learner) and the re-timer (replaying recorded generations) both
run it. The event is scheduled as SimPy's ``all_of`` over one ``done`` event per job would be (the
engine before issue 23), so that events at the same virtual time keep their order and runs their
records: the last job's completion schedules a stand-in for its ``done`` event, whose processing
schedules the generation's event (``all_of``'s own). The other jobs' ``done`` events had no effect but
their cost (one SimPy event per evaluation, about 3 us), so they are gone.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from typing import Any

import simpy

from asyncevo.body.plan import BodyPlan
from asyncevo.protocols import Candidate, DispatchOrder, Durations, EvalResult, Handle

MIN_DURATION = 1e-9  # seconds: an evaluation always takes some virtual time (t_start < t_end)


@dataclass(eq=False, slots=True)
class Job:
    """One evaluation moving through the virtual cluster; while it waits, a dispatch order sees it as
    a :class:`~asyncevo.protocols.QueuedJob` (``eval_id``, ``robot_id``, ``t_ready``, ``expected_s``).
    Made by :meth:`VirtualCluster.job`."""

    eval_id: int
    robot_id: int
    candidate: Candidate  # the learner's candidate (id, params, generation, restart)
    pending: Handle  # the executor's handle: ``.result() -> (EvalResult, cpu_seconds)``
    t_ready: float  # virtual s: when it became ready
    expected_s: float  # virtual s it is expected to take (the cost model's ``expected``)
    body: BodyPlan | None  # what the cost model prices (None when durations are recorded: re-timing)
    seed: int = 0
    generation: "_Generation | None" = None  # the submitted generation it belongs to
    core: int = -1
    t_start: float = -1.0
    t_end: float = -1.0
    result: EvalResult | None = None
    cpu_s: float = 0.0


class VirtualCluster:
    """``cores`` virtual cores fed by a ready queue (a :class:`DispatchOrder`); ``cost`` gives each
    evaluation's virtual duration; ``on_done(job)`` is called as each job completes."""

    def __init__(self, env: simpy.Environment, cores: int, queue: DispatchOrder[Job], cost: Durations,
                 on_done: Callable[[Job], None] | None = None) -> None:
        if cores < 1:
            raise ValueError(f"a cluster needs at least one core, got {cores}")
        self.env = env
        self.cores = cores
        self.queue = queue
        self.cost = cost
        self.on_done = on_done
        self._idle = list(range(cores))  # a heap: lowest-numbered free core first
        self.busy_time = 0.0  # virtual core-seconds spent evaluating
        self.completed = 0
        self.stopped = False  # set when a stop rule fired: nothing starts or completes any more
        self._on_core: list[Job | None] = [None] * cores  # the job holding each core
        self._timeout = env.timeout  # looked up once: SimPy makes a new bound factory per attribute read
        self._finish_cb = self._finish  # one bound method, not one per started job
        self._duration = cost.duration

    def running_jobs(self) -> list[Job]:
        """Jobs holding a core now, by eval id."""
        return sorted((job for job in self._on_core if job is not None), key=_eval_id)

    @property
    def idle_cores(self) -> int:
        return len(self._idle)

    def job(self, eval_id: int, robot_id: int, candidate: Candidate, pending: Handle, expected_s: float,
            body: BodyPlan | None = None, seed: int = 0) -> Job:
        """A job that becomes ready now, with its own ``done`` event."""
        return Job(eval_id, robot_id, candidate, pending, self.env.now, expected_s, body, seed)

    def jobs(self, robot_id: int, body: BodyPlan | None, candidates: Sequence[Candidate], pending: Sequence[Handle],
             seeds: Sequence[int], first_eval_id: int, expected_s: Sequence[float]) -> list[Job]:
        """The jobs of one generation of ``robot_id`` becoming ready now, one per candidate (eval ids from
        ``first_eval_id`` on, in order), as :meth:`job` makes each."""
        now = self.env.now
        return [Job(first_eval_id + i, robot_id, cand, handle, now, expected, body, seed)
                for i, (cand, handle, seed, expected) in enumerate(zip(candidates, pending, seeds, expected_s))]

    def submit(self, jobs: list[Job]) -> simpy.Event:
        """Queue jobs that became ready now, give free cores work; the returned event fires when every
        one of them has completed (at once, as ``all_of([])`` does, when there is none)."""
        generation = _Generation(len(jobs), self.env.event())
        for job in jobs:
            job.generation = generation
        self.queue.push_many(jobs)
        self._dispatch()
        if not jobs:
            generation.event.succeed()
        return generation.event

    def _dispatch(self) -> None:
        idle, queue = self._idle, self.queue
        while idle and len(queue) and not self.stopped:
            self._start(queue.pop(), heapq.heappop(idle))

    def _start(self, job: Job, core: int) -> None:
        now = self.env.now
        job.core = core
        job.t_start = now
        job.result, job.cpu_s = result, cpu_s = job.pending.result()  # real wait: the only place real compute is awaited
        duration = self._duration(job.eval_id, job.body, result, cpu_s)
        if duration < MIN_DURATION:
            duration = MIN_DURATION
        job.t_end = now + duration  # planned; the completion event fires then
        self._on_core[core] = job
        self._timeout(duration, job).callbacks.append(self._finish_cb)

    def _finish(self, event: simpy.Event) -> None:
        job: Job = event.value
        if self.stopped:
            return  # completions after a stop rule fired do not count
        core = job.core
        self._on_core[core] = None
        self.busy_time += job.t_end - job.t_start
        self.completed += 1
        if self.on_done is not None:
            self.on_done(job)
        generation = job.generation
        generation.left -= 1
        if generation.left == 0:  # the last job's ``done`` event, processed in its turn, fires all_of's
            stand_in = self.env.event()
            stand_in.callbacks.append(generation.fire)
            stand_in.succeed(job)
        # Jobs wait only while every core is busy (each submit and completion gives free cores work), so
        # this core is the only free one: the next job takes it without a trip through the idle heap.
        if len(self.queue) and not self.stopped:
            self._start(self.queue.pop(), core)
        else:
            heapq.heappush(self._idle, core)


def _eval_id(job: Job) -> int:
    return job.eval_id


class _Generation:
    """The jobs of one submitted generation still running or waiting (``left``) and the event fired
    when none is left."""

    __slots__ = ("left", "event")

    def __init__(self, left: int, event: simpy.Event) -> None:
        self.left, self.event = left, event

    def fire(self, _stand_in: simpy.Event) -> None:
        self.event.succeed()


def generations(cluster: VirtualCluster, ask: Callable[[], "list[Job] | None"],
                tell: Callable[[list[Job]], None]) -> Generator[simpy.Event, Any, None]:
    """One learner's generations on ``cluster`` (a SimPy process body): while ``ask()`` gives the jobs
    of a new generation (None: the learner is done), queue them, wait until every one of them has
    completed (SimPy's ``all_of``) and hand them to ``tell``."""
    while (jobs := ask()) is not None:
        yield cluster.submit(jobs)
        tell(jobs)
