"""Contract tests over every registry entry: a new plug-in is tested by being registered.

``CONTRACTS`` has one line per registry (its kind, where it lives, the check every entry must pass);
the entries are read from the registry when the tests are collected, so nothing here names a plug-in
except the few that need an input only a user can give (``INPUTS``) or are slow to start (``SLOW``).
A registry the source declares but ``CONTRACTS`` lacks fails ``test_every_registry_has_a_contract``:
add ``Contract("kind", "module:REGISTRY", check)`` below (``check_documented`` until the kind has a
check of its own).
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import pytest

from asyncevo import protocols
from asyncevo.protocols import EvalRequest, EvalResult, TaskSettings
from asyncevo.seeding import SeedTree

ROOT = Path(__file__).resolve().parents[1]
TASK = TaskSettings(duration=2.0, control_period=0.1, stop_if_still_after=1.0)


def _plan_and_params(seed: int = 0):
    from asyncevo.body import random_viable
    from asyncevo.control import n_params

    _, plan, _ = random_viable(np.random.default_rng(seed))
    params = np.random.default_rng(seed + 1).uniform(-1, 1, n_params(*plan.controller_shape))
    return plan, params


def _requests(count: int = 2) -> list[EvalRequest]:
    plan, params = _plan_and_params()
    return [EvalRequest(body=plan, params=params * (1 - 0.1 * i), seed=10 + i, task=TASK, eval_id=i) for i in range(count)]


def _same(a: EvalResult, b: EvalResult) -> bool:
    return (a.fitness == b.fitness and a.moved == b.moved and a.sim_time == b.sim_time and a.steps == b.steps
            and np.array_equal(a.descriptor, b.descriptor) and np.array_equal(a.trajectory, b.trajectory))


def _a_valid_result(result: EvalResult, task: TaskSettings) -> None:
    assert 0.0 <= result.fitness <= 1.0
    assert np.asarray(result.descriptor).shape == (8, 8) and np.asarray(result.descriptor).dtype == bool
    assert np.asarray(result.trajectory).shape == (protocols.N_TRAJECTORY_POINTS, 2)
    assert isinstance(result.moved, (bool, np.bool_)) and 0.0 < result.sim_time <= task.duration and result.steps > 0


# -- the checks, one per kind of plug-in ---------------------------------------------------------
def check_evaluator(name: str, cls: Any, tmp_path: Path) -> None:
    """Built by name with no options, and from a config (its settings table); deterministic;
    ``evaluate_many`` gives ``evaluate``'s results."""
    from asyncevo.config import config_from_dict
    from asyncevo.evaluators import EVALUATORS, evaluator_for
    from asyncevo.runner import evaluator_factory

    task = config_from_dict({"task": {"evaluator": name}}).task
    assert type(task.evaluator_settings) is EVALUATORS.settings(name)
    _checks_its_own_settings(task.evaluator_settings)
    assert isinstance(evaluator_factory(config_from_dict({"task": {"evaluator": name}}))(), cls)
    evaluator = evaluator_for(name)
    assert isinstance(evaluator, protocols.Evaluator) and evaluator.batch_size >= 1 and evaluator.name
    requests = _requests()
    one = [evaluator.evaluate(r) for r in requests]
    for result in one:
        _a_valid_result(result, TASK)
    assert all(_same(a, b) for a, b in zip(one, evaluator.evaluate_many(requests)))
    assert _same(evaluator_for(name).evaluate(requests[0]), one[0])  # a fresh evaluator: the same result


def _checks_its_own_settings(settings: Any) -> None:
    """A plug-in's settings: a frozen dataclass of documented keys whose defaults pass their own checks;
    its optional ``check(task)`` hook accepts the settings a run would start with."""
    assert dataclasses.is_dataclass(settings) and isinstance(settings, protocols.PluginSettings)
    for f in dataclasses.fields(settings):
        assert f.metadata.get("doc"), f"setting {f.name} has no doc"
        check = f.metadata.get("check")
        assert check is None or check(f.default) is None, f"the default of {f.name} fails its own check"
    if hasattr(settings, "check"):
        settings.check(TaskSettings())


