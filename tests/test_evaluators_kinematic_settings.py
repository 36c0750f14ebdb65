"""The kinematic evaluator's [task.kinematic] table: the arithmetic reaches the kernel, a run recorded
before the table existed reads (and verifies) as the numpy arithmetic it ran with, a fast run resumes."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import polars as pl
import pytest

from asyncevo.config import config_from_dict, load_config, to_toml
from asyncevo.evaluators import EvalRequest, evaluator_for
from asyncevo.evaluators.kinematic_settings import ARITHMETICS, KinematicSettings
from asyncevo.task import examples

ROOT = Path(__file__).resolve().parents[1]
TABLES = ("evaluations", "robots", "pool", "trajectories", "unfinished")
SMALL = {"seed": 5, "name": "kinematic-arithmetic", "evolution": {"pool_size": 4, "n_sync": 1},
         "learning": {"pop_size": 4, "budget": 8}, "task": {"evaluator": "kinematic", "duration": 12.0},
         "cluster": {"cores": 3}, "stop": {"robots": 8}}


def _config(arithmetic: str | None) -> dict:
    task = dict(SMALL["task"]) if arithmetic is None else dict(SMALL["task"], kinematic={"arithmetic": arithmetic})
    return dict(SMALL, task=task)


def _rewrite_config(run_dir: Path, text: str) -> None:
    """Replace a run's config.toml (and its hash in the manifest, as if the run had been recorded so)."""
    (run_dir / "config.toml").write_text(text)
    manifest = json.loads((run_dir / "manifest.json").read_text())
    manifest["config_hash"] = hashlib.sha256(text.encode("utf-8")).hexdigest()
    (run_dir / "manifest.json").write_text(json.dumps(manifest))


def test_the_table_reaches_the_evaluator_and_config_toml_carries_it() -> None:
    config = load_config(ROOT / "scenarios" / "quickstart.toml", sets=["task.evaluator=kinematic", "task.kinematic.arithmetic=numpy"])
    assert config.task.evaluator_settings == KinematicSettings(arithmetic="numpy")
    data = tomllib.loads(to_toml(config.to_dict()))
    assert data["task"]["kinematic"] == {"arithmetic": "numpy"} and "pybullet" not in data["task"]
    assert evaluator_for("kinematic", config.task.evaluator_settings).settings.arithmetic == "numpy"
    assert set(ARITHMETICS) == {"fast", "numpy"} and KinematicSettings().arithmetic == "fast"
    plan = examples.two_wheeler()
    req = EvalRequest(plan, examples.constant_output_params(plan, [1, -1]), seed=0)
    results = {a: evaluator_for("kinematic", KinematicSettings(a)).evaluate(req) for a in ARITHMETICS}
    assert not (results["fast"].trajectory == results["numpy"].trajectory).all()  # two arithmetics, two versions
    assert abs(results["fast"].trajectory - results["numpy"].trajectory).max() < 1e-6  # of one model


def test_a_bad_arithmetic_is_a_one_line_error(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "asyncevo", "run", str(ROOT / "scenarios" / "quickstart.toml"), "--out",
                           str(tmp_path / "run"), "--set", "task.evaluator=kinematic", "--set", "task.kinematic.arithmetic=exact"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "task.kinematic.arithmetic" in proc.stderr and "numpy" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_a_run_recorded_before_the_table_verifies_as_the_numpy_arithmetic(tmp_path: Path) -> None:
    from asyncevo.record.rundir import RunDir
    from asyncevo.runner import run

    out = tmp_path / "old"
    run(config_from_dict(_config("numpy")), out, executor="inline")
    _strip_table(out)
    assert RunDir(out).config.task.evaluator_settings.arithmetic == "numpy"
    proc = subprocess.run([sys.executable, "-m", "asyncevo", "verify", str(out), "--recompute", "all"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def _strip_table(run_dir: Path) -> None:
    """Write a numpy run's config.toml as it was before [task.kinematic] existed."""
    text = (run_dir / "config.toml").read_text()
    assert '[task.kinematic]\narithmetic = "numpy"\n' in text
    _rewrite_config(run_dir, text.replace('[task.kinematic]\narithmetic = "numpy"\n', ""))


def _differ(a: Path, b: Path) -> list[str]:
    return [t for t in TABLES if not pl.read_parquet(a / f"{t}.parquet").equals(pl.read_parquet(b / f"{t}.parquet"))]


@pytest.mark.parametrize("arithmetic", ["fast", "numpy"])
def test_an_interrupted_run_resumes_to_the_records_of_an_uninterrupted_one(tmp_path: Path, monkeypatch, arithmetic: str) -> None:
    # "numpy": a run recorded before the table existed (stripped before the resume) goes on with numpy's
    # arithmetic; the two arithmetics' records differ, so reading the other one would be caught here
    from asyncevo.evaluators.kinematic import KinematicEvaluator
    from asyncevo.record.rundir import RunDir
    from asyncevo.runner import resume, run

    fresh = {a: tmp_path / f"fresh-{a}" for a in ARITHMETICS}
    for a, out in fresh.items():
        run(config_from_dict(_config(a)), out, executor="inline")
    assert "trajectories" in _differ(fresh["fast"], fresh["numpy"])
    calls = {"n": 0}
    original = KinematicEvaluator.evaluate_many

    def interrupted(self, requests):  # Ctrl-C at the 5th call (of 9: requests come in batches)
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt
        return original(self, requests)

    monkeypatch.setattr(KinematicEvaluator, "evaluate_many", interrupted)
    old = tmp_path / "old"
    try:
        run(config_from_dict(_config(arithmetic)), old, executor="inline", flush_rows=8)
    except KeyboardInterrupt:
        pass
    assert calls["n"] >= 5 and not RunDir(old).complete, calls
    monkeypatch.setattr(KinematicEvaluator, "evaluate_many", original)
    if arithmetic == "numpy":
        _strip_table(old)
    assert resume(old, executor="inline")["replayed"] > 0 and RunDir(old).complete
    assert _differ(old, fresh[arithmetic]) == []
