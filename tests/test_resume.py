"""Crash safety: runs killed with SIGKILL at random moments resume to identical records."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import polars as pl
import pytest

ROOT = Path(__file__).resolve().parents[1]
TABLES = ("evaluations", "robots", "pool", "trajectories", "unfinished")
ARGS = [
    str(ROOT / "scenarios" / "quickstart.toml"),
    "--set", "task.evaluator=trivial", "--set", "stop.robots=40", "--set", "learning.budget=60",
    "--executor", "inline", "--quiet", "--flush-rows", "25",
]


PROFILES = {  # the reference profile with N = P: its stalled pool and init_next_pop breeding
    "paper": [],
    "reference": ["--set", "profile=reference", "--set", "evolution.n_sync=8"],
}


def cli(*args, check=True):
    return subprocess.run([sys.executable, "-m", "asyncevo", *args], capture_output=True, text=True, check=check)


def same_records(a: Path, b: Path) -> None:
    for t in TABLES:
        fa, fb = pl.read_parquet(a / f"{t}.parquet"), pl.read_parquet(b / f"{t}.parquet")
        assert fa.equals(fb), t


@pytest.fixture(scope="module", params=sorted(PROFILES))
def reference(tmp_path_factory, request):
    """A complete run under each profile: (its directory, its duration in s, the run arguments)."""
    args = [*ARGS, *PROFILES[request.param]]
    out = tmp_path_factory.mktemp("ref") / "run"
    t0 = time.monotonic()
    cli("run", *args, "--out", str(out))
    return out, time.monotonic() - t0, args


def kill_at_random(out: Path, rng: np.random.Generator, span: float, args: list[str] = ARGS) -> bool:
    """Start the run, SIGKILL it at a random moment; True if it was still running then."""
    proc = subprocess.Popen([sys.executable, "-m", "asyncevo", "run", *args, "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not (out / "manifest.json").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(float(rng.uniform(0.0, span)))
    alive = proc.poll() is None
    if alive:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    return alive


@pytest.mark.slow
def test_sigkilled_runs_resume_to_identical_records(tmp_path, reference):
    ref, duration, args = reference
    rng = np.random.default_rng(2026)
    interrupted = 0
    for i in range(3):
        out = tmp_path / f"k{i}"
        interrupted += kill_at_random(out, rng, span=max(duration - 2.5, 0.5), args=args)
        if not (out / "manifest.json").exists():
            continue  # killed before the run directory existed: nothing to resume, a new run starts
        resumed = "complete" not in (out / "manifest.json").read_text()
        proc = cli("resume", str(out), "--executor", "process", "--workers", "1", "--quiet")  # started inline
        assert "run complete" in proc.stdout or "already complete" in proc.stdout
        same_records(ref, out)
        if resumed:  # the manifest names the executor that finished the run, with its workers
            manifest = json.loads((out / "manifest.json").read_text())
            assert manifest["executor"] == "process" and manifest["workers"] == 1, manifest
        ev = pl.read_parquet(out / "evaluations.parquet")
        assert ev["eval_id"].is_unique().all() and ev["eval_id"].to_list() == sorted(ev["eval_id"].to_list())
    assert interrupted >= 1


@pytest.mark.slow
def test_run_command_resumes_by_itself_and_torn_segments_are_dropped(tmp_path, reference):
    ref, duration, args = reference
    out = tmp_path / "torn"
    rng = np.random.default_rng(7)
    for _ in range(5):
        if kill_at_random(out, rng, span=0.3 * duration, args=args):
            break
    else:
        pytest.skip("the run always finished before the kill")
    segments = out / "segments"
    (segments / "evaluations-999999.parquet").write_bytes(b"PAR1 torn")
    (segments / "pool-000123.parquet.tmp").write_bytes(b"half")
    proc = cli("run", *args, "--out", str(out))
    assert "run complete" in proc.stdout or "already holds this run, complete" in proc.stdout
    assert not list(segments.glob("*.tmp"))
    same_records(ref, out)


def test_resume_of_a_complete_run_does_nothing(tmp_path, reference):
    ref, _, _ = reference
    before = {p.name: p.read_bytes() for p in ref.iterdir() if p.is_file()}
    proc = cli("resume", str(ref), "--executor", "inline")
    assert "already complete" in proc.stdout
    assert {p.name: p.read_bytes() for p in ref.iterdir() if p.is_file()} == before


def test_resume_of_a_complete_run_with_a_truncated_table_repairs_it_from_the_segments(tmp_path, reference):
    import shutil

    ref, _, _ = reference
    run = tmp_path / "run"
    shutil.copytree(ref, run)
    evaluations = pl.read_parquet(run / "evaluations.parquet")
    evaluations.head(evaluations.height // 2).write_parquet(run / "evaluations.parquet")
    proc = cli("resume", str(run), "--executor", "inline")
    assert f"evaluations.parquet holds {evaluations.height // 2} rows, the manifest counts {evaluations.height}; rewritten from its segments" in proc.stdout
    same_records(run, ref)
    for segment in (run / "segments").glob("evaluations-*.parquet"):  # and with the checkpoint gone too: damaged, said so
        segment.unlink()
    evaluations.head(3).write_parquet(run / "evaluations.parquet")
    proc = cli("resume", str(run), "--executor", "inline", check=False)
    assert proc.returncode == 2 and "is marked complete but evaluations.parquet holds 3 rows" in proc.stderr and "damaged" in proc.stderr
    assert pl.read_parquet(run / "evaluations.parquet").equals(evaluations.head(3))  # nothing overwritten


def test_resume_of_a_non_run_is_a_one_line_error(tmp_path):
    proc = cli("resume", str(tmp_path), check=False)
    assert proc.returncode == 2 and "not a run directory" in proc.stderr and "Traceback" not in proc.stderr
