"""The run driver: a SimPy simulation of M virtual cores evaluating P learning robots.

One SimPy process per learning robot drives its learner: it asks for a generation, submits the
requests to the real executor at once, queues the jobs on the virtual cluster and waits (in virtual
time, on the event :meth:`VirtualCluster.submit` returns) until the whole generation has completed; then it
tells the learner, whose closing tell returns the generation's scores. When the learner is done
the robot enters the parents' pool, and every N finished robots the evolution policy updates the pool
and starts the children's processes. Everything that happens is recorded in the run store.

The engine builds only its SimPy environment and virtual cluster; its parts (seed tree, executor,
cost model, ready queue, policy, learner factory, store) come in an :class:`EngineParts`, assembled
by :func:`asyncevo.runner.engine_parts`. It reports each robot's events to the policy, which is the
one writer of the robot's state (:mod:`asyncevo.evolution.robot`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import simpy

from asyncevo.config import RunConfig
from asyncevo.engine.cluster import Job, VirtualCluster, generations
from asyncevo.engine.gc_policy import run_collector
from asyncevo.engine.master import Master
from asyncevo.evolution import EvolutionPolicy, Learned, PoolUpdate, Robot
from asyncevo.interrupts import delivered, raise_if_swallowed
from asyncevo.learning.learners import LearnerFactory
from asyncevo.protocols import Candidate, CostModel, DispatchOrder, EvalRequest, Learner, RunningExecutor, Score
from asyncevo.record import rows
from asyncevo.record.store import RunStore
from asyncevo.seeding import SeedTree


def _missing(trajectory: Any) -> bool:
    return trajectory is None or (isinstance(trajectory, np.ndarray) and trajectory.dtype == object)


TrajectorySource = Callable[[Robot, EvalRequest], np.ndarray]


@dataclass(frozen=True)
class EngineParts:
    """What one run is assembled from (the runner builds them: :func:`asyncevo.runner.engine_parts`).

    ``tree``: the run's seed tree (the engine takes the ``learner`` and ``eval_seeds`` streams of each
    robot from it); ``executor``: where evaluations really run; ``cost``: virtual durations;
    ``queue``: the ready queue (a dispatch order); ``policy``: the evolutionary loop;
    ``make_learner``: a learner per robot; ``store``: the records (None: nothing recorded);
    ``trajectory_source``: the best controller's trajectory when its result came from records
    (None: evaluated again by ``executor``)."""

    tree: SeedTree
    executor: RunningExecutor
    cost: CostModel
    queue: DispatchOrder[Job]
    policy: EvolutionPolicy
    make_learner: LearnerFactory
    store: RunStore | None = None
    trajectory_source: TrajectorySource | None = None


@dataclass
class Progress:
    """What the driver reports to a progress display (virtual seconds, real seconds)."""

    robots_done: int = 0
    robots_target: int = 0
    evaluations: int = 0
    virtual_time: float = 0.0
    wall_s: float = 0.0
    busy_core_s: float = 0.0
    pool_mean_fitness: float | None = None  # the parents' pool now (None: empty)
    pool_best_fitness: float | None = None


@dataclass
class RunOutcome:
    status: str
    counts: dict[str, Any] = field(default_factory=dict)


class Engine:
    """One run of ``config`` assembled from ``parts``; ``progress`` is called with a :class:`Progress`
    at most every 0.5 s (real time) and at the end."""

    def __init__(self, config: RunConfig, parts: EngineParts, progress: Callable[[Progress], None] | None = None) -> None:
        self.config = config
        self._interruptions = delivered()  # one raised later, yet the run still asking: it was swallowed
        self.executor = parts.executor
        self.store = parts.store
        self.tree = parts.tree
        self.env = simpy.Environment()
        self.policy = parts.policy
        self.cost = parts.cost
        self.cluster = VirtualCluster(self.env, config.cluster.cores, parts.queue, self.cost, on_done=self._record_evaluation)
        self.make_learner = parts.make_learner
        self.master = Master(config.cluster.update_s)
        self.task = config.task.settings()
        self._progress_cb = progress
        self.trajectory_source = parts.trajectory_source or self._live_trajectory
        self._next_eval_id = 0
        self._stop = self.env.event()
        self.stop_reason = ""
        self._eval_limit = config.stop.evaluations
        self.robots: dict[int, Robot] = {}
        self._t0 = time.monotonic()
        self._last_progress: float | None = None  # monotonic time of the last report (None: none yet)

    # -- life of a robot --------------------------------------------------------------------------
    def _start_robot(self, robot: Robot) -> None:
        self.robots[robot.robot_id] = robot
        self.env.process(self._learn(robot))

    def _learn(self, robot: Robot):
        self.policy.started(robot, self.env.now)
        start = self.policy.start_point(robot) if self.config.use_archive else None
        learner = self.make_learner(robot, start, self.tree.child("learner", robot.robot_id))
        seed_stream = self.tree.rng("eval_seeds", robot.robot_id)
        requests: dict[int, EvalRequest] = {}

        def ask() -> list[Job] | None:
            raise_if_swallowed(self._interruptions)
            if learner.done:
                return None
            candidates = learner.ask()
            if not candidates:
                raise RuntimeError(f"learner of robot {robot.robot_id} asked for nothing while not done")
            seeds = seed_stream.integers(0, 2**31 - 1, len(candidates)).tolist()
            return self._submit(robot, candidates, seeds, requests)

        def tell(jobs: list[Job]) -> None:
            scores: Sequence[Score] = ()
            for job in jobs:
                assert job.result is not None  # set when a core took the job
                scores = learner.tell(job.candidate.id, job.result)
            self._record_scores(robot, scores, jobs)

        yield from generations(self.cluster, ask, tell)
        self._finish_robot(robot, learner, requests)

    def _submit(self, robot: Robot, candidates: Sequence[Candidate], seeds: list[int], requests: dict[int, EvalRequest]) -> list[Job]:
        """Requests go to the executor now (real compute starts); jobs wait in virtual time.
        ``seeds``: the evaluations' own seeds, drawn from the robot's stream in ask order;
        ``requests`` (candidate id -> request) gets the new ones."""
        plan, task, first = robot.plan, self.task, self._next_eval_id
        new = []
        for i, (cand, seed) in enumerate(zip(candidates, seeds), first):
            requests[cand.id] = request = EvalRequest(plan, cand.params, seed, task, i)
            new.append(request)
        handles = self.executor.submit(new)
        self._next_eval_id += len(new)
        expected = self.cost.expected
        return self.cluster.jobs(robot.robot_id, plan, candidates, handles, seeds, first,
                                 [expected(i, plan, task) for i in range(first, first + len(new))])

    def _finish_robot(self, robot: Robot, learner: Learner, requests: dict[int, EvalRequest]) -> None:
        trajectory = learner.best_trajectory
        if _missing(trajectory) and learner.best_id is not None:
            # the best result was replayed from records, which keep no per-evaluation trajectory
            trajectory = self.trajectory_source(robot, requests[learner.best_id])
        reason = learner.stop_reason
        learned = Learned(
            n_evals=learner.n_evals,
            fitness=float(learner.best_fitness),
            best_params=None if learner.best_params is None else np.asarray(learner.best_params),
            best_descriptor=learner.best_descriptor,
            best_trajectory=trajectory,
            stop_reason="" if reason is None else str(reason),
        )
        update = self.policy.finished(robot, learned, self.env.now)
        if self.store is not None:
            self.store.add("robots", rows.robot_row(robot))
            if not _missing(robot.best_trajectory):
                self.store.add_many("trajectories", rows.trajectory_rows(robot))
        stop = self.config.stop
        if stop.robots and self.policy.entered >= stop.robots:
            self._request_stop("robots")
        if update is not None:
            self._apply_update(update)
        self._report()

    def _live_trajectory(self, robot: Robot, request: EvalRequest) -> np.ndarray:
        """Re-evaluate one request for its trajectory (results depend only on the request)."""
        result, _ = self.executor.submit([request])[0].result()
        return result.trajectory

    def _apply_update(self, update: PoolUpdate) -> None:
        if self.store is not None:
            self.store.add_many("pool", rows.pool_rows(update))
            for rid in update.removed:
                self.store.add("removals", {"robot_id": rid, "removed_at": update.time})
        start = self.master.children_start(self.env.now)
        for child in update.children:
            if self._stop.triggered or start > self.env.now:  # recorded now; learning starts after the master (never, if the run ended)
                self.robots[child.robot_id] = child
            else:
                self._start_robot(child)
        if start > self.env.now and not self._stop.triggered and update.children:
            self.env.process(self._after_master(update.children, start - self.env.now))

    def _after_master(self, children: Sequence[Robot], delay_s: float):
        """Start ``children`` once the master has finished their update (``delay_s`` virtual seconds)."""
        yield self.env.timeout(delay_s)
        for child in children:
            if not self._stop.triggered:
                self._start_robot(child)

    # -- records ----------------------------------------------------------------------------------
    def _record_evaluation(self, job: Job) -> None:
        if self.store is not None:
            self.store.add_evaluation(rows.evaluation_row(job))
        limit = self._eval_limit
        if limit and self.cluster.completed >= limit:
            self._request_stop("evaluations")
        if self._progress_cb is not None:
            self._report()

    def _record_scores(self, robot: Robot, told: Sequence[Score], jobs: list[Job]) -> None:
        """The scores the generation's closing tell returned, one row per evaluation."""
        scores = {s.id: s for s in told}
        try:
            picked = [(job.eval_id, scores[job.candidate.id]) for job in jobs]
        except KeyError:
            missing = [job.candidate.id for job in jobs if job.candidate.id not in scores]
            raise RuntimeError(f"the learner of robot {robot.robot_id} closed a generation without scoring candidates {missing}") from None
        if self.store is None:
            return
        self.store.add_many("scores", [(eval_id, float(score.novelty), float(score.objective)) for eval_id, score in picked])

    def _request_stop(self, reason: str) -> None:
        if not self._stop.triggered:
            self.stop_reason = reason
            self.cluster.stopped = True
            self._stop.succeed()

    # -- progress ---------------------------------------------------------------------------------
    def progress(self) -> Progress:
        fitness = [r.fitness for r in self.policy.parents]
        return Progress(
            pool_mean_fitness=sum(fitness) / len(fitness) if fitness else None,
            pool_best_fitness=max(fitness) if fitness else None,
            robots_done=self.policy.entered,
            robots_target=self.config.stop.robots,
            evaluations=self.cluster.completed,
            virtual_time=float(self.env.now),
            wall_s=time.monotonic() - self._t0,
            busy_core_s=self.cluster.busy_time,
        )

    def _report(self) -> None:
        if self._progress_cb is None:
            return
        now = time.monotonic()
        if self._last_progress is None or now - self._last_progress >= 0.5:
            self._last_progress = now
            self._progress_cb(self.progress())

    # -- the run ----------------------------------------------------------------------------------
    def run(self) -> RunOutcome:
        """Simulate until a stop rule fires (or nothing is left to do); returns the counts."""
        # fewer garbage collections from the first robot on (the initial population's decoding too)
        with run_collector():  # records unchanged
            for robot in self.policy.initial_population(0.0):
                self._start_robot(robot)
            until: simpy.Event = self._stop
            if self.config.stop.virtual_time:
                until = self.env.any_of([self._stop, self.env.timeout(self.config.stop.virtual_time)])
            try:
                self.env.run(until=until)
            except RuntimeError as exc:  # simpy: "No scheduled events left but "until" event was not triggered"
                if "No scheduled events" not in str(exc):
                    raise
                self.stop_reason = self.stop_reason or "exhausted"
        if not self.stop_reason:
            self.stop_reason = "virtual_time"
        if self.store is not None:
            for robot in self.robots.values():
                if not robot.finished:
                    self.store.add("robots", rows.robot_row(robot))
            # evaluations holding a core when the run stopped (their planned end lies after it)
            self.store.add_many("unfinished", [rows.evaluation_row(job) for job in self.cluster.running_jobs()])
        if self._progress_cb is not None:
            self._progress_cb(self.progress())
        return RunOutcome(status="complete", counts=self.counts())

    def counts(self) -> dict[str, Any]:
        makespan = float(self.env.now)
        cores = self.config.cluster.cores
        busy = self.cluster.busy_time + sum(makespan - job.t_start for job in self.cluster.running_jobs())
        return {
            "robots_born": len(self.robots),
            "robots_finished": self.policy.entered,
            "pool_updates": self.policy.updates,
            "evaluations": self.cluster.completed,
            "virtual_makespan_s": makespan,
            "mean_core_utilisation": (busy / (cores * makespan)) if makespan > 0 else math.nan,
            "stop_reason": self.stop_reason,
        }
