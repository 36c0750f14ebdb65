"""Benchmark ``study``: the all-in CPU cost of a whole run per evaluation, and where it goes.

A fixed end-to-end run: the AGW variant (asynchronous, remove worst, goal), the kinematic evaluator,
P = 25, 200 evaluations per learner, 100 robots into the parents' pool (30 when ``quick``), the
inline executor, the default cost model, records written to a temporary run directory (the report is
not written). Everything runs in this process, so the process CPU time (``time.process_time``) of the
run divided by its evaluations is ``cpu_us_per_eval`` -- the figure the issue's goals are about.

The run is made twice (after a small warm-up run that loads the compiled kernel): once plainly
(``cpu_us_per_eval``) and once with its parts timed (``timed_cpu_us_per_eval``), each starting with the
learner's caches of pycma instances empty (``cma_adapter.clear_caches``), as a run's own process starts:
both pay building pycma for every (dimension, population size) the run meets. The breakdown, in CPU
microseconds per evaluation of the timed run, times the calls into each part:

- ``evaluator_us_per_eval``: the evaluator's ``evaluate_many`` (the inline executor's batches): the
  compiled kernel and the Python around it (grouping, controller packing, noise keys, the results);
- ``learner_us_per_eval``: making the NIP-ES learners and their ``ask`` / ``tell``;
- ``policy_us_per_eval``: the evolution policy (initial population, pool updates with mating and
  decoding, controller-archive look-ups);
- ``records_us_per_eval``: building the record rows, the run store's buffering, segment writes and the
  final consolidation;
- ``gc_us_per_eval``: Python's garbage collector (timed by ``gc.callbacks``; a collection triggered
  inside a timed part is charged here, not to that part);
- ``timers_us_per_eval``: the timers' own cost, which the plain run does not pay: ``timed_calls``
  wrapped calls (about 3 per evaluation: the learner's ``tell`` of every result, the evaluation row,
  the store's ``add_evaluation``, plus the batched evaluator calls and the learner's
  ``ask``) and ``gc_collections`` collections, each two ``process_time`` reads, at the cost of one
  read measured here (``timer_read_us``: a system call, 0.3-5 us depending on the machine and its load);
- ``engine_us_per_eval``: the rest of the run -- SimPy, the driver, ready queue, dispatch, cost model,
  executor hand-off: what the timed parts and the timers leave of the timed run's CPU time.

The seven parts add up to ``timed_cpu_us_per_eval`` exactly (``engine`` is the remainder), and
``timed_cpu_us_per_eval - timers_us_per_eval`` estimates ``cpu_us_per_eval``: the breakdown is checked
against an untimed total instead of adding up to it by construction. On a busy machine the two runs
see different loads: compare the parts with each other, and figures across commits only as
interleaved ratios.

``grid_estimate_cpu_h`` is the CPU time of the full published grid (:data:`PUBLISHED_GRID`: the five
variants x 15 seeds x 1000 robots of ``scenarios/sweeps/paper_variants.toml``) on the kinematic
evaluator, extrapolated from this run's measured figures::

    grid_estimate_cpu_h = variants * seeds * robots * evals_per_robot * cpu_us_per_eval * 1e-6 / 3600
    evals_per_robot     = evaluations / robots      (this run's; ``evals_per_robot``)

It assumes every variant costs what AGW costs per evaluation and per robot, and it counts the
evaluations of the learners still running at the stop against the finished robots (a slight
overestimate, smaller at 1000 robots than here).
"""
from __future__ import annotations

import gc
import tempfile
import time
from pathlib import Path

from asyncevo.config import config_from_dict, to_toml
from asyncevo.engine import Engine
from asyncevo.runner import engine_parts
from asyncevo.executors.inline import InlineExecutor
from asyncevo.engine import driver as driver_module
from asyncevo.learning import cma_adapter
from asyncevo.learning.learners import nipes_factory
from asyncevo.evaluators import evaluator_for
from asyncevo.evolution import EvolutionPolicy
from asyncevo.record import RunStore
from asyncevo.seeding import SeedTree


PUBLISHED_GRID = {"variants": 5, "seeds": 15, "robots": 1000}  # scenarios/sweeps/paper_variants.toml (tested)


