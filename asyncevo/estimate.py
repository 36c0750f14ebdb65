"""What a run or a sweep will cost before it runs: evaluations, CPU time, real time for ``--jobs J``.

**Expected evaluations of a run** (the rule; a count, deterministic, so it is what tests check):

- a learner stops at its budget, checked when a generation closes, so a robot that moves uses
  ``ceil(budget / pop_size) * pop_size`` evaluations (population growth on restarts ignored);
- a robot that does not move is stopped by the not-moved rule after ``max_not_moved + 1`` dropped
  evaluations; about :data:`STILL_DROPPED_SHARE` of such a robot's evaluations are dropped (it moves
  now and then), so it uses ``(max_not_moved + 1) / STILL_DROPPED_SHARE`` evaluations, rounded up to a
  generation, or its budget if that is smaller; :data:`STILL_SHARE` of the robots are such robots;
- the run stops when ``stop.robots`` robots entered the parents' pool, with learners part-way: the P
  learning robots less the ``j`` of the current update's batch of N that finished (``j = N`` when the
  stop falls on an update), on average half done: ``robots = stop.robots + (P - j) / 2`` (N = 1: about
  P / 2; N = P stopping on an update: none);
- ``stop.evaluations`` caps the count; a run that stops only at ``stop.virtual_time`` cannot be
  estimated (None).

**CPU time** = evaluations x the cost of one evaluation, all-in (evaluator, learner, engine, records),
from :data:`COSTS`, plus :data:`RUN_START_S` per run. **Real time** of a sweep: each run is one process
(the sweep's runs use the inline executor), started in the sweep's order as soon as one of the ``J``
job slots is free (as :func:`asyncevo.sweep_jobs.run_points` does); the last slot to finish, plus the
summary and answer table (:data:`SUMMARY_S_PER_RUN`), is the real time -- on J free cores; a loaded
machine is slower.

**Virtual time** (:class:`VirtualEstimate`): the evaluations' expected virtual durations (the cost
model's own ``expected``) over the cores that can be busy at once, and the master's load, its pool
updates x ``cluster.update_s``. The master's seconds are virtual: they change no evaluation count, CPU
or real time; when its load is at least the cores' time the master is the bottleneck (a design
warning, :func:`asyncevo.design.master_warnings`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

# -- the calibration: every measured figure of the model, in one place -------------------------------
# Evaluation counts measured at cdb0f25 on the reference 2-core machine (CPU: 41a737d, below). The points: scenarios/sweeps/n_by_cores.toml
# (ago, kinematic, P = 25, budget 200), seed 1, one `asyncevo run --executor inline` process each,
# CPU = user + sys of the process, under the load of 3 other sessions (the bench study below gave
# 578 and 588 us per evaluation in the same session against 577 quiet: CPU time moves ~2 % with load).
#
# Evaluations (7 points of 250 robots: N x M = 1x8, 1x64, 1x512, 5x32, 12x128, 25x8, 25x512): 45280
# - 48067 per run, mean 46606; the rule gives 45275 - 47448 (0.96 - 1.04 of each), mean over the grid 46633 (the old rule,
# P / 2 robots in flight whatever N and still robots at 60 evaluations: 43312). 21 % of the finished
# robots stopped by the not-moved rule (13 - 27 % per run) after 108 evaluations on average (102 - 112;
# 51 dropped ones needed); the learners part-way at the stop held 1972 / 2477 / 2218 evaluations at
# N = 1, 1750 at N = 5, 1753 at N = 12, none at N = 25.
STILL_SHARE = 0.21  # robots stopped by the not-moved rule
STILL_DROPPED_SHARE = 0.5  # share of such a robot's evaluations that are dropped (51 of 108: 0.47)
#
# CPU per evaluation: `asyncevo bench study` (AGW, 100 robots, in-process, after a warm-up) at 41a737d on
# the quiet machine (freshly booted, nothing else running; 2026-12-17), three rounds interleaved with
# 90993c3 (the commit before issue 23's work): 221, 225 and 234 us (evaluator 126 / 126 / 130, learner
# 57 / 55 / 63, engine 19 / 18 / 22, records 13 / 13 / 15, policy 11 / 11 / 12, gc 3), mean 227; its
# non-evaluator part 99 - 115, mean 106 us (90993c3: 720 - 761 all-in). A whole run's process costs a
# little more per evaluation (the records' consolidation, the archive of a longer run, ...): the
# n_by_cores sweep below, at 7eca6b1 (41a737d's evaluation code) on the same quiet machine, used
# 1044.8 s user + 28.9 s sys for 3 723 311 evaluations in 80 runs (the same count as at c524c79: the
# records did not change), so (1073.7 s - 80 x RUN_START_S) / evaluations = 232 us, 5 us over the bench
# (at c524c79: 343 against 306; at b83e320: 452 against 433; at cdb0f25 a fit of whole runs' CPU
# against their evaluations gave 48 us over it, with a spread of 564 - 708 us between runs).
# :data:`RUN_START_S` per run: the process, imports, the compiled kernels
# from their cache (the fitted intercept at cdb0f25: 2.0 - 3.4 s; a 10-evaluation run's process: 2.3 s
# CPU; a sweep's spawned point: 2.2 s more than the same point in the sweep's own process). The spread
# between runs follows the bodies evolution produced, not N or M: at cdb0f25 (CPU - 2.6 s) /
# evaluations of the 7 250-robot points was 581 - 697 us, rising with the evaluated bodies' mean legs
# (1.15 -> 581, 1.34 -> 604, 1.53 -> 623, 1.60 -> 644, 1.91 -> 697; the kernel's legs dominate it), so
# one run's cost is known to about +-10 %, a sweep's average better.
STUDY_CPU_S = 227e-6  # bench study, all-in per evaluation (41a737d, quiet)
OVERHEAD_CPU_S = 106e-6  # its learner + engine + records + policy + gc per evaluation
RUN_EXTRA_CPU_S = 5e-6  # a whole run's process over the bench study, per evaluation (232 - 227 us)
RUN_START_S = 2.6  # per run: the fitted intercept (2.0 - 3.4 s)
SUMMARY_S_PER_RUN = 0.13  # the sweep's summary and answer table at its end: 0.5 s for 4 runs of 250 robots
COSTS: dict[str, dict[str, Any]] = {
    "kinematic": {"cpu_s": STUDY_CPU_S + RUN_EXTRA_CPU_S, "source": "asyncevo bench study at 41a737d (AGW, P = 25, budget 200): 227 us (evaluator 127, learner 59, engine 20, records 14, policy 12, gc 3), + 5 us of a whole run's process"},
    "trivial": {"cpu_s": OVERHEAD_CPU_S + RUN_EXTRA_CPU_S, "source": "asyncevo bench study at 41a737d, its non-evaluator part (learner, engine, records, policy, gc), + 5 us of a whole run's process"},
    # pybullet: the body cost model's fit of PyBullet CPU time (asyncevo bench cost @ f9e964d, the
    # defaults of asyncevo.costs.body.BodyCostSettings) averaged over random viable bodies, plus the
    # non-evaluator part above.
    "pybullet": {"cpu_s": None, "source": "the body cost model's PyBullet fit (asyncevo bench cost @ f9e964d) over 64 random viable bodies, + 106 + 5 us"},
}
# Checked against whole sweeps measured on the quiet machine (tests/test_estimate.py holds the model to
# within MEASURED_TOLERANCE of each). n_by_cores.toml, --jobs 2: 9 min 9 s at 7eca6b1 on the quiet machine
# (80 runs, none failed; 12 min 35 s at c524c79, 16 min 11 s at b83e320, 23 min 50 s at 48edce6).
MEASURED_SWEEPS = {"scenarios/sweeps/n_by_cores.toml": {"jobs": 2, "real_s": 9 * 60 + 9.2}}
MEASURED_TOLERANCE = 0.15
BODY_SAMPLE = 64  # random viable bodies averaged for the PyBullet cost


@dataclass(frozen=True)
class RunEstimate:
    """One run's expected ``evaluations`` (None: cannot tell) and CPU time (seconds)."""

    evaluations: float | None
    cpu_s: float | None


