"""The top-level Python API: asyncevo.run / load / sweep, one override type, one default executor."""

from __future__ import annotations

import re
from pathlib import Path

import polars as pl
import pytest

import asyncevo
from asyncevo.api import config_of, dotted
from asyncevo.errors import UserError
from asyncevo.executor_choice import DEFAULT_EXECUTOR
from engine_helpers import trivial_toml


@pytest.fixture
def scenario(tmp_path: Path) -> Path:
    path = tmp_path / "cfg.toml"
    path.write_text(trivial_toml(12))
    return path


def test_run_returns_a_run_with_every_table_and_the_curves(scenario, tmp_path):
    run = asyncevo.run(scenario, tmp_path / "r", **{"stop.robots": 10}, learning__budget=10)
    assert isinstance(run, asyncevo.Run) and run.complete and run.in_progress_at is None
    assert run.config.stop.robots == 10 and run.config.learning["budget"] == 10
    assert run.manifest["executor"] == "inline"  # auto on the trivial evaluator
    for table in ("evaluations", "robots", "pool", "trajectories", "unfinished"):
        assert isinstance(getattr(run, table), pl.DataFrame)
    curves = run.pool_stats()
    assert curves.height == run.pool["update"].n_unique() and "mean_fitness" in curves.columns
    assert run.summary()["robots"] == 10
    assert asyncevo.load(tmp_path / "r").evaluations.equals(run.evaluations)


def test_the_same_override_given_three_ways_makes_the_same_config(scenario):
    a = config_of(scenario, {"learning.budget": 9, "cluster.cores": 2})
    b = config_of(scenario, dotted({"learning__budget": 9, "cluster__cores": 2}))
    from asyncevo.config import load_config

    c = load_config(scenario, sets=["learning.budget=9", "cluster.cores=2"])
    d = load_config(scenario, sets={"learning.budget": 9, "cluster.cores": 2})
    assert a == b == c == d
    assert config_of(a, seed=4).seed == 4 and config_of(a) is a


def test_a_bad_override_is_a_user_error(scenario, tmp_path):
    with pytest.raises(UserError, match="cluster.cores"):
        asyncevo.run(scenario, tmp_path / "r", **{"cluster.cores": 0})
    with pytest.raises(UserError, match="seed"):
        asyncevo.run(scenario, tmp_path / "r", seed=-1)
    assert not (tmp_path / "r").exists()


def test_the_api_and_the_cli_share_one_default_executor():
    import inspect

    from asyncevo.cli import build_parser

    assert inspect.signature(asyncevo.run).parameters["executor"].default == DEFAULT_EXECUTOR
    assert build_parser().parse_args(["run", "x.toml"]).executor == DEFAULT_EXECUTOR


def test_sweep_returns_a_study_with_runs_answer_table_and_figures(scenario, tmp_path):
    study = asyncevo.sweep(scenario, tmp_path / "s", grid={"evolution.n_sync": [1, 8]}, seeds="1-2", progress=False,
                           **{"stop.robots": 9})
    assert isinstance(study, asyncevo.Study) and study.summary.height == 4
    runs = study.runs()
    assert len(runs) == 4 and all(r.config.stop.robots == 9 for r in runs.values())
    table = study.variant_table()
    assert table.height == 2 and table["runs"].to_list() == [2, 2]
    answer = study.answer_table([0.0])  # a target every run reaches at its first update
    assert answer.height >= 1 and set(answer["best_n"].to_list()) <= {1, 8} and answer["runs"].to_list()[0] == 4
    assert isinstance(asyncevo.load(tmp_path / "s"), asyncevo.Study)
    paths = study.figures(tmp_path / "figs")
    assert paths and all(p.is_file() and p.suffix == ".html" for p in paths)
    assert (tmp_path / "figs" / "plotly.min.js").is_file()
    assert study.report().is_file()


def test_workers_with_the_inline_executor_are_refused_not_ignored(scenario, tmp_path):
    with pytest.raises(UserError, match="2 workers with the inline executor"):
        asyncevo.run(scenario, tmp_path / "r", executor="inline", workers=2)
    assert not (tmp_path / "r").exists()
    run = asyncevo.run(scenario, tmp_path / "one", executor="inline", workers=1, **{"stop.robots": 10}, learning__budget=10)
    assert run.complete and run.manifest["workers"] == 1


def test_a_seed_past_64_bits_is_refused(scenario, tmp_path):
    with pytest.raises(UserError, match=re.escape("a seed must be a non-negative integer, at most 2**63 - 1 = 9223372036854775807")):
        asyncevo.run(scenario, tmp_path / "r", seed=2**64)
