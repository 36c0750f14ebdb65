"""Failing workers cost a retry, never the run (process executor; Ray in test_ray_executor.py)."""

import functools
import json
import os
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

from asyncevo.engine import Engine
from asyncevo.runner import engine_parts
from asyncevo.executors.inline import InlineExecutor
from asyncevo.executors.process import ProcessExecutor
from asyncevo.evaluators.faults import FaultyEvaluator
from asyncevo.evaluators.trivial import TrivialEvaluator
from asyncevo.learning.trivial import trivial_factory
from asyncevo.cli import main
from engine_helpers import small_config

ROOT = Path(__file__).resolve().parents[1]
CLI_BASE = ["run", str(ROOT / "scenarios" / "quickstart.toml"), "--set", "task.evaluator=trivial", "--set", "stop.robots=10",
            "--set", "learning.budget=20", "--quiet"]
CLI_RUN = [*CLI_BASE, "--workers", "2"]  # worker processes (auto picks process when workers are asked for)


@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> Path:
    """The clean run of ``CLI_RUN`` the fault runs must equal, made once in-process with the inline executor
    (a reference, not under test: records do not depend on the executor, tests/test_executors.py)."""
    out = tmp_path_factory.mktemp("faults") / "clean"
    assert main([*CLI_BASE, "--executor", "inline", "--out", str(out)]) == 0
    return out


def records(engine_run):
    return engine_run


def run_engine(executor):
    cfg = small_config(stop={"robots": 10})
    with executor as ex:
        engine = Engine(cfg, engine_parts(cfg, ex, learner_factory=trivial_factory(budget=20)))
        outcome = engine.run()
    return outcome


def test_injected_faults_are_retried_and_change_nothing(tmp_path):
    clean = run_engine(InlineExecutor(TrivialEvaluator))
    faults = {3: "raise", 25: "kill", 60: "hang", 61: "raise"}
    factory = functools.partial(FaultyEvaluator, TrivialEvaluator, tmp_path, faults)
    # a real-time limit generous enough that no healthy chunk reaches it on a busy machine; retries to
    # spare, since a chunk that did would be retried (and change nothing) rather than fail the run
    ex = ProcessExecutor(factory, workers=2, timeout_s=10.0, retries=4)
    faulty = run_engine(ex)
    assert faulty.counts == clean.counts
    expected = {3: "injected fault", 25: "died", 60: "real-time limit", 61: "injected fault"}
    for eid, reason in expected.items():
        assert any(eid in f["eval_ids"] and reason in f["reason"] for f in ex.failures), (eid, ex.failures)
    # every failure is a chunk holding an injected fault: nothing else failed
    assert all(set(f["eval_ids"]) & set(faults) for f in ex.failures), ex.failures


def test_cli_run_with_faults_gives_identical_records_and_notes_failures(tmp_path, clean):
    args = [sys.executable, "-m", "asyncevo", *CLI_RUN]
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS="5:raise,30:kill,70:hang", ASYNCEVO_FAULT_DIR=str(tmp_path))
    subprocess.run([*args, "--out", str(tmp_path / "faulty"), "--eval-timeout", "10"], check=True, capture_output=True, env=env)
    for table in ("evaluations", "robots", "pool", "trajectories"):
        assert pl.read_parquet(clean / f"{table}.parquet").equals(pl.read_parquet(tmp_path / "faulty" / f"{table}.parquet"))
    manifest = json.loads((tmp_path / "faulty" / "manifest.json").read_text())
    assert len(manifest["failures"]) == 3 and manifest["status"] == "complete"


def test_a_request_failing_every_retry_stops_the_run_resumably(tmp_path, clean):
    args = [sys.executable, "-m", "asyncevo", *CLI_RUN, "--retries", "1", "--out", str(tmp_path / "r")]
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS="50:always", ASYNCEVO_FAULT_DIR=str(tmp_path))
    proc = subprocess.run(args, capture_output=True, text=True, env=env)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "failed 2 time(s)" in proc.stderr and "asyncevo resume" in proc.stderr
    manifest = json.loads((tmp_path / "r" / "manifest.json").read_text())
    assert manifest["status"] == "failed"
    # the cause fixed (no more faults), resume finishes it to the records of a clean run (--retries changes no record)
    subprocess.run([sys.executable, "-m", "asyncevo", "resume", str(tmp_path / "r"), "--quiet"], check=True, capture_output=True)
    for table in ("evaluations", "robots", "pool", "trajectories"):
        assert pl.read_parquet(clean / f"{table}.parquet").equals(pl.read_parquet(tmp_path / "r" / f"{table}.parquet"))


def test_the_give_up_path_records_its_failures_in_the_manifest(tmp_path):
    """The failures of a run that gave up reach the manifest, and a clean resume keeps them."""
    args = [sys.executable, "-m", "asyncevo", "run", str(ROOT / "scenarios" / "quickstart.toml"), "--set", "task.evaluator=trivial",
            "--set", "stop.robots=10", "--set", "learning.budget=20", "--quiet", "--workers", "2", "--retries", "1", "--out", str(tmp_path / "r")]
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS="50:always", ASYNCEVO_FAULT_DIR=str(tmp_path))
    assert subprocess.run(args, capture_output=True, text=True, env=env).returncode == 2
    failures = json.loads((tmp_path / "r" / "manifest.json").read_text())["failures"]
    assert [f["eval_ids"] for f in failures] == [[50], [50]] and all("permanent fault" in f["reason"] for f in failures)
    subprocess.run([sys.executable, "-m", "asyncevo", "resume", str(tmp_path / "r"), "--quiet"], check=True, capture_output=True)
    manifest = json.loads((tmp_path / "r" / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["failures"] == failures


def test_the_inline_executor_retries_and_gives_up_like_the_pool(tmp_path):
    clean = run_engine(InlineExecutor(TrivialEvaluator))
    ex = InlineExecutor(functools.partial(FaultyEvaluator, TrivialEvaluator, tmp_path, {3: "raise", 40: "raise"}), retries=1)
    assert run_engine(ex).counts == clean.counts
    assert [f["eval_ids"] for f in ex.failures] == [[3], [40]]
    from asyncevo.executors import EvaluationFailed

    always = InlineExecutor(functools.partial(FaultyEvaluator, TrivialEvaluator, tmp_path, {7: "always"}), retries=2)
    with pytest.raises(EvaluationFailed, match=r"evaluation\(s\) \[7\] failed 3 time\(s\)"):
        run_engine(always)
    assert len(always.failures) == 3


def test_cli_inline_gives_up_in_one_line_and_resumably(tmp_path):
    args = [sys.executable, "-m", "asyncevo", "run", str(ROOT / "scenarios" / "quickstart.toml"), "--set", "task.evaluator=trivial",
            "--set", "stop.robots=10", "--set", "learning.budget=20", "--quiet", "--executor", "inline", "--out", str(tmp_path / "r")]
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS="50:always", ASYNCEVO_FAULT_DIR=str(tmp_path))
    proc = subprocess.run(args, capture_output=True, text=True, env=env)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert "failed 3 time(s)" in proc.stderr and "asyncevo resume" in proc.stderr
    assert subprocess.run([sys.executable, "-m", "asyncevo", "resume", str(tmp_path / "r"), "--quiet", "--executor", "inline"],
                          capture_output=True).returncode == 0