@dataclass(frozen=True)
class SweepEstimate:
    """A sweep's runs to do, evaluations, CPU time (s) and real time (s) on ``jobs`` job slots."""

    runs: int
    evaluations: float | None
    cpu_s: float | None
    real_s: float | None
    jobs: int


def _generation_round(n: float, pop: int) -> int:
    return int(math.ceil(n / pop) * pop)


def still_evaluations(config: Any) -> int:
    """Evaluations of a robot the not-moved rule stops (the rule above)."""
    nipes = config.nipes()
    moving = _generation_round(nipes.budget, nipes.pop_size)
    return min(moving, _generation_round((nipes.max_not_moved + 1) / STILL_DROPPED_SHARE, nipes.pop_size))


def evaluations_per_robot(config: Any) -> float:
    """Expected evaluations of one robot that finishes learning (the rule above)."""
    nipes = config.nipes()
    moving = _generation_round(nipes.budget, nipes.pop_size)
    return (1.0 - STILL_SHARE) * moving + STILL_SHARE * still_evaluations(config)


def robots_in_flight(config: Any) -> float:
    """Robots' worth of learning part-way when the run stops at ``stop.robots`` (the rule above)."""
    evo, robots = config.evolution, config.stop.robots
    since = robots - evo.pool_size if evo.warmup == "fill" and robots >= evo.pool_size else robots
    finished = since % evo.n_sync or evo.n_sync  # of the current update's batch
    return max(evo.pool_size - finished, 0) / 2.0


