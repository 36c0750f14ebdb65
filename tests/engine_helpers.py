"""Shared helpers for engine tests: small configs and runs with the trivial evaluator and learner."""

from __future__ import annotations

from pathlib import Path

import polars as pl

from asyncevo.config import config_from_dict
from asyncevo.engine import Engine
from asyncevo.runner import engine_parts
from asyncevo.executors.inline import InlineExecutor
from asyncevo.executors.process import ProcessExecutor
from asyncevo.evaluators.trivial import TrivialEvaluator
from asyncevo.learning.trivial import trivial_factory
from asyncevo.record import RunStore
from asyncevo.config import to_toml

TABLES = ("evaluations", "robots", "pool", "trajectories")


def small_config(**sections):
    data = {
        "seed": 3,
        "evolution": {"pool_size": 6, "n_sync": 1},
        "task": {"evaluator": "kinematic"},
        "cluster": {"cores": 4},
        "cost": {"model": "lognormal", "lognormal": {"mean_s": 1.0, "sigma": 0.5}},
        "stop": {"robots": 18},
    }
    for key, value in sections.items():
        data.setdefault(key, {})
        if isinstance(value, dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return config_from_dict(data)


def run_trivial(config, out: Path | None, executor: str = "inline", workers: int = 1, budget: int = 30):
    store = None
    if out is not None:
        store = RunStore(out)
        store.create(to_toml(config.to_dict()), seed=config.seed, deterministic=True)
    ex = InlineExecutor(TrivialEvaluator) if executor == "inline" else ProcessExecutor(TrivialEvaluator, workers)
    with ex:
        engine = Engine(config, engine_parts(config, ex, store, learner_factory=trivial_factory(budget=budget)))
        outcome = engine.run()
    if store is not None:
        store.finalize(outcome.status, outcome.counts)
    return engine, outcome


def tables(run_dir: Path) -> dict[str, pl.DataFrame]:
    return {t: pl.read_parquet(run_dir / f"{t}.parquet") for t in TABLES}


def trivial_toml(robots: int) -> str:
    """A small scenario on the trivial evaluator (NIP-ES learners, a virtual cluster of 4 cores)."""
    return f"""seed = 1
[evolution]
pool_size = 8
n_sync = 1
[learning]
pop_size = 6
budget = 12
[task]
evaluator = "trivial"
[cluster]
cores = 4
[cost]
model = "lognormal"
[stop]
robots = {robots}
"""
