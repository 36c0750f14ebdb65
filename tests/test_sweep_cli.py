"""``asyncevo sweep`` from the command line: --set, --grid, --seeds, --replicates (the sweep file's
relative base resolved against the file, from any working directory) and --dry-run's estimate."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

from asyncevo.config import config_from_dict, parse_toml
from asyncevo.estimate import expected_evaluations
from engine_helpers import trivial_toml

ESTIMATE_FACTOR = 1.5  # the estimated evaluation count must be within this factor of the measured count


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "asyncevo", *args], capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.fixture
def sweep_file(tmp_path: Path) -> Path:
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "base.toml").write_text(trivial_toml(12))
    (tmp_path / "sweeps").mkdir()
    path = tmp_path / "sweeps" / "s.toml"
    path.write_text('base = "../scenarios/base.toml"\nreplicates = 3\n[set]\n"stop.robots" = 12\n[grid]\n"evolution.n_sync" = [1, 2, 8]\n')
    return path


def test_set_grid_and_seeds_override_the_file_with_its_relative_base(sweep_file, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    listed = cli("sweep", str(sweep_file), "--list", "--grid", "evolution.n_sync=1,8", "--seeds", "4-5", "--set", "cluster.cores=2", cwd=elsewhere)
    assert listed.returncode == 0, listed.stderr
    assert listed.stdout.split() == ["n_sync=1__s4", "n_sync=1__s5", "n_sync=8__s4", "n_sync=8__s5"]
    done = cli("sweep", str(sweep_file), "--out", "out", "--grid", "evolution.n_sync=1,8", "--replicates", "1",
               "--set", "cluster.cores=2", "--set", "stop.robots=9", cwd=elsewhere)
    assert done.returncode == 0, done.stderr
    summary = pl.read_parquet(elsewhere / "out" / "summary.parquet")
    assert summary["run"].to_list() == ["n_sync=1__s1", "n_sync=8__s1"] and summary["robots"].to_list() == [9, 9]
    config = parse_toml((elsewhere / "out" / "n_sync=8__s1" / "config.toml").read_text(), Path("c"))
    assert config["cluster"]["cores"] == 2 and config["evolution"]["n_sync"] == 8


@pytest.mark.parametrize("args, message", [
    (["--seeds", "5-1"], "--seeds 5-1"), (["--grid", "evolution.n_sync"], "--grid"), (["--seeds", "1", "--replicates", "2"], "not both"),
    (["--set", "cluster.cores=0"], "cluster.cores"), ([], "--out DIR is needed"),
])
def test_bad_sweep_options_are_one_line_errors(sweep_file, tmp_path, args, message):
    result = cli("sweep", str(sweep_file), *args, cwd=tmp_path)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_dry_run_prints_the_grid_the_runs_and_the_estimate(sweep_file, tmp_path):
    result = cli("sweep", str(sweep_file), "--dry-run", "--jobs", "2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "9 runs" in out and "grid evolution.n_sync = 1, 2, 8" in out and "seeds 1-3" in out
    assert "CPU time" in out and "real time" in out and "--jobs 2" in out and "evaluations" in out
    assert not (tmp_path / "out").exists()


def test_the_estimated_evaluations_are_within_the_stated_factor_of_a_real_run(sweep_file, tmp_path):
    result = cli("sweep", str(sweep_file), "--out", "out", "--replicates", "1", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for row in pl.read_parquet(tmp_path / "out" / "summary.parquet").iter_rows(named=True):
        run_dir = tmp_path / "out" / row["run"]
        config = config_from_dict(parse_toml((run_dir / "config.toml").read_text(), run_dir))
        estimated = expected_evaluations(config)
        assert row["evaluations"] / ESTIMATE_FACTOR <= estimated <= row["evaluations"] * ESTIMATE_FACTOR, (row["run"], estimated, row["evaluations"])
    dry = cli("sweep", str(sweep_file), "--dry-run", "--replicates", "1", "--out", "out", cwd=tmp_path)
    assert "3 already complete in out, 0 to run" in dry.stdout


def test_a_failed_run_is_counted_and_the_others_finish(sweep_file, tmp_path):
    # evaluation 150 fails at every attempt: the 12-robot run reaches it (~170 evaluations), the 8-robot one
    # ends before it (96); a bad input (a missing arena) is refused before any run starts instead
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS="150:always", ASYNCEVO_FAULT_DIR=str(tmp_path / "faults"))
    result = subprocess.run([sys.executable, "-m", "asyncevo", "sweep", str(sweep_file), "--out", "out", "--replicates", "1",
                             "--grid", "evolution.n_sync=1", "--grid", "stop.robots=8,12"],
                            capture_output=True, text=True, cwd=tmp_path, timeout=600, env=env)
    assert result.returncode == 2 and "1 of 2 runs failed" in result.stderr and "robots=12" in result.stderr, result.stderr
    assert "[1/2 done, 1 failed, 0 running]" in result.stdout or "[0/2 done, 1 failed, 1 running]" in result.stdout
    assert (tmp_path / "out" / "n_sync=1__robots=8__s1" / "robots.parquet").is_file()


def test_a_sweep_with_no_answer_says_why_and_how_to_get_one(tmp_path):
    """Every run stops at its first pool update (stop.robots = P under warmup = "fill"): no run's pool
    rose above the best start-up pool, so the default rule gives no target and no answer table is
    written; the sweep says why and what to do. The same runs with targets in the sweep file do get one."""
    (tmp_path / "base.toml").write_text(trivial_toml(8))
    (tmp_path / "s.toml").write_text('base = "base.toml"\nseeds = [1, 2]\n[grid]\n"evolution.n_sync" = [1, 8]\n')
    done = cli("sweep", "s.toml", "--out", "out", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "no answer table: no target given, and no run's pool rose above the best start-up pool" in done.stdout
    assert "give targets = [...] in the sweep file, or --targets to asyncevo report" in done.stdout and "Traceback" not in done.stderr
    assert (tmp_path / "out" / "summary.parquet").is_file() and not (tmp_path / "out" / "answer.csv").exists()
    (tmp_path / "t.toml").write_text('base = "base.toml"\nseeds = [1, 2]\ntargets = [0.5]\n[grid]\n"evolution.n_sync" = [1, 8]\n')
    given = cli("sweep", "t.toml", "--out", "out", cwd=tmp_path)  # the runs are complete: only the summary and answer are written
    assert given.returncode == 0, given.stderr
    assert "4 already complete" in given.stdout and "no answer table" not in given.stdout and "answer table (which N" in given.stdout
    assert (tmp_path / "out" / "answer.csv").is_file()


def test_a_sweep_out_under_a_file_names_the_file_not_the_path_as_existing(sweep_file, tmp_path):
    (tmp_path / "afile").write_text("mine")
    result = cli("sweep", str(sweep_file), "--out", str(tmp_path / "afile" / "sw"), cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert f"{tmp_path / 'afile'} is a file, not a directory; choose another --out" in result.stderr, result.stderr
    assert (tmp_path / "afile").read_text() == "mine"
