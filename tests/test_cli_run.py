"""End-to-end: ``asyncevo run`` through the CLI, good and bad input."""

import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

from asyncevo.cli import main

ROOT = Path(__file__).resolve().parents[1]
QUICK = ["--set", "task.evaluator=trivial", "--set", "evolution.pool_size=4", "--set", "stop.robots=6", "--set", "learning.budget=20"]


def write(tmp_path, text):
    path = tmp_path / "c.toml"
    path.write_text(text)
    return path


def test_run_makes_a_complete_run_directory(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", str(ROOT / "scenarios" / "quickstart.toml"), "--out", str(out), "--executor", "inline", "--quiet", *QUICK])
    assert code == 0
    assert "run complete" in capsys.readouterr().out
    for name in ("config.toml", "manifest.json", "evaluations.parquet", "robots.parquet", "pool.parquet", "trajectories.parquet"):
        assert (out / name).is_file()
    assert pl.read_parquet(out / "robots.parquet").filter(pl.col("pool_index") >= 0).height == 6
    assert "evaluator = \"trivial\"" in (out / "config.toml").read_text()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--set", "evolution.bogus=1"], "unknown config key evolution.bogus"),
        (["--set", "evolution.n_sync=30", "--set", "evolution.pool_size=25"], "n_sync = 30 must be <="),
        (["--set", "cluster.cores=0"], "cluster.cores = 0 must be between 1 and 1e+07"),
        (["--set", "learning.budget=-3"], "budget"),
        (["--set", "cluster.cores=lots"], "cluster.cores = 'lots' must be an integer"),
        (["--seed", "-4"], "--seed -4"),
        (["--workers", "0"], "--workers 0"),
    ],
)
def test_bad_input_is_a_one_line_error(tmp_path, capsys, args, message):
    code = main(["run", str(ROOT / "scenarios" / "quickstart.toml"), "--out", str(tmp_path / "r"), "--executor", "inline", "--quiet", *args])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_missing_config_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "config file" in err and "does not exist" in err


def test_existing_run_is_never_overwritten(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", str(ROOT / "scenarios" / "quickstart.toml"), "--out", str(out), "--executor", "inline", "--quiet", *QUICK]
    assert main(args) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    capsys.readouterr()
    assert main(args[:-2] + ["--seed", "9"]) == 2
    assert "already holds another run" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_errors_have_no_traceback_in_a_real_process(tmp_path):
    bad = write(tmp_path, "[cluster]\ncores = -2\n")
    proc = subprocess.run([sys.executable, "-m", "asyncevo", "run", str(bad), "--quiet"], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip() == "asyncevo run: error: config key cluster.cores = -2 must be between 1 and 1e+07"


def test_manifest_records_the_workers_that_ran(tmp_path):
    import json
    import os

    out = tmp_path / "p"
    assert main(["run", str(ROOT / "scenarios" / "quickstart.toml"), "--out", str(out), "--executor", "process", "--quiet", "--no-report", *QUICK]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["executor"] == "process" and manifest["workers"] == (os.cpu_count() or 1)  # the default resolved, not 0