def check_executor(name: str, cls: Any, tmp_path: Path) -> None:
    """Built by ``from_options``; its handles give the evaluator's own results; no failure logged."""
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.executors import ExecutorOptions, make_executor

    requests = _requests(3)
    with make_executor(name, TrivialEvaluator, ExecutorOptions(workers=1)) as executor:
        assert isinstance(executor, protocols.Executor) and executor.workers >= 1 and executor.name
        handles = executor.submit(requests)
        assert all(isinstance(h, protocols.Handle) for h in handles)
        answers = [h.result() for h in handles]
        assert executor.failures == []
    assert all(_same(result, TrivialEvaluator().evaluate(r)) and cpu_s >= 0 for (result, cpu_s), r in zip(answers, requests))


def _trace_file(tmp_path: Path) -> dict[str, Any]:
    path = tmp_path / "times.csv"
    path.write_text("eval,id,start_us,end_us\n0,0,0,1000\n1,0,1000,3000\n2,1,0,2500\n")
    return {"path": str(path)}


# cost models whose default settings cannot build (they need a file only a user can give): an example
INPUTS: dict[str, Callable[[Path], dict[str, Any]]] = {"trace": _trace_file}


def check_cost_model(name: str, cls: Any, tmp_path: Path) -> None:
    """Documented, checked settings; built by ``from_settings`` and by the config alike; finite positive
    durations and finite non-negative expected durations; deterministic models repeat themselves."""
    from asyncevo.costs import cost_model

    assert isinstance(cls.deterministic, bool) and dataclasses.is_dataclass(cls.Settings)
    for f in dataclasses.fields(cls.Settings):
        assert f.metadata.get("doc"), f"cost model {name}: setting {f.name} has no doc"
        check = f.metadata.get("check")
        assert check is None or check(f.default) is None, f"cost model {name}: the default of {f.name} fails its own check"
    values = INPUTS[name](tmp_path) if name in INPUTS else {}
    model = cls.from_settings(dataclasses.replace(cls.Settings(), **values), SeedTree(0))
    assert isinstance(model, protocols.CostModel)
    plan, params = _plan_and_params()
    from asyncevo.evaluators.trivial import TrivialEvaluator

    result = TrivialEvaluator().evaluate(EvalRequest(plan, params, 3, TASK, 0))
    durations = [model.duration(i, plan, result, 0.01) for i in range(3)]
    expected = [model.expected(i, plan, TASK) for i in range(3)]
    assert all(math.isfinite(d) and d > 0 for d in durations) and all(math.isfinite(e) and e >= 0 for e in expected)
    from asyncevo.config import config_from_dict

    section = config_from_dict({"cost": {"model": name, **({name: values} if values else {})}}).cost
    assert section.model_settings == dataclasses.replace(cls.Settings(), **values)
    _checks_its_own_settings(section.model_settings)
    from_config = cost_model(section, SeedTree(0))
    assert [from_config.expected(i, plan, TASK) for i in range(3)] == expected
    if cls.deterministic:
        assert [from_config.duration(i, plan, result, 0.5) for i in range(3)] == durations


@dataclass(frozen=True)
class _Waiting:
    """A job with exactly the QueuedJob attributes, nothing else."""

    eval_id: int
    robot_id: int
    t_ready: float
    expected_s: float


