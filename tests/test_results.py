"""Run and Study: results read through RunDir; refused cleanly when they are not results."""

from __future__ import annotations

import json

import pytest

import asyncevo

from asyncevo.errors import UserError
from asyncevo.results import Run, Study, open_results
from asyncevo.runner import run as run_study
from asyncevo.config import config_from_dict, parse_toml
from engine_helpers import trivial_toml


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    out = tmp_path_factory.mktemp("res") / "run"
    run_study(config_from_dict(parse_toml(trivial_toml(10), out)), out)
    return out


def test_a_run_reads_its_tables_figures_and_report(done, tmp_path):
    run = Run(done)
    assert run.robots.height >= 10 and run.trajectories.height > 0
    assert "complete" in repr(run)
    paths = run.figures(tmp_path / "figs")
    assert {p.stem for p in paths} >= {"pool-fitness", "gantt"}
    assert run.report(tmp_path / "r.html").stat().st_size > 0


def test_an_interrupted_run_nobody_writes_is_refused_with_the_resume_command(done, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(done, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["status"] = "running"
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(UserError, match="asyncevo resume"):
        Run(copy)


def test_what_is_not_results_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="not a sweep directory"):
        Study(tmp_path)
    with pytest.raises(UserError, match="not a run directory"):
        open_results(tmp_path)


# -- hostile or careless arguments to Run and Study ------------------------------------------------
@pytest.mark.parametrize("bad", [None, 123])
def test_paths_of_the_wrong_type_are_user_errors(done, tmp_path, bad):
    run = Run(done)
    calls = [lambda: Run(bad), lambda: Study(bad), lambda: open_results(bad), lambda: run.figures(bad)]
    if bad is not None:  # report(None) is the default place
        calls.append(lambda: run.report(bad))
    for call in calls:
        with pytest.raises(UserError, match="expected a path"):
            call()


def test_a_report_inside_a_file_is_refused(done, tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(UserError, match="is a file, not a directory"):
        Run(done).report(tmp_path / "f" / "r.html")


def test_formats_that_are_not_names_are_refused(done, tmp_path):
    with pytest.raises(UserError, match="give format names"):
        Run(done).figures(tmp_path / "figs", formats=5)
    with pytest.raises(UserError, match="give format names"):
        Run(done).figures(tmp_path / "figs", formats=[1])


def test_a_damaged_wall_clock_is_a_user_error_and_a_missing_one_is_none(done, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(done, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    (copy / "manifest.json").write_text(json.dumps({**manifest, "wall_clock_s": "x"}))
    with pytest.raises(UserError, match="wall_clock_s = \"x\" is not a JSON number"):
        Run(copy).summary()
    manifest.pop("wall_clock_s")
    (copy / "manifest.json").write_text(json.dumps(manifest))
    assert Run(copy).summary()["real_time_s"] is None  # not recorded: not 0.0 s


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    import asyncevo

    base = tmp_path_factory.mktemp("study")
    (base / "cfg.toml").write_text(trivial_toml(12))
    return asyncevo.sweep(base / "cfg.toml", base / "s", grid={"evolution.n_sync": [1, 8]}, seeds="1-2",
                          progress=False, **{"stop.robots": 9})


@pytest.mark.parametrize("targets", [[], [2.0], [-1], [float("nan")], ["a"], [True], 0.3])
def test_targets_that_are_no_fitness_values_are_refused(study, targets):
    with pytest.raises(UserError, match="targets"):
        study.answer_table(targets)


def test_no_answer_is_a_user_error_not_an_empty_table(study):
    assert study.answer_table([0.0]).height >= 1
    assert study.answer_table((0.0,)).height >= 1
    with pytest.raises(UserError, match="no answer table.*give targets"):
        study.answer_table()  # no target in the sweep and none derivable from these tiny runs


def test_an_unknown_table_and_a_damaged_summary_are_user_errors(done, tmp_path):
    with pytest.raises(UserError, match="unknown run table 'nope'; the tables are evaluations"):
        Run(done).table("nope")
    (tmp_path / "summary.parquet").write_bytes(b"junk")
    with pytest.raises(UserError, match="not a readable parquet file"):
        open_results(tmp_path)  # refused when opened, not later by repr() in a notebook


def test_a_robots_body_and_its_picture_from_python(done):
    import plotly.graph_objects as go

    from asyncevo.body.encoding import plan_from_json

    run = asyncevo.load(done)
    row = run.robots.row(0, named=True)
    plan = run.body(row["robot_id"])
    evolution = run.config.evolution
    again = plan_from_json(row["genome"], evolution.body_encoding, evolution.cppn_sums)
    assert (plan.voxels == again.voxels).all() and plan.organs == again.organs
    fig = run.body_figure(row["robot_id"])
    assert isinstance(fig, go.Figure) and f"robot {row['robot_id']}" in fig.layout.title.text
    last = int(run.robots["robot_id"].max())
    with pytest.raises(UserError, match=f"robot {last + 1}: no such robot_id .*its robots: 0..{last}"):
        run.body(last + 1)
    with pytest.raises(UserError, match="robot '3': a robot_id is an integer"):
        run.body_figure("3")
