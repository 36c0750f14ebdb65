"""A report of a run that is being written: a consistent snapshot of its segments, marked "in progress
at robot k", read without the writer's lock, leaving the run exactly as an unobserved one. The run is
held at a known evaluation by the fault injector's ``wait`` fault (no timing involved)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import polars as pl
import pytest

import asyncevo
from asyncevo.record.lock import writer_of
from engine_helpers import trivial_toml

CONFIG = trivial_toml(40).replace("budget = 12", "budget = 30").replace("seed = 1", "seed = 5")
TABLES = ("evaluations", "robots", "pool", "trajectories", "unfinished")
HOLD_AT = 400  # the evaluation the writer waits at
RUN_ARGS = ("--quiet", "--no-report", "--executor", "inline", "--flush-rows", "40")


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "asyncevo", *args], capture_output=True, text=True, env=env, timeout=600)


def files(run_dir: Path) -> dict[str, bytes]:
    """Every file of a run directory but the manifest (its real-time fields differ run to run) and the
    segments (cut every FLUSH_SECONDS of real time too, so where they are cut depends on real time)."""
    return {str(p.relative_to(run_dir)): p.read_bytes() for p in sorted(run_dir.rglob("*"))
            if p.is_file() and p.name != "manifest.json" and p.parent.name != "segments"}


@pytest.mark.slow
def test_a_live_report_reads_a_snapshot_and_leaves_the_run_as_an_unobserved_one(tmp_path):
    from asyncevo.config import load_config
    from asyncevo.runner import run

    (tmp_path / "cfg.toml").write_text(CONFIG)
    reference = tmp_path / "reference"  # unobserved, made in this process (records do not depend on how a run starts)
    run(load_config(tmp_path / "cfg.toml"), reference, executor="inline", flush_rows=int(RUN_ARGS[-1]))
    faults = tmp_path / "faults"
    faults.mkdir()
    out = tmp_path / "run"
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS=f"{HOLD_AT}:wait", ASYNCEVO_FAULT_DIR=str(faults))
    writer = subprocess.Popen([sys.executable, "-m", "asyncevo", "run", str(tmp_path / "cfg.toml"), "--out", str(out), *RUN_ARGS],
                              env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300  # a bound against a hung test, not a timing check
        while not (faults / f"waiting-{HOLD_AT}").exists():
            assert writer.poll() is None, writer.communicate()
            assert time.monotonic() < deadline, "the held run never reached its wait point"
            time.sleep(0.05)
        assert writer_of(out) == writer.pid
        report = cli("report", str(out))
        assert report.returncode == 0, report.stderr
        live = tmp_path / "run-report-in-progress.html"
        assert str(live) in report.stdout and live.is_file() and not (out / "report.html").exists()
        snapshot = asyncevo.load(out)
        k = snapshot.in_progress_at
        assert k is not None and f"in progress at robot {k}" in live.read_text()
        evaluations = snapshot.evaluations
        assert 0 < evaluations.height < HOLD_AT and evaluations["eval_id"].is_unique().all()
        assert set(snapshot.pool["robot_id"]) <= set(snapshot.robots["robot_id"])  # consistent: the pool's robots are recorded
        assert set(snapshot.robots.filter(pl.col("n_evals") > 0)["robot_id"]) <= set(evaluations["robot_id"])
        final = pl.read_parquet(reference / "evaluations.parquet")
        recorded = final.filter(pl.col("eval_id").is_in(evaluations["eval_id"].implode())).sort("eval_id")
        assert evaluations.drop("novelty", "objective").equals(recorded.drop("novelty", "objective"))  # what the run will record
        assert writer.poll() is None  # the writer was never blocked out: still held, still going
    finally:
        (faults / "release").touch()
        writer.communicate(timeout=600)
    assert writer.returncode == 0
    assert files(out) == files(reference)  # observed or not, the same run directory
    assert {p.name for p in out.iterdir()} == {p.name for p in reference.iterdir()}
    assert asyncevo.load(out).in_progress_at is None