def check_dispatch_order(name: str, cls: Any, tmp_path: Path) -> None:
    """Built as ``cls(rng)``; reads only the QueuedJob attributes; every job popped once, in the same
    sequence for the same generator; re-timing a run under it reproduces the run's schedule exactly."""
    rng = np.random.default_rng(0)
    assert isinstance(cls(rng), protocols.DispatchOrder)
    jobs = [_Waiting(i, i % 3, float(i // 4), float((7 * i) % 5)) for i in range(12)]

    def drain(order: Any) -> list[int]:
        order.push_many(jobs[:7])
        popped = [order.pop().eval_id for _ in range(3)]
        order.push_many(jobs[7:])
        return popped + [order.pop().eval_id for _ in range(len(order))]

    first = drain(cls(np.random.default_rng(5)))
    assert sorted(first) == list(range(12)) and drain(cls(np.random.default_rng(5))) == first
    _retiming_reproduces_the_schedule(name, tmp_path)


def _retiming_reproduces_the_schedule(order: str, tmp_path: Path) -> None:
    """A short asynchronous study on 3 cores under ``order`` with the body cost model (durations and
    expected durations differ between bodies), then re-timed on its own cluster."""
    from asyncevo.config import config_from_dict
    from asyncevo.engine.queue import DISPATCH_ORDERS
    from asyncevo.retime import retime_run
    from asyncevo.runner import run

    config = config_from_dict({
        "seed": 5, "evolution": {"pool_size": 6, "n_sync": 1}, "learning": {"pop_size": 4, "budget": 12},
        "task": {"evaluator": "trivial"}, "cluster": {"cores": 3, "dispatch": order}, "cost": {"model": "body"},
        "stop": {"robots": 10},
    })
    run(config, tmp_path / "run", executor="inline")
    (schedule,), _ = retime_run(tmp_path / "run", [3])
    cols = ["eval_id", "robot_id", "core", "t_ready", "t_start", "t_end"]
    recorded = pl.concat([pl.read_parquet(tmp_path / "run" / f"{t}.parquet").select(cols) for t in ("evaluations", "unfinished")]).sort("eval_id")
    retimed = schedule.jobs.select(cols).sort("eval_id")
    assert recorded.height > 40
    if getattr(DISPATCH_ORDERS.load(order), "draws_among_waiting", False):
        # its pick depends on every waiting job, and the records do not hold the jobs still waiting
        # when the run stopped: exact until the first of them became ready (ids are given in time order)
        ids = recorded["eval_id"].to_list()
        missing = sorted(set(range(ids[-1])) - set(ids))
        ready = dict(zip(ids, recorded["t_ready"].to_list()))
        cutoff = ready[missing[0] - 1] if missing else ready[ids[-1]]  # ready times grow with the id
        recorded, retimed = (t.filter(pl.col("t_start") < cutoff) for t in (recorded, retimed))
        assert recorded.height > 40
    assert retimed.equals(recorded)


def _run_parts() -> dict[str, Any]:
    from asyncevo.report.run_report import RUN_PARTS

    return {f"{section}[{name}]": parts.load(name) for section, parts in RUN_PARTS.items() for name in parts}


def check_run_report_part(name: str, part: Any, tmp_path: Path) -> None:
    """A function of a RunView giving a figure (titled, captioned) or HTML."""
    from asyncevo.report.figures import ReportFigure
    from asyncevo.report.html import Html
    from asyncevo.report.inputs import Run
    from asyncevo.report.run_report import RunView
    from test_report_data import report_data

    made = part(RunView.of(Run(report_data().run_async)))
    assert isinstance(made, (ReportFigure, Html))
    if isinstance(made, ReportFigure):
        assert made.caption and made.fig.layout.title.text


def check_body_encoding(name: str, cls: Any, tmp_path: Path) -> None:
    """A random viable genome decodes to a plan within the body limits, survives its JSON form, and
    mutation and crossover give new genomes of the same encoding without changing their parents."""
    from asyncevo.body.encoding import random_viable_with

    enc = cls()
    rng = np.random.default_rng(11)
    a, plan, _ = random_viable_with(enc, rng)
    b, _, _ = random_viable_with(enc, rng)
    assert plan.viable and len(plan.organs) <= 8
    text = enc.to_json(a)
    assert enc.equal(enc.from_json(text), a) and enc.to_json(enc.from_json(text)) == text
    before = (enc.to_json(a), enc.to_json(b))
    for child in (enc.mutate(a, rng), enc.crossover(a, b, rng)):
        assert isinstance(child, enc.genome_type)
        enc.decode(child)
    assert (enc.to_json(a), enc.to_json(b)) == before


@dataclass(frozen=True)
class _Member:
    """A pool member with exactly the PoolMember attributes."""

    robot_id: int
    age: int
    fitness: float
    plan: Any


def _pool(size: int = 7) -> list[_Member]:
    from asyncevo.body import random_viable

    rng = np.random.default_rng(4)
    plans = [random_viable(rng)[1] for _ in range(size)]
    # equal fitness and equal ages among some members: the rules' tie orders matter
    return [_Member(10 + i, i % 3, [0.25, 0.5, 0.25, 0.75, 0.5, 0.25, 1.0][i % 7], plans[i]) for i in range(size)]


def _rule_study(setting: str, name: str, tmp_path: Path) -> None:
    """A short study with ``evolution.<setting> = name`` (trivial evaluator and learner): every update
    keeps the pool at P (the described sequence), nobody removed comes back, every child is viable."""
    from engine_helpers import run_trivial, small_config

    config = small_config(evolution={"pool_size": 5, "n_sync": 2, setting: name}, task={"evaluator": "trivial"}, stop={"robots": 15})
    _, outcome = run_trivial(config, tmp_path / "run", budget=6)
    pool = pl.read_parquet(tmp_path / "run" / "pool.parquet")
    removals = pl.read_parquet(tmp_path / "run" / "robots.parquet").filter(pl.col("removed_at").is_not_null())
    assert outcome.counts["pool_updates"] >= 3 and removals.height > 0
    assert (pool.group_by("update").len()["len"] == 5).all()
    for rid, gone in removals.select("robot_id", "removed_at").iter_rows():
        assert pool.filter((pl.col("robot_id") == rid) & (pl.col("time") > gone)).height == 0


def check_removal_rule(name: str, cls: Any, tmp_path: Path) -> None:
    """Built as ``cls(config, tree)``; orders every member once, the same way for the same tie keys;
    a short study under it keeps the pool at P."""
    from asyncevo.evolution.config import EvolutionConfig

    rule = cls(EvolutionConfig(), SeedTree(0))
    assert isinstance(rule, protocols.RemovalRule)
    pool = _pool()
    ties = np.random.default_rng(1).random(len(pool))
    order = list(rule.order(pool, ties))
    assert sorted(order) == list(range(len(pool))) and list(cls(EvolutionConfig(), SeedTree(0)).order(pool, ties)) == order
    _rule_study("removal", name, tmp_path)


def check_objective(name: str, cls: Any, tmp_path: Path) -> None:
    """Built as ``cls(config, tree)``; after ``update`` it ranks any contestants of the pool, each once,
    deterministically; a short study under it runs."""
    from asyncevo.evolution.config import EvolutionConfig

    pool = _pool()
    ranks = []
    for _ in range(2):
        objective = cls(EvolutionConfig(), SeedTree(0))
        assert isinstance(objective, protocols.Objective)
        objective.update(pool, ())
        contestants = [pool[i] for i in (5, 1, 3, 0)]
        ranked = objective.rank(contestants)
        assert sorted(m.robot_id for m in ranked) == sorted(m.robot_id for m in contestants)
        ranks.append([m.robot_id for m in ranked])
        objective.update(pool[:5], pool[5:])  # two left: it ranks what remains
        assert len(objective.rank(pool[:3])) == 3
    assert ranks[0] == ranks[1]
    _rule_study("objective", name, tmp_path)


def check_nonviable_rule(name: str, cls: Any, tmp_path: Path) -> None:
    """Built as ``cls(config, tree)``; always gives a viable child, a mating's own when the first is
    viable, the random genome when no mating ever is; a short study under it runs."""
    from types import SimpleNamespace

    from asyncevo.evolution.config import EvolutionConfig

    rule = cls(EvolutionConfig(), SeedTree(0))
    assert isinstance(rule, protocols.NonviableRule)
    viable, dead = SimpleNamespace(viable=True), SimpleNamespace(viable=False)
    random = lambda: ("random", viable, (-1, -1))  # noqa: E731
    assert rule.child(lambda: ("mated", viable, (1, 2)), random) == ("mated", viable, (1, 2))
    assert rule.child(lambda: ("mated", dead, (1, 2)), random) == ("random", viable, (-1, -1))
    _rule_study("nonviable", name, tmp_path)
def check_learner(name: str, make_factory: Any, tmp_path: Path) -> None:
    """Built from a config, per robot; asks and is told until done, recording what the engine reads:
    candidates with id, params, generation and restart; scores for the candidates it was told about;
    the best result among them; the same learner again for the same seed tree."""
    from asyncevo.body import random_viable
    from asyncevo.control import n_params
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.evolution import Robot
    from engine_helpers import small_config

    config = small_config(task={"evaluator": "trivial"}, learning={"learner": name, "budget": 12, "pop_size": 4})
    genome, plan, _ = random_viable(np.random.default_rng(2))

    def learn() -> list[tuple[int, list[float]]]:
        learner = make_factory(config)(Robot(0, genome, plan), None, SeedTree(4).child("learner", 0))
        assert isinstance(learner, protocols.Learner)
        asked: list[tuple[int, list[float]]] = []
        told: dict[int, float] = {}
        for _ in range(10_000):
            if learner.done:
                break
            candidates = learner.ask()
            assert candidates and all(isinstance(c, protocols.Candidate) for c in candidates)
            for c in candidates:
                assert np.asarray(c.params).shape == (n_params(*plan.controller_shape),) and c.generation >= 0 and c.restart >= 0
                result = TrivialEvaluator().evaluate(EvalRequest(plan, c.params, 7 + c.id, TASK, c.id))
                told[c.id] = float(result.fitness)
                asked.append((c.id, [float(x) for x in c.params]))
                for score in learner.tell(c.id, result):
                    assert isinstance(score, protocols.Score) and score.id in told
        assert learner.done and learner.stop_reason and learner.n_evals == len(asked)
        assert learner.best_id in told and learner.best_fitness == max(told.values())
        return asked

    assert learn() == learn()


def check_documented(name: str, entry: Any, tmp_path: Path) -> None:
    """The least a new registry's line can start with: every entry is a documented class or function."""
    assert callable(entry) and (entry.__doc__ or "").strip(), f"{name}: registered entries need a docstring"


# -- the table: one line per registry --------------------------------------------------------------
@dataclass(frozen=True)
class Contract:
    kind: str
    registry: str  # "module:NAME" of the registry (or of a function listing the entries)
    check: Callable[[str, Any, Path], None]  # (entry name, loaded entry, a temporary directory)

    def entries(self) -> dict[str, Any]:
        module, attr = self.registry.split(":")
        found = getattr(importlib.import_module(module), attr)
        return found() if callable(found) else {name: found.load(name) for name in found}


CONTRACTS = [
    Contract("evaluator", "asyncevo.evaluators:EVALUATORS", check_evaluator),
    Contract("executor", "asyncevo.executors:EXECUTORS", check_executor),
    Contract("cost model", "asyncevo.costs:COST_MODELS", check_cost_model),
    Contract("dispatch order", "asyncevo.engine.queue:DISPATCH_ORDERS", check_dispatch_order),
    Contract("run report part", "test_contracts:_run_parts", check_run_report_part),
    Contract("body encoding", "asyncevo.body.encoding:BODY_ENCODINGS", check_body_encoding),
    Contract("removal rule", "asyncevo.evolution.removal:REMOVAL_RULES", check_removal_rule),
    Contract("objective", "asyncevo.evolution.objective:OBJECTIVES", check_objective),
    Contract("non-viable rule", "asyncevo.evolution.nonviable:NONVIABLE_RULES", check_nonviable_rule),
    Contract("learner", "asyncevo.learning.learners:LEARNERS", check_learner),
]
SLOW = {("executor", "ray")}  # starting Ray takes tens of seconds: run with the slow tests


def _lazy(contract: Contract) -> dict[str, Any]:
    """Entry names without importing lazy entries (Ray, PyBullet load only when their test runs)."""
    module, attr = contract.registry.split(":")
    found = getattr(importlib.import_module(module), attr)
    return found() if callable(found) else dict(found)


PARAMS = [
    pytest.param(contract, name, id=f"{contract.kind}:{name}", marks=[pytest.mark.slow] if (contract.kind, name) in SLOW else [])
    for contract in CONTRACTS for name in _lazy(contract)
]


@pytest.mark.parametrize("contract,name", PARAMS)
def test_every_registered_plugin_keeps_its_contract(contract: Contract, name: str, tmp_path: Path):
    module, attr = contract.registry.split(":")
    found = getattr(importlib.import_module(module), attr)
    entry = found()[name] if callable(found) else found.load(name)
    if (contract.kind, name) == ("executor", "ray"):
        pytest.importorskip("ray")
    contract.check(name, entry, tmp_path)


def test_every_registry_has_a_contract():
    """Every ``NAME = Registry(...)`` of the package appears in CONTRACTS (add its line there)."""
    declared = set()
    for path in (ROOT / "asyncevo").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Call) and ast.unparse(node.value.func).endswith("Registry"):
                module = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
                declared.add(f"{module}:{ast.unparse(node.targets[0])}")
    # a registry is re-exported by its package: either place counts
    named = {c.registry for c in CONTRACTS} | {"asyncevo.costs.registry:COST_MODELS"}
    assert declared and declared <= named, f"registries without a contract line in CONTRACTS: {sorted(declared - named)}"


# -- learners: the protocol alone is enough ---------------------------------------------------------
@dataclass(frozen=True)
class _Cand:
    id: int
    params: np.ndarray
    generation: int
    restart: int


@dataclass(frozen=True)
class _Score:
    id: int
    novelty: float
    objective: float


class ProtocolOnlyLearner:
    """Random search with exactly the members of :class:`asyncevo.protocols.Learner`, no more."""

    def __init__(self, n_params: int, tree: SeedTree, budget: int = 8, population: int = 4) -> None:
        self._rng, self._n, self._budget, self._population = tree.rng("protocol-only"), n_params, budget, population
        self._open: dict[int, _Cand] = {}
        self._told: dict[int, EvalResult] = {}
        self._next = self._generation = 0
        self.n_evals, self.best_fitness, self.best_id = 0, 0.0, None
        self.best_params = self.best_descriptor = self.best_trajectory = None
        self.stop_reason: str | None = None

    @property
    def done(self) -> bool:
        return self.stop_reason is not None

    def ask(self) -> list[_Cand]:
        if self._open or self.done:
            return []
        cands = [_Cand(self._next + i, self._rng.uniform(-1, 1, self._n), self._generation, 0) for i in range(self._population)]
        self._next += len(cands)
        self._open = {c.id: c for c in cands}
        return cands

    def tell(self, candidate_id: int, result: EvalResult) -> tuple[_Score, ...]:
        self._told[candidate_id] = result
        if len(self._told) < len(self._open):
            return ()
        scores = tuple(_Score(cid, 0.0, float(self._told[cid].fitness)) for cid in sorted(self._open))
        for cid in sorted(self._open):
            res = self._told[cid]
            if self.best_id is None or res.fitness > self.best_fitness:
                self.best_fitness, self.best_id, self.best_params = float(res.fitness), cid, self._open[cid].params
                self.best_descriptor, self.best_trajectory = res.descriptor, res.trajectory
        self.n_evals += len(self._open)
        self._open, self._told, self._generation = {}, {}, self._generation + 1
        if self.n_evals >= self._budget:
            self.stop_reason = "budget"
        return scores


def test_a_learner_with_only_the_protocol_runs_and_is_recorded(tmp_path):
    from asyncevo.config import to_toml
    from asyncevo.control import n_params
    from asyncevo.engine import Engine
    from asyncevo.runner import engine_parts
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.executors.inline import InlineExecutor
    from asyncevo.record import RunStore
    from engine_helpers import small_config

    def make(robot, start, tree):
        return ProtocolOnlyLearner(n_params(*robot.plan.controller_shape), tree)

    assert isinstance(ProtocolOnlyLearner(4, SeedTree(0)), protocols.Learner)
    config = small_config(task={"evaluator": "trivial"}, stop={"robots": 8})
    store = RunStore(tmp_path / "run")
    store.create(to_toml(config.to_dict()), seed=config.seed, deterministic=True)
    with InlineExecutor(TrivialEvaluator) as executor:
        outcome = Engine(config, engine_parts(config, executor, store, learner_factory=make)).run()
    store.finalize(outcome.status, outcome.counts)
    evaluations = pl.read_parquet(tmp_path / "run" / "evaluations.parquet")
    robots = pl.read_parquet(tmp_path / "run" / "robots.parquet")
    assert outcome.counts["robots_finished"] >= 8
    assert evaluations.filter(pl.col("objective").is_null()).height <= 8 * 4  # only generations cut by the stop
    scored = evaluations.filter(pl.col("objective").is_not_null())
    assert scored.height > 0 and (scored["objective"] == scored["fitness"]).all()
    assert set(evaluations["generation"].unique().to_list()) == {0, 1} and (evaluations["restart"] == 0).all()
    assert (robots.filter(pl.col("learn_end").is_not_null())["stop_reason"] == "budget").all()


def test_the_starting_check_of_a_new_registry_rejects_undocumented_entries():
    class Bare:
        pass

    check_documented("documented", ProtocolOnlyLearner, Path("."))
    with pytest.raises(AssertionError, match="need a docstring"):
        check_documented("bare", Bare, Path("."))
