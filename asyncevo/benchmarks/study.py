"""Benchmark ``study``: the all-in CPU cost of a whole run per evaluation, and where it goes.

A fixed end-to-end run: the AGW variant (asynchronous, remove worst, goal), the kinematic evaluator,
P = 25, 200 evaluations per learner, 100 robots into the parents' pool (30 when ``quick``), the
inline executor, the default cost model, records written to a temporary run directory (the report is
not written). Everything runs in this process, so the process CPU time (``time.process_time``) of the
run divided by its evaluations is ``cpu_us_per_eval``.

The breakdown, in CPU microseconds per evaluation, times the calls into each part:

- ``evaluator_us_per_eval``: the evaluator's ``evaluate_many`` (the inline executor's batches);
- ``learner_us_per_eval``: making the NIP-ES learners and their ``ask`` / ``tell``;
- ``policy_us_per_eval``: the evolution policy (initial population, pool updates with mating and
  decoding, controller-archive look-ups);
- ``records_us_per_eval``: building the record rows, the run store's buffering, segment writes and the
  final consolidation;
- ``engine_us_per_eval``: the rest of the run -- SimPy, the driver, ready queue, dispatch, cost model,
  executor hand-off: what the timed parts leave of the timed run's CPU time.

``grid_estimate_cpu_h`` is the CPU time of the full published grid (:data:`PUBLISHED_GRID`: the five
variants x 15 seeds x 1000 robots of ``scenarios/sweeps/paper_variants.toml``) on the kinematic
evaluator, extrapolated from this run::

    grid_estimate_cpu_h = variants * seeds * robots * evals_per_robot * cpu_us_per_eval * 1e-6 / 3600
    evals_per_robot     = evaluations / robots      (this run's; ``evals_per_robot``)

It assumes every variant costs what AGW costs per evaluation and per robot, and it counts the
evaluations of the learners still running at the stop against the finished robots (a slight
overestimate, smaller at 1000 robots than here).

The run is made twice: once plainly (``cpu_us_per_eval``) and once with the parts timed
(``timed_cpu_us_per_eval``, which the five parts add up to). Their difference is the timers' own
cost (``timed_calls`` of them, about a microsecond each), so the breakdown is checked against an
untimed total instead of adding up by construction.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from asyncevo.config import config_from_dict, to_toml
from asyncevo.engine import Engine
from asyncevo.executors.inline import InlineExecutor
from asyncevo.engine import driver as driver_module
from asyncevo.engine.driver import nipes_factory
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


class CpuClock:
    """Accumulates the process CPU time spent inside wrapped calls (not counting nested wraps twice)."""

    depth = 0  # shared by every clock: a wrapped call inside another is charged to the outer one only

    def __init__(self) -> None:
        self.spent = 0.0
        self.calls = 0

    def wrap(self, fn):
        def timed(*args, **kwargs):
            if CpuClock.depth:
                return fn(*args, **kwargs)
            CpuClock.depth += 1
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                self.spent += time.process_time() - t0
                self.calls += 1
                CpuClock.depth -= 1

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
            outcome = Engine(config, executor, store=store).run()
        store.finalize(outcome.status, outcome.counts)
        return time.process_time() - c0, outcome.counts["evaluations"]


def measure(config) -> dict[str, float]:
    """Run ``config`` (kinematic, inline) into a temporary directory twice: plainly, for the all-in CPU
    time per evaluation, and with its parts timed, for the breakdown."""
    plain_cpu_s(study_config(robots=2, pool_size=4, budget=20))  # warm-up: load the kernel, fill caches
    plain_s, plain_evals = plain_cpu_s(config)
    clocks = {name: CpuClock() for name in ("evaluator", "learner", "policy", "records")}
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
        for name in ("add", "add_many", "maybe_flush", "finalize"):
            setattr(store, name, clocks["records"].wrap(getattr(store, name)))
        try:
            for name, fn in originals.items():
                setattr(rows, name, clocks["records"].wrap(fn))
            c0, w0 = time.process_time(), time.perf_counter()
            with InlineExecutor(lambda: _TimedEvaluator(clocks["evaluator"])) as executor:
                engine = Engine(config, executor, store=store, learner_factory=factory, policy=policy)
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
    out["engine_us_per_eval"] = cpu / evals * 1e6 - sum(per.values())
    out["timed_cpu_us_per_eval"] = cpu / evals * 1e6  # the timed run: parts add up to this
    out["wall_us_per_eval"] = wall / evals * 1e6
    out["evaluations"] = float(evals)
    out["robots"] = float(outcome.counts["robots_finished"])
    out["timed_calls"] = float(sum(clock.calls for clock in clocks.values()))
    out["evals_per_robot"] = evals / max(outcome.counts["robots_finished"], 1)
    out["grid_estimate_cpu_h"] = grid_estimate_cpu_h(out["cpu_us_per_eval"], out["evals_per_robot"])
    return out
