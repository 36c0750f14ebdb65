"""The top-level Python API: asyncevo.run / load / sweep, one override type, one default executor."""

from __future__ import annotations

import dataclasses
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
    assert config_of(a, seed=4).seed == 4 and config_of(a) == a  # checked again, the same config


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


# -- hostile or careless arguments: one UserError naming the argument, nothing created ----------------
@pytest.mark.parametrize("out", [None, 123, "", "  "])
def test_an_out_that_is_not_a_path_is_refused(scenario, tmp_path, out):
    with pytest.raises(UserError, match=r"^out=.*(expected a path|an empty path)"):
        asyncevo.run(scenario, out)
    with pytest.raises(UserError, match=r"^out=.*(expected a path|an empty path)"):
        asyncevo.sweep(scenario, out, progress=False)


@pytest.mark.parametrize("path", [None, 123])
def test_load_of_what_is_not_a_path_is_refused(path):
    with pytest.raises(UserError, match="path=.*expected a path"):
        asyncevo.load(path)


@pytest.mark.parametrize("workers", [0, "2", 2.5, True])
def test_workers_of_the_wrong_kind_are_refused_not_taken_as_a_default(scenario, tmp_path, workers):
    with pytest.raises(UserError, match=re.escape(f"workers={workers!r}: expected a whole number of at least 1")):
        asyncevo.run(scenario, tmp_path / "r", workers=workers)
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("progress", ["yes", "no", 1, None])
def test_progress_must_be_a_bool(scenario, tmp_path, progress):
    with pytest.raises(UserError, match=re.escape(f"progress={progress!r}: expected True or False")):
        asyncevo.run(scenario, tmp_path / "r", progress=progress)
    with pytest.raises(UserError, match="progress="):
        asyncevo.sweep(scenario, tmp_path / "s", progress=progress)
    assert not (tmp_path / "r").exists() and not (tmp_path / "s").exists()


@pytest.mark.parametrize("jobs", [0, "2", 2.5])
def test_jobs_of_the_wrong_kind_are_refused(scenario, tmp_path, jobs):
    with pytest.raises(UserError, match=re.escape(f"jobs={jobs!r}: expected a whole number")):
        asyncevo.sweep(scenario, tmp_path / "s", jobs=jobs, progress=False)


def test_numpy_integers_are_taken_as_the_integers_they_hold(scenario, tmp_path):
    np = pytest.importorskip("numpy")
    run = asyncevo.run(scenario, tmp_path / "r", seed=np.int64(5), executor="inline", workers=np.int64(1),
                       **{"stop.robots": np.int64(10)}, learning__budget=np.int32(10))
    assert run.config.seed == 5 and run.config.stop.robots == 10 and run.manifest["workers"] == 1
    assert type(run.config.seed) is int


def test_an_override_given_twice_under_two_spellings_is_refused(scenario, tmp_path):
    with pytest.raises(UserError, match="stop.robots given twice"):
        asyncevo.run(scenario, tmp_path / "r", stop__robots=10, **{"stop.robots": 11})
    with pytest.raises(UserError, match="stop.robots given twice"):
        asyncevo.sweep(scenario, tmp_path / "s", progress=False, stop__robots=10, **{"stop.robots": 11})
    assert not (tmp_path / "r").exists() and not (tmp_path / "s").exists()


@pytest.mark.parametrize("seeds", [[True], [1.5], ["x"], 3])
def test_sweep_seeds_that_are_not_seeds_are_refused_not_rounded(scenario, tmp_path, seeds):
    with pytest.raises(UserError, match="seed"):
        asyncevo.sweep(scenario, tmp_path / "s", seeds=seeds, progress=False)
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("values", [1, "1,8", None])
def test_a_grid_axis_that_is_not_a_list_is_refused(scenario, tmp_path, values):
    with pytest.raises(UserError, match=r"grid\['evolution.n_sync'\]=.*expected a list of values"):
        asyncevo.sweep(scenario, tmp_path / "s", grid={"evolution.n_sync": values}, progress=False)


def test_a_design_that_cannot_answer_its_question_warns_in_python(scenario, tmp_path):
    from asyncevo.design import DesignWarning, warning_lines

    # stop.robots at most P: every run ends in the pool's start-up, where N plays no part
    with pytest.warns(DesignWarning, match="start-up") as seen:
        run = asyncevo.run(scenario, tmp_path / "r", executor="inline", **{"stop.robots": 8, "evolution.pool_size": 8})
    assert [str(w.message) for w in seen if w.category is DesignWarning] == warning_lines(run.config)
    assert seen[0].filename == __file__  # attributed to the caller's line, as a notebook shows it
    with pytest.warns(DesignWarning, match="fewer than 4"):  # two seeds per group: no test can reach p < 0.05
        asyncevo.sweep(scenario, tmp_path / "s", grid={"evolution.n_sync": [1, 4]}, seeds="1-2", progress=False,
                       **{"stop.robots": 9, "evolution.pool_size": 4})


def test_a_design_that_can_answer_it_runs_without_a_warning(scenario, tmp_path):
    import warnings

    from asyncevo.design import DesignWarning

    with warnings.catch_warnings():
        warnings.simplefilter("error", DesignWarning)
        asyncevo.run(scenario, tmp_path / "r", executor="inline", **{"stop.robots": 24, "evolution.pool_size": 4})


@pytest.mark.parametrize("change, message", [
    (lambda c: dataclasses.replace(c, evolution=dataclasses.replace(c.evolution, pool_size=-2)), "evolution.pool_size = -2 must be >= 1"),
    (lambda c: dataclasses.replace(c, cluster=dataclasses.replace(c.cluster, cores=0)), "cluster.cores"),
])
def test_a_run_config_changed_by_hand_is_checked_before_anything_is_written(scenario, tmp_path, change, message):
    from asyncevo.config import load_config

    bad = change(load_config(scenario))
    with pytest.raises(UserError, match=re.escape(message)):
        asyncevo.run(bad, tmp_path / "r")
    assert not (tmp_path / "r").exists()
    good = load_config(scenario)
    assert config_of(good) == good
