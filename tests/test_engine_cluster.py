"""The virtual cluster: typed jobs, a generation waited for as SimPy's all_of over one done event per
job would wait (same order of same-time events), completions reported in order, the lowest free core
first."""

import numpy as np
import simpy

from asyncevo.engine.cluster import VirtualCluster
from asyncevo.engine.queue import ReadyQueue
from asyncevo.protocols import EvalResult, QueuedJob

RESULT = EvalResult(0.5, np.zeros((8, 8), dtype=bool), np.zeros((180, 2)), True, 60.0, 600)


class Ready:
    def result(self):
        return RESULT, 0.0


class ByEvalId:
    """Durations: 1 + eval id seconds."""

    def duration(self, eval_id, body, result, cpu_s):
        return 1.0 + eval_id


class Cand:
    def __init__(self, i):
        self.id, self.params, self.generation, self.restart = i, np.zeros(2), 0, 0


def test_a_generation_waits_on_all_of_its_jobs_and_completions_are_reported_in_time_order():
    env = simpy.Environment()
    done = []
    cluster = VirtualCluster(env, 2, ReadyQueue("fifo", np.random.default_rng(0)), ByEvalId(), on_done=lambda job: done.append((env.now, job.eval_id)))
    woke = []

    def learner():
        jobs = [cluster.job(i, 7, Cand(i), Ready(), expected_s=1.0 + i) for i in range(3)]
        assert all(isinstance(job, QueuedJob) and job.t_ready == 0.0 for job in jobs)
        yield cluster.submit(jobs)
        woke.append(env.now)
        assert all(job.t_end <= env.now and job.result is RESULT for job in jobs)

    env.process(learner())
    env.run()
    ends = sorted(t for t, _ in done)
    assert [t for t, _ in done] == ends and woke == [ends[-1]]  # woken at the last completion, not before
    assert cluster.completed == 3 and cluster.idle_cores == 2


def test_a_stopped_cluster_completes_nothing_more():
    env = simpy.Environment()
    cluster = VirtualCluster(env, 1, ReadyQueue("fifo", np.random.default_rng(0)), ByEvalId())
    jobs = [cluster.job(i, 0, Cand(i), Ready(), expected_s=0.0) for i in range(2)]
    waiting = cluster.submit(jobs)
    cluster.stopped = True
    env.run()
    assert not waiting.triggered and cluster.completed == 0 and [j.core for j in cluster.running_jobs()] == [0]


def test_a_learner_process_asks_each_generation_after_the_previous_one_completed():
    from asyncevo.engine.cluster import generations

    env = simpy.Environment()
    cluster = VirtualCluster(env, 1, ReadyQueue("fifo", np.random.default_rng(0)), ByEvalId())
    asked, told = [], []
    sizes = iter([3, 2])

    def ask():
        size = next(sizes, None)
        if size is None:
            return None
        asked.append(env.now)
        first = 10 * len(asked)
        return [cluster.job(first + i, 0, Cand(first + i), Ready(), expected_s=0.0) for i in range(size)]

    def tell(jobs):
        assert all(0.0 <= job.t_end <= env.now for job in jobs)
        told.append((env.now, [job.eval_id for job in jobs]))

    env.process(generations(cluster, ask, tell))
    env.run()
    # one core: generation 1 takes 11 + 12 + 13 s, generation 2 (asked only then) 21 + 22 s
    assert asked == [0.0, 36.0] and told == [(36.0, [10, 11, 12]), (79.0, [20, 21])]


class _AllOfCluster(VirtualCluster):
    """The cluster as it was: one SimPy ``done`` event per job, a generation waited for with all_of."""

    def submit(self, jobs):
        self.done = getattr(self, "done", {})
        for job in jobs:
            self.done[job.eval_id] = self.env.event()
        self.queue.push_many(jobs)
        self._dispatch()
        return self.env.all_of([self.done[job.eval_id] for job in jobs])

    def _finish(self, event):
        job = event.value
        if self.stopped:
            return
        self._on_core[job.core] = None
        self.busy_time += job.t_end - job.t_start
        self.completed += 1
        import heapq
        heapq.heappush(self._idle, job.core)
        if self.on_done is not None:
            self.on_done(job)
        self.done[job.eval_id].succeed(job)
        self._dispatch()


class _Durations:
    """Whole seconds, so that many completions fall at the same virtual time."""

    def duration(self, eval_id, body, result, cpu_s):
        return float(1 + eval_id % 3)


def _event_log(cluster_type) -> list:
    """Who runs when, with same-time completions, zero-delay events scheduled on completion, three
    learners of different generation sizes and fewer cores than jobs."""
    from asyncevo.engine.cluster import generations

    env = simpy.Environment()
    log = []

    def on_done(job):
        log.append(("done", env.now, job.eval_id, job.core))
        if job.eval_id % 4 == 0:  # something the engine schedules at once (a robot's children starting)
            env.timeout(0.0).callbacks.append(lambda _e, i=job.eval_id: log.append(("zero", env.now, i)))

    cluster = cluster_type(env, 3, ReadyQueue("fifo", np.random.default_rng(0)), _Durations(), on_done=on_done)
    for learner in range(3):
        sizes = iter([2 + learner, 1, 3, 0, 2])
        counter = iter(range(100 * learner, 100 * learner + 100))

        def ask(sizes=sizes, counter=counter, learner=learner):
            size = next(sizes, None)
            if size is None:
                return None
            log.append(("ask", env.now, learner))
            return [cluster.job(i, learner, Cand(i), Ready(), expected_s=0.0) for i in (next(counter) for _ in range(size))]

        env.process(generations(cluster, ask, lambda jobs, learner=learner: log.append(("tell", env.now, learner, [j.eval_id for j in jobs]))))
    env.run()
    return log


def test_a_generation_fires_in_the_order_all_of_over_done_events_would():
    log = _event_log(VirtualCluster)
    assert log == _event_log(_AllOfCluster)
    assert sum(entry[0] == "tell" for entry in log) == 15 and sum(entry[0] == "zero" for entry in log) > 3


def test_the_jobs_of_a_generation_are_the_jobs_made_one_by_one():
    env = simpy.Environment()
    cluster = VirtualCluster(env, 2, ReadyQueue("fifo", np.random.default_rng(0)), ByEvalId())
    env.run(until=2.5)
    cands, handles = [Cand(i) for i in range(3)], [Ready() for _ in range(3)]
    together = cluster.jobs(4, None, cands, handles, [11, 12, 13], 40, [1.0, 2.0, 3.0])
    alone = [cluster.job(40 + i, 4, cands[i], handles[i], 1.0 + i, None, 11 + i) for i in range(3)]
    fields = ("eval_id", "robot_id", "candidate", "pending", "t_ready", "expected_s", "body", "seed")
    assert [[getattr(j, f) for f in fields] for j in together] == [[getattr(j, f) for f in fields] for j in alone]
    assert together[0].t_ready == 2.5