def expected_evaluations(config: Any) -> float | None:
    """Expected evaluations of a run of ``config`` (None when only ``stop.virtual_time`` bounds it)."""
    stop = config.stop
    count = None
    if stop.robots:
        count = (stop.robots + robots_in_flight(config)) * evaluations_per_robot(config)
    if stop.evaluations:
        count = stop.evaluations if count is None else min(count, stop.evaluations)
    return count


def pybullet_cpu_s(config: Any) -> float:
    """CPU seconds of one PyBullet evaluation of ``config``'s task, from the body cost model's fit."""
    from asyncevo.body import random_viable
    from asyncevo.costs.body import BodyCost, BodyCostSettings
    from asyncevo.seeding import SeedTree

    settings = BodyCostSettings()
    model = BodyCost(settings.setup_s, settings.s_per_sim_s, settings.per_organ())
    rng = SeedTree(0).rng("estimate", "bodies")  # a fixed sample: the estimate is the same every time
    rate = sum(model.rate(random_viable(rng)[1]) for _ in range(BODY_SAMPLE)) / BODY_SAMPLE
    task = config.task
    dropped = STILL_SHARE * (config.nipes().max_not_moved + 1) / evaluations_per_robot(config)  # share of evaluations stopped early
    sim_s = (1.0 - dropped) * task.duration + dropped * min(task.stop_if_still_after, task.duration)
    return settings.setup_s + rate * sim_s + OVERHEAD_CPU_S + RUN_EXTRA_CPU_S


def cpu_s_per_evaluation(config: Any) -> float:
    """Measured (kinematic, trivial) or modelled (pybullet) CPU seconds of one evaluation, all-in."""
    name = config.task.evaluator
    if name == "pybullet":
        return pybullet_cpu_s(config)
    entry = COSTS.get(name)
    return float(entry["cpu_s"]) if entry and entry["cpu_s"] is not None else float(COSTS["kinematic"]["cpu_s"])


def pool_updates(robots: int, pool_size: int, n_sync: int, warmup: str) -> int:
    """Pool updates of a run that stops when ``robots`` robots entered the pool: under ``fill`` one
    when the P initial robots are in, then one every N robots; under ``breed`` one every N robots."""
    if warmup == "fill":
        return 0 if robots < pool_size else 1 + (robots - pool_size) // n_sync
    return robots // n_sync


@dataclass(frozen=True)
class VirtualEstimate:
    """A run's virtual time, in virtual seconds. ``cores_s``: its evaluations' expected virtual durations
    spread over the ``cores`` that can be busy at once (at most P robots learn at a time, each with at
    most one generation of ``pop_size`` evaluations): the run cannot be shorter. ``master_s``: the
    master's load, its ``updates`` pool updates x ``cluster.update_s``, one at a time. ``synchronous``:
    N >= P, where nothing learns while the master works."""

    cores_s: float
    master_s: float
    updates: int
    cores: int
    synchronous: bool

    @property
    def virtual_s(self) -> float:
        """The makespan, roughly: the cores' and the master's time added when synchronous, else the
        larger (they overlap). Checked on trivial runs (P = 6, M = 8, fixed 1 s evaluations, 18 robots):
        27 / 54 / 37 / 30 virtual s measured for N = 1 / N = 1, update_s = 5 / N = 6, update_s = 5 /
        N = 3, update_s = 2, estimated 27 / 65 / 42 / 27; kinematic n_by_cores points (body cost model,
        update_s = 0): N = 1, M = 8: 805 measured, 691 estimated; N = 25, M = 512: 40, 22 (a
        synchronous generation waits for its slowest evaluation)."""
        return self.cores_s + self.master_s if self.synchronous else max(self.cores_s, self.master_s)

    @property
    def master_bound(self) -> bool:
        """Whether the master's load is at least the evaluations' time on the cores: the master is the
        bottleneck, and the run's virtual time is mostly its."""
        return self.master_s > 0.0 and self.master_s >= self.cores_s


