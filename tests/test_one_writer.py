"""One writer per run directory: a second writer is refused at once, readers say the run is going, and
a killed writer leaves no stale lock. The first run is held at a known evaluation by the fault
injector's ``wait`` fault (no timing involved)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import polars as pl
import pytest

from asyncevo.record.lock import RunLock, writer_of
from engine_helpers import trivial_toml

CONFIG = trivial_toml(40).replace("budget = 12", "budget = 30").replace("seed = 1", "seed = 5")
TABLES = ("evaluations", "robots", "pool", "trajectories", "unfinished")
HOLD_AT = 300  # the evaluation the first writer waits at


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "asyncevo", *args], capture_output=True, text=True, env=env, timeout=600)


def start_held(tmp_path: Path, out: Path) -> tuple[subprocess.Popen, Path]:
    """A run held at evaluation HOLD_AT until ``faults/release`` exists."""
    faults = tmp_path / "faults"
    faults.mkdir(exist_ok=True)
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS=f"{HOLD_AT}:wait", ASYNCEVO_FAULT_DIR=str(faults))
    proc = subprocess.Popen([sys.executable, "-m", "asyncevo", "run", str(tmp_path / "cfg.toml"), "--out", str(out), "--quiet",
                             "--no-report", "--executor", "inline"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300  # a generous bound against a hung test, not a timing check
    while not (faults / f"waiting-{HOLD_AT}").exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the held run never reached its wait point"
        time.sleep(0.05)
    return proc, faults


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The complete run the writers' runs must equal, made once and in this process: a run's records do
    not depend on how it is started (tests/test_executors.py); the tests judge the second writer."""
    from asyncevo.config import load_config
    from asyncevo.runner import run

    ws = tmp_path_factory.mktemp("one_writer")
    (ws / "cfg.toml").write_text(CONFIG)
    run(load_config(ws / "cfg.toml"), ws / "reference", executor="inline")
    return ws / "reference"


@pytest.fixture
def setup(tmp_path, reference):
    (tmp_path / "cfg.toml").write_text(CONFIG)
    return tmp_path, reference


def same_tables(a: Path, b: Path) -> bool:
    return all(pl.read_parquet(a / f"{t}.parquet").equals(pl.read_parquet(b / f"{t}.parquet")) for t in TABLES)


@pytest.mark.slow
def test_a_second_writer_is_refused_while_the_first_finishes_unharmed(setup):
    tmp_path, reference = setup
    out = tmp_path / "run"
    first, faults = start_held(tmp_path, out)
    try:
        assert writer_of(out) == first.pid
        for attempt in (("resume", str(out)), ("run", str(tmp_path / "cfg.toml"), "--out", str(out), "--quiet", "--no-report")):
            second = cli(*attempt)
            assert second.returncode == 2
            assert second.stderr.strip().splitlines() == [f"asyncevo {attempt[0]}: error: {out} is being written by process {first.pid}; wait or stop it"]
        report = cli("report", str(out))  # a live report of a snapshot (tests/test_live_report.py), no lock taken
        assert report.returncode == 0 and "in-progress" in report.stdout, report.stderr
        assert first.poll() is None  # refused while the first was going
    finally:
        (faults / "release").touch()
        first.communicate(timeout=600)
    assert first.returncode == 0
    assert writer_of(out) is None
    assert same_tables(out, reference)


@pytest.mark.slow
def test_no_lock_file_to_delete_and_a_symlinked_second_writer_is_refused(setup):
    """Deleting every file beside the run (where the lock used to be) does not let a second writer in,
    neither does reaching the run through a symlink: the lock is on the directory's inode."""
    tmp_path, reference = setup
    out = tmp_path / "run"
    first, faults = start_held(tmp_path, out)
    try:
        for stray in tmp_path.glob(".*"):
            stray.unlink()
        (tmp_path / "link").symlink_to(out)
        for attempt in (("resume", str(tmp_path / "link")), ("run", str(tmp_path / "cfg.toml"), "--out", str(tmp_path / "link"), "--quiet", "--no-report")):
            second = cli(*attempt)
            assert second.returncode == 2, second.stderr
            assert second.stderr.strip().splitlines() == [f"asyncevo {attempt[0]}: error: {tmp_path / 'link'} is being written by process {first.pid}; wait or stop it"]
    finally:
        (faults / "release").touch()
        first.communicate(timeout=600)
    assert first.returncode == 0
    assert same_tables(out, reference)


@pytest.mark.slow
def test_a_killed_writer_leaves_no_lock(setup):
    tmp_path, reference = setup
    out = tmp_path / "run"
    first, _ = start_held(tmp_path, out)
    first.send_signal(signal.SIGKILL)
    first.wait()
    assert writer_of(out) is None
    with RunLock(out):  # at once, no stale lock
        pass
    resumed = cli("resume", str(out), "--quiet", "--executor", "inline")
    assert resumed.returncode == 0, resumed.stderr
    assert same_tables(out, reference)


def test_the_lock_is_exclusive_and_names_its_holder(tmp_path):
    from asyncevo.errors import UserError

    run = tmp_path / "r"
    with RunLock(run):
        assert writer_of(run) == os.getpid()
        with pytest.raises(UserError, match=f"{run} is being written by process {os.getpid()}; wait or stop it"):
            RunLock(run).acquire()
        assert run.is_dir() and not any(run.iterdir())  # the lock is on the directory: no file added
        assert not any(p.name != "r" for p in tmp_path.iterdir())  # and none next to it
    assert writer_of(run) is None
    assert not run.exists()  # made for the writer, left empty: removed again
    RunLock(run).acquire().release()


def test_a_symlink_or_a_relative_path_reaches_the_same_lock(tmp_path, monkeypatch):
    from asyncevo.errors import UserError

    run = tmp_path / "r"
    run.mkdir()
    (tmp_path / "link").symlink_to(run)
    monkeypatch.chdir(tmp_path)
    with RunLock(run):
        for other in (tmp_path / "link", Path("r"), Path("link"), tmp_path / "r" / ".." / "r"):
            assert writer_of(other) == os.getpid()
            with pytest.raises(UserError, match="is being written by process"):
                RunLock(other).acquire()
    assert writer_of(tmp_path / "link") is None