def grid_estimate_cpu_h(cpu_us_per_eval: float, evals_per_robot: float, grid: dict[str, int] = PUBLISHED_GRID) -> float:
    """CPU hours of ``grid`` (variants x seeds x robots) at the given CPU microseconds per evaluation
    and evaluations per robot (see the module docstring)."""
    evaluations = grid["variants"] * grid["seeds"] * grid["robots"] * evals_per_robot
    return evaluations * cpu_us_per_eval * 1e-6 / 3600.0


def timer_read_s(reads: int = 2000, repeats: int = 5) -> float:
    """CPU seconds of one ``time.process_time()`` read (the least of ``repeats`` means of ``reads``)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        for _ in range(reads):
            time.process_time()
        best = min(best, (time.process_time() - t0) / (reads + 1))
    return best


class GcClock:
    """Accumulates the process CPU time of Python's garbage collections while installed (``with``)."""

    def __init__(self) -> None:
        self.spent = 0.0
        self.collections = 0
        self._t0 = 0.0

    def _callback(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._t0 = time.process_time()
        else:
            self.spent += time.process_time() - self._t0
            self.collections += 1

    def __enter__(self) -> "GcClock":
        gc.callbacks.append(self._callback)
        return self

    def __exit__(self, *exc: object) -> None:
        gc.callbacks.remove(self._callback)


class CpuClock:
    """Accumulates the process CPU time spent inside wrapped calls (not counting nested wraps twice),
    less the garbage collections ``gc_clock`` saw meanwhile (those are charged to the collector)."""

    depth = [0]  # shared by every clock: a wrapped call inside another is charged to the outer one only (a
    # list's item, not a class attribute: writing a class attribute invalidates Python's type caches,
    # ~1.3 us a call that fell outside every timer and was charged to the engine)

    def __init__(self, gc_clock: GcClock | None = None) -> None:
        self.spent = 0.0
        self.calls = 0
        self.gc_clock = gc_clock

    def wrap(self, fn):
        def timed(*args, **kwargs):
            depth = CpuClock.depth
            if depth[0]:
                return fn(*args, **kwargs)
            depth[0] += 1
            g0 = self.gc_clock.spent if self.gc_clock is not None else 0.0
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                self.spent += time.process_time() - t0
                if self.gc_clock is not None:
                    self.spent -= self.gc_clock.spent - g0
                self.calls += 1
                depth[0] -= 1

        return timed


class _TimedEvaluator:
    def __init__(self, clock: CpuClock) -> None:
        inner = evaluator_for("kinematic")
        self.name, self.batch_size = inner.name, inner.batch_size
        self.evaluate = clock.wrap(inner.evaluate)
        self.evaluate_many = clock.wrap(inner.evaluate_many)


class _TimedLearner:
    """Forwards everything to a learner; ``ask`` and ``tell`` are timed."""

    def __init__(self, inner, clock: CpuClock) -> None:
        self._inner = inner
        self.ask = clock.wrap(inner.ask)
        self.tell = clock.wrap(inner.tell)

    def __getattr__(self, name):
        return getattr(self._inner, name)


def study_config(robots: int, pool_size: int = 25, budget: int = 200):
    """The study's config: AGW on the kinematic model, 64 virtual cores, the default cost model."""
    return config_from_dict({
        "seed": 1, "name": "bench-study",
        "evolution": {"pool_size": pool_size, "n_sync": 1, "removal": "worst", "objective": "goal"},
        "learning": {"pop_size": 10, "budget": budget},
        "task": {"evaluator": "kinematic", "arena": "side_obstacles"},
        "cluster": {"cores": 64},
        "stop": {"robots": robots},
    })


def run(quick: bool = False) -> dict[str, float]:
    """The fixed study (see the module docstring)."""
    return measure(study_config(30 if quick else 100))


def plain_cpu_s(config) -> tuple[float, int]:
    """(process CPU seconds, evaluations) of ``config`` run inline with records and nothing timed."""
    with tempfile.TemporaryDirectory(prefix="asyncevo-bench-study-") as tmp:
        store = RunStore(Path(tmp) / "run")
        store.create(to_toml(config.to_dict()), seed=config.seed, deterministic=True)
        c0 = time.process_time()
        with InlineExecutor(lambda: evaluator_for(config.task.evaluator, config.task.evaluator_settings)) as executor:
            outcome = Engine(config, engine_parts(config, executor, store)).run()
        store.finalize(outcome.status, outcome.counts)
        return time.process_time() - c0, outcome.counts["evaluations"]


def measure(config) -> dict[str, float]:
    """Run ``config`` (kinematic, inline) into a temporary directory twice: plainly, for the all-in CPU
    time per evaluation, and with its parts timed, for the breakdown."""
    plain_cpu_s(study_config(robots=2, pool_size=4, budget=20))  # warm-up: load the kernel, fill caches
    cma_adapter.clear_caches()  # each measured run builds its pycma instances, as a run's process does
    plain_s, plain_evals = plain_cpu_s(config)
    cma_adapter.clear_caches()
    gc_clock = GcClock()
    clocks = {name: CpuClock(gc_clock) for name in ("evaluator", "learner", "policy", "records")}
    policy = EvolutionPolicy(config.evolution, SeedTree(config.seed))
    for method in ("initial_population", "finished", "start_point"):
        setattr(policy, method, clocks["policy"].wrap(getattr(policy, method)))
    make = nipes_factory(config)
    timed_make = clocks["learner"].wrap(make)

    def factory(robot, start, tree):
        return _TimedLearner(timed_make(robot, start, tree), clocks["learner"])

    rows = driver_module.rows
    originals = {name: getattr(rows, name) for name in ("evaluation_row", "robot_row", "trajectory_rows", "pool_rows")}
    with tempfile.TemporaryDirectory(prefix="asyncevo-bench-study-") as tmp:
        store = RunStore(Path(tmp) / "run")
        store.create(to_toml(config.to_dict()), seed=config.seed, deterministic=True)
        for name in ("add", "add_many", "add_evaluation", "finalize"):
            setattr(store, name, clocks["records"].wrap(getattr(store, name)))
        try:
            for name, fn in originals.items():
                setattr(rows, name, clocks["records"].wrap(fn))
            c0, w0 = time.process_time(), time.perf_counter()
            with gc_clock, InlineExecutor(lambda: _TimedEvaluator(clocks["evaluator"])) as executor:
                engine = Engine(config, engine_parts(config, executor, store, learner_factory=factory, policy=policy))
                outcome = engine.run()
                store.finalize(outcome.status, outcome.counts)
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        finally:
            for name, fn in originals.items():
                setattr(rows, name, fn)
    evals = outcome.counts["evaluations"]
    per = {name: clock.spent / evals * 1e6 for name, clock in clocks.items()}
    if plain_evals != evals:
        raise RuntimeError(f"the timed run made {evals} evaluations, the plain one {plain_evals}: not deterministic")
    out = {"cpu_us_per_eval": plain_s / evals * 1e6}
    out.update({f"{name}_us_per_eval": value for name, value in per.items()})
    out["gc_us_per_eval"] = gc_clock.spent / evals * 1e6
    calls = sum(clock.calls for clock in clocks.values())
    read_s = timer_read_s()
    out["timers_us_per_eval"] = 2 * (calls + gc_clock.collections) * read_s / evals * 1e6
    out["engine_us_per_eval"] = cpu / evals * 1e6 - sum(per.values()) - out["gc_us_per_eval"] - out["timers_us_per_eval"]
    out["timed_cpu_us_per_eval"] = cpu / evals * 1e6  # the timed run: parts add up to this
    out["wall_us_per_eval"] = wall / evals * 1e6
    out["evaluations"] = float(evals)
    out["robots"] = float(outcome.counts["robots_finished"])
    out["timed_calls"] = float(calls)
    out["timer_read_us"] = read_s * 1e6
    out["gc_collections"] = float(gc_clock.collections)
    out["evals_per_robot"] = evals / max(outcome.counts["robots_finished"], 1)
    out["grid_estimate_cpu_h"] = grid_estimate_cpu_h(out["cpu_us_per_eval"], out["evals_per_robot"])
    return out