def virtual_s_per_evaluation(config: Any) -> float | None:
    """The cost model's expected virtual seconds of one evaluation (its ``expected`` averaged over
    :data:`BODY_SAMPLE` random viable bodies, a fixed sample); None when the model cannot tell
    beforehand (``measured``: real CPU time) or cannot be built here (a trace file or plug-in missing,
    as for a report read elsewhere)."""
    from asyncevo.body import random_viable
    from asyncevo.costs import cost_model
    from asyncevo.errors import UserError
    from asyncevo.seeding import SeedTree

    tree = SeedTree(0)
    try:
        model = cost_model(config.cost, tree)
    except (UserError, OSError, ValueError):
        return None
    rng = tree.rng("estimate", "bodies")
    task = config.task.settings()
    mean = sum(model.expected(i, random_viable(rng)[1], task) for i in range(BODY_SAMPLE)) / BODY_SAMPLE
    return mean if mean > 0.0 else None


def estimate_virtual(config: Any, evaluations: float | None = None, per_eval_s: float | None = None) -> VirtualEstimate | None:
    """:class:`VirtualEstimate` of a run of ``config`` (None: its evaluations or their virtual durations
    cannot be told). ``evaluations`` / ``per_eval_s``: already known (else computed)."""
    evaluations = expected_evaluations(config) if evaluations is None else evaluations
    per_eval_s = virtual_s_per_evaluation(config) if per_eval_s is None else per_eval_s
    if evaluations is None or per_eval_s is None:
        return None
    evo = config.evolution
    robots = config.stop.robots or int(evaluations / evaluations_per_robot(config))
    if config.stop.robots and config.stop.evaluations:
        robots = min(robots, int(config.stop.evaluations / evaluations_per_robot(config)))
    cores = max(1, min(config.cluster.cores, evo.pool_size * config.nipes().pop_size))
    updates = pool_updates(robots, evo.pool_size, evo.n_sync, evo.warmup)
    return VirtualEstimate(evaluations * per_eval_s / cores, updates * config.cluster.update_s, updates, cores, evo.n_sync >= evo.pool_size)


def estimate_virtuals(configs: list[Any]) -> list[VirtualEstimate | None]:
    """:func:`estimate_virtual` of each config, the cost model's expectation computed once per
    (cost model, task) pair."""
    per_eval: dict[str, float | None] = {}
    out = []
    for config in configs:
        key = repr((config.cost, config.task))
        if key not in per_eval:
            per_eval[key] = virtual_s_per_evaluation(config)
        out.append(estimate_virtual(config, per_eval_s=per_eval[key]) if per_eval[key] is not None else None)
    return out


def estimate_run(config: Any, cpu_cache: dict[tuple, float] | None = None) -> RunEstimate:
    """Expected evaluations and CPU seconds of one run of ``config``."""
    evaluations = expected_evaluations(config)
    if evaluations is None:
        return RunEstimate(None, None)
    key = (config.task.evaluator, config.task.duration, config.task.stop_if_still_after, config.nipes().budget, config.nipes().pop_size)
    if cpu_cache is not None and key in cpu_cache:
        per = cpu_cache[key]
    else:
        per = cpu_s_per_evaluation(config)
        if cpu_cache is not None:
            cpu_cache[key] = per
    return RunEstimate(evaluations, RUN_START_S + evaluations * per)


def real_time(cpu_per_run: list[float], jobs: int) -> float:
    """Real seconds for runs of these CPU seconds on ``jobs`` slots: each run, in the given order, to
    the slot that is free first (as a sweep starts them), then the summary (:data:`SUMMARY_S_PER_RUN`)."""
    slots = [0.0] * max(1, jobs)
    for cost in cpu_per_run:
        i = slots.index(min(slots))
        slots[i] += cost
    return max(slots) + SUMMARY_S_PER_RUN * len(cpu_per_run)


def estimate_sweep(configs: list[Any], jobs: int) -> SweepEstimate:
    """The estimate of running ``configs`` (the runs still to do) with ``jobs`` at a time."""
    cache: dict[tuple, float] = {}
    runs = [estimate_run(c, cache) for c in configs]
    if any(r.evaluations is None for r in runs):
        return SweepEstimate(len(runs), None, None, None, jobs)
    cpu = [float(r.cpu_s or 0.0) for r in runs]
    return SweepEstimate(len(runs), sum(float(r.evaluations or 0.0) for r in runs), sum(cpu), real_time(cpu, jobs), jobs)


def duration_text(seconds: float) -> str:
    """A readable duration: ``42 s``, ``12 min``, ``3.4 h``, ``2.1 days``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86_400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86_400:.1f} days"
