"""Each plug-in's settings in its own table ([cost.body], [cost.trace], [task.pybullet]), the plug-ins'
own checks before a run, and run directories recorded in the flat layout before (tests/data/flat_layout)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import polars as pl
import pytest

from asyncevo.config import config_from_dict, load_config, to_toml
from asyncevo.config_tables import check_plugins
from asyncevo.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
FLAT = Path(__file__).resolve().parent / "data" / "flat_layout"
TABLES = ("evaluations", "robots", "pool", "trajectories", "unfinished")


def test_set_reaches_a_plugin_table_and_config_toml_carries_only_the_chosen_tables(tmp_path: Path) -> None:
    config = load_config(ROOT / "scenarios" / "quickstart.toml", sets=["cost.body.setup_s=0.03", "task.pybullet.solver_iterations=20"])
    assert config.cost.model_settings.setup_s == 0.03 and config.task.evaluator_settings.solver_iterations == 20
    data = tomllib.loads(to_toml(config.to_dict()))
    assert data["cost"] == {"model": "body", "body": dict(data["cost"]["body"], setup_s=0.03)} and len(data["cost"]["body"]) == 6
    assert data["task"]["pybullet"] == {"time_step": 0.025, "solver_iterations": 20}
    assert config_from_dict(data) == config  # the written config reads back as the same config
    kinematic = config_from_dict({"task": {"evaluator": "kinematic"}, "cost": {"model": "measured"}}).to_dict()
    assert "pybullet" not in kinematic["task"] and kinematic["cost"] == {"model": "measured"}  # no settings, no table


def test_the_table_of_a_plugin_not_chosen_is_checked_then_ignored() -> None:
    kept = {"cost": {"model": "body", "lognormal": {"mean_s": 2.0}, "fixed": {"duration_s": 3.0}}}
    config = config_from_dict(kept)
    assert config == config_from_dict({}) and set(config.to_dict()["cost"]) == {"model", "body"}
    assert config_from_dict({**kept, "cost": {**kept["cost"], "model": "fixed"}}).cost.model_settings.duration_s == 3.0
    with pytest.raises(UserError, match=r"config key cost.lognormal.sigma = -1.0 must be between 0 and 5"):
        config_from_dict({"cost": {"model": "body", "lognormal": {"sigma": -1}}})
    with pytest.raises(UserError, match=r"unknown config key cost.lognormal.mean; known keys in \[cost.lognormal\]: mean_s, sigma"):
        config_from_dict({"cost": {"lognormal": {"mean": 2.0}}})
    with pytest.raises(UserError, match=r"unknown config key cost.measured.x; known keys in \[cost.measured\]: none"):
        config_from_dict({"cost": {"measured": {"x": 1}}})


def test_a_table_of_no_plugin_and_a_key_of_the_flat_layout_are_one_line_errors() -> None:
    with pytest.raises(UserError, match=r"unknown config table \[cost.bdy\]; .*\[cost.body\], \[cost.sim_time\]"):
        config_from_dict({"cost": {"bdy": {"setup_s": 1.0}}})
    with pytest.raises(UserError, match=r"unknown config key cost.mean_s; it is now cost.lognormal.mean_s .*\[cost.lognormal\]"):
        config_from_dict({"cost": {"model": "lognormal", "mean_s": 2.0}})
    with pytest.raises(UserError, match=r"config key cost.trace must be a \[cost.trace\] table .*it is now cost.trace.path"):
        config_from_dict({"cost": {"model": "trace", "trace": "times.csv"}})
    with pytest.raises(UserError, match=r"unknown config key task.pybullet.gravity; known keys in \[task.pybullet\]: time_step, solver_iterations"):
        config_from_dict({"task": {"pybullet": {"gravity": 9.8}}})


def test_each_chosen_plugin_checks_its_own_settings_before_a_run(tmp_path: Path) -> None:
    trace = config_from_dict({"cost": {"model": "trace"}})  # a config may be read without its input...
    with pytest.raises(UserError, match=r"needs cost.trace.path = 'path/to/times.csv'"):
        check_plugins(trace)  # ...but a run does not start without it
    with pytest.raises(UserError, match=r"cost.trace.path = '.*none.csv': no such file"):
        check_plugins(config_from_dict({"cost": {"model": "trace", "trace": {"path": str(tmp_path / "none.csv")}}}))
    (tmp_path / "empty.csv").write_text("eval,id,start_us,end_us\n")
    with pytest.raises(UserError, match="the trace holds no evaluation"):
        check_plugins(config_from_dict({"cost": {"model": "trace", "trace": {"path": str(tmp_path / "empty.csv")}}}))
    with pytest.raises(UserError, match=r"task.pybullet.time_step = 0.03: task.control_period = 0.1 s must be a whole number of physics steps"):
        check_plugins(config_from_dict({"task": {"pybullet": {"time_step": 0.03}}}))
    check_plugins(config_from_dict({"task": {"pybullet": {"time_step": 0.05}}}))
    check_plugins(config_from_dict({"task": {"evaluator": "kinematic", "pybullet": {"time_step": 0.03}}}))  # not chosen: not checked


def test_a_bad_physics_step_stops_the_run_before_it_starts_in_one_line(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "asyncevo", "run", str(ROOT / "scenarios" / "quickstart.toml"), "--out", str(out),
                           "--quiet", "--set", "task.pybullet.time_step=0.03"], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.strip().count("\n") == 0 and "task.pybullet.time_step = 0.03" in proc.stderr
    assert not out.exists()


def test_the_evaluator_gets_its_settings_from_the_config() -> None:
    from asyncevo.evaluators.pybullet_settings import PhysicsSettings
    from asyncevo.runner import evaluator_factory

    config = config_from_dict({"task": {"pybullet": {"time_step": 0.05, "solver_iterations": 4}}})
    evaluator = evaluator_factory(config)()
    assert evaluator.physics == PhysicsSettings(time_step=0.05, solver_iterations=4)
    assert evaluator_factory(config_from_dict({}))().physics == PhysicsSettings()  # the defaults: today's values


# -- run directories recorded in the flat layout ----------------------------------------------------
def _copy(name: str, tmp_path: Path) -> Path:
    out = tmp_path / name
    shutil.copytree(FLAT / name, out)
    return out


def test_a_flat_layout_run_reads_as_the_run_it_was(tmp_path: Path) -> None:
    from asyncevo.profiles import current_layout, recorded_config
    from asyncevo.record.rundir import RunDir

    for name, model, settings in (("complete", "body", {"setup_s": 0.027}), ("interrupted", "lognormal", {"mean_s": 1.5, "sigma": 0.4})):
        recorded = RunDir(FLAT / name)
        flat = tomllib.loads(recorded.config_text)
        assert len(flat["cost"]) == 13  # model + every model's keys, as main wrote them
        assert set(recorded.raw_config["cost"]) == {"model", model}  # in today's layout, the others dropped
        assert recorded.raw_config["cost"][model].items() >= settings.items()
        assert recorded.config.cost.model == model and current_layout(recorded.raw_config) == recorded.raw_config
        new = dict(flat, cost={"model": model, model: recorded.raw_config["cost"][model]})
        assert recorded.config == config_from_dict(recorded_config(new))  # both recorded before later defaults (RECORDED_BEFORE)


def test_a_flat_layout_run_verifies(tmp_path: Path) -> None:
    run = _copy("complete", tmp_path)
    proc = subprocess.run([sys.executable, "-m", "asyncevo", "replay", str(run), "--verify", "--recompute", "10"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (run / "config.toml").read_bytes() == (FLAT / "complete" / "config.toml").read_bytes()


def test_a_flat_layout_run_resumes_to_the_records_of_an_uninterrupted_run(tmp_path: Path) -> None:
    from asyncevo.record.rundir import RunDir
    from asyncevo.runner import resume, run

    old = _copy("interrupted", tmp_path)
    counts = resume(old)
    assert counts["replayed"] > 0 and RunDir(old).complete
    assert (old / "config.toml").read_bytes() == (FLAT / "interrupted" / "config.toml").read_bytes()  # never rewritten
    fresh = tmp_path / "fresh"
    run(RunDir(old).config, fresh)
    for table in TABLES:
        assert pl.read_parquet(old / f"{table}.parquet").equals(pl.read_parquet(fresh / f"{table}.parquet")), table
    # running the same config into the old directory finds the run there (it is complete: left as it is)
    assert run(RunDir(old).config, old)["already_complete"]


def test_a_sweep_checks_every_points_plugins_before_any_run_starts(tmp_path: Path) -> None:
    from asyncevo.sweep import Sweep
    from engine_helpers import small_config

    base = tomllib.loads(to_toml(small_config(task={"evaluator": "trivial"}).to_dict()))
    sweep = Sweep(base=base, seeds=[1], grid={"cost.model": ["lognormal", "trace"]})
    with pytest.raises(UserError, match="needs cost.trace.path"):
        sweep.run(tmp_path / "sweep", progress=False)
    assert not any((tmp_path / "sweep").glob("*/manifest.json"))


def test_a_section_built_in_code_holds_the_settings_of_the_plugin_it_names() -> None:
    from asyncevo.costs import CostConfig
    from asyncevo.costs.simple import FixedSettings, LognormalSettings

    assert CostConfig(model="fixed").model_settings == FixedSettings()
    with pytest.raises(TypeError, match="model_settings must be FixedSettings for model = 'fixed', not LognormalSettings"):
        CostConfig(model="fixed", model_settings=LognormalSettings())


def test_reports_compare_runs_of_both_layouts_key_by_key(tmp_path: Path) -> None:
    from asyncevo.record.rundir import RunDir
    from asyncevo.report.inputs import Run, differing_keys
    from asyncevo.runner import run

    fresh = tmp_path / "fresh"
    run(RunDir(FLAT / "complete").config, fresh)  # today's layout, the same config
    assert differing_keys([Run(FLAT / "complete"), Run(fresh)]) == []
    # another cost model: its key tells the runs apart, not every key of the two models' tables
    assert differing_keys([Run(FLAT / "complete"), Run(FLAT / "interrupted")]) == ["cost.model", "stop.robots"]
