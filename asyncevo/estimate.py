"""What a run or a sweep will cost before it runs: evaluations, CPU time, real time for ``--jobs J``.

**Expected evaluations of a run** (the rule; a count, deterministic, so it is what tests check):

- a learner stops at its budget, checked when a generation closes, so a robot that moves uses
  ``ceil(budget / pop_size) * pop_size`` evaluations (population growth on restarts ignored);
- a robot that never moves is stopped by the not-moved rule after ``max_not_moved + 1`` dropped
  evaluations (rounded up to a generation), or its budget if that is smaller; :data:`STILL_SHARE` of
  the robots are such robots (measured, below);
- the run stops when ``stop.robots`` robots entered the parents' pool, with about P more learners
  part-way (the P children started together at the start-up, then one per robot that enters), on
  average half done: ``robots = stop.robots + P / 2``;
- ``stop.evaluations`` caps the count; a run that stops only at ``stop.virtual_time`` cannot be
  estimated (None).

Checked against real runs of the ago variant, kinematic model, P = 25, seed 1 (counts, commit a1f68fe):
stop.robots 60, budget 50: 3945 evaluations, estimate 3625 (0.92); stop.robots 100, budget 200: 18774,
estimate 18562 (0.99); synchronous (N = 25, M = 8), 60 robots, budget 50: 3840, estimate 3625 (0.94).

**CPU time** = evaluations x the measured cost of one evaluation, all-in (evaluator, learner, engine,
records), from :data:`COSTS`, plus :data:`RUN_START_S` per run. **Real time** of a sweep: each run is one
process (the sweep's runs use the inline executor), so the runs are dealt longest first to ``J`` job
slots and the busiest slot's total is the real time -- on J free cores; a loaded machine is slower.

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

# -- the measured figures, in one place --------------------------------------------------------------
# Real CPU seconds per evaluation, all-in, on the reference 2-core machine, quiet:
COSTS: dict[str, dict[str, Any]] = {
    "kinematic": {"cpu_s": 528e-6, "source": "asyncevo bench study @ 445b148 (AGW, P = 25, budget 200): evaluator 370 us, learner 115, engine 29, records 24, policy 12"},
    "trivial": {"cpu_s": 158e-6, "source": "asyncevo bench study @ 445b148, its non-evaluator part (learner, engine, records, policy)"},
    # pybullet: the body cost model's fit of PyBullet CPU time (asyncevo bench cost @ f9e964d, the
    # defaults of asyncevo.costs.body.BodyCostSettings) averaged over random viable bodies, plus the
    # non-evaluator part above.
    "pybullet": {"cpu_s": None, "source": "the body cost model's PyBullet fit (asyncevo bench cost @ f9e964d) over 64 random viable bodies, + 158 us"},
}
OVERHEAD_CPU_S = 158e-6  # learner + engine + records + policy per evaluation (bench study @ 445b148)
RUN_START_S = 2.0  # per run: imports, the compiled kernel loaded from its cache, PyBullet connect (rough)
STILL_SHARE = 0.25  # robots that never move: fitted to the budget-200 run above (kinematic model)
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


def evaluations_per_robot(config: Any) -> float:
    """Expected evaluations of one robot that finishes learning (the rule above)."""
    nipes = config.nipes()
    moving = _generation_round(nipes.budget, nipes.pop_size)
    still = min(moving, _generation_round(nipes.max_not_moved + 1, nipes.pop_size))
    return (1.0 - STILL_SHARE) * moving + STILL_SHARE * still


def expected_evaluations(config: Any) -> float | None:
    """Expected evaluations of a run of ``config`` (None when only ``stop.virtual_time`` bounds it)."""
    stop = config.stop
    count = None
    if stop.robots:
        count = (stop.robots + config.evolution.pool_size / 2.0) * evaluations_per_robot(config)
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
    task, nipes = config.task, config.nipes()
    still = min(_generation_round(nipes.budget, nipes.pop_size), _generation_round(nipes.max_not_moved + 1, nipes.pop_size))
    dropped = STILL_SHARE * still / evaluations_per_robot(config)  # share of evaluations stopped early
    sim_s = (1.0 - dropped) * task.duration + dropped * min(task.stop_if_still_after, task.duration)
    return settings.setup_s + rate * sim_s + OVERHEAD_CPU_S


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
    beforehand (``measured``: real CPU time)."""
    from asyncevo.body import random_viable
    from asyncevo.costs import cost_model
    from asyncevo.seeding import SeedTree

    tree = SeedTree(0)
    model = cost_model(config.cost, tree)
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
    """Real seconds for runs of these CPU seconds on ``jobs`` slots: longest first to the least busy slot."""
    slots = [0.0] * max(1, jobs)
    for cost in sorted(cpu_per_run, reverse=True):
        i = slots.index(min(slots))
        slots[i] += cost
    return max(slots)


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
