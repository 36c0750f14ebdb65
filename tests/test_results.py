"""Run and Study: results read through RunDir; refused cleanly when they are not results."""

from __future__ import annotations

import json

import pytest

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
