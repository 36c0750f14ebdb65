"""Signals end things cleanly: SIGINT (a Ctrl-C reaches the whole process group) and SIGTERM stop a run
or a sweep, keep what is complete, mark the manifest ``interrupted``, print one line, exit 130/143,
and leave no process, lock or temporary file behind; the run then resumes to identical tables. Runs
are held at a known evaluation by the fault injector's ``wait`` fault: no timing involved."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import polars as pl
import pytest

from asyncevo.record.lock import writer_of
from engine_helpers import trivial_toml

CONFIG = trivial_toml(30).replace("seed = 1", "seed = 4")
TABLES = ("evaluations", "robots", "pool", "trajectories", "unfinished")
HOLD_AT = 40
BOUND_S = 300  # a bound against a hung test, never a synchronisation


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "asyncevo", *args], capture_output=True, text=True, env=env, timeout=BOUND_S)


def held(argv: list[str], faults: Path) -> subprocess.Popen:
    """``asyncevo ARGV`` in its own process group, returned once an evaluation waits at HOLD_AT."""
    faults.mkdir(exist_ok=True)
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS=f"{HOLD_AT}:wait", ASYNCEVO_FAULT_DIR=str(faults))
    proc = subprocess.Popen([sys.executable, "-m", "asyncevo", *argv], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    deadline = time.monotonic() + BOUND_S
    while not (faults / f"waiting-{HOLD_AT}").exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run never reached its wait point"
        time.sleep(0.05)
    return proc


def group_alive(pgid: int) -> list[str]:
    """The processes of group ``pgid`` still running (a zombie, dead and waiting for init to reap it,
    holds nothing and is not counted)."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        fields = text[text.rindex(")") + 2:].split()  # state, ppid, pgrp, ...
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(text[: text.rindex(")") + 1])
    return alive


def same_tables(a: Path, b: Path) -> bool:
    return all(pl.read_parquet(a / f"{t}.parquet").equals(pl.read_parquet(b / f"{t}.parquet")) for t in TABLES)


def reference_run(config: Path, out: Path, seed: int | None = None) -> Path:
    """A complete run to compare against, made in this process: a run's records do not depend on how it
    is started (tests/test_executors.py); the tests judge the signalled command, not this run."""
    from asyncevo.config import load_config
    from asyncevo.runner import run

    run(load_config(config, seed=seed), out, executor="inline")
    return out


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    ws = tmp_path_factory.mktemp("signals")
    (ws / "cfg.toml").write_text(CONFIG)
    reference_run(ws / "cfg.toml", ws / "reference")
    return ws


@pytest.mark.slow
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("executor", ["process", "inline"])
def test_a_signalled_run_is_marked_interrupted_and_resumes_to_identical_tables(ws, tmp_path, signum, code, executor):
    out = tmp_path / "run"
    proc = held(["run", str(ws / "cfg.toml"), "--out", str(out), "--quiet", "--no-report", "--executor", executor,
                 *(["--workers", "2"] if executor == "process" else []),  # the inline executor takes no workers
                 "--flush-rows", "10"], tmp_path / "faults")
    os.killpg(proc.pid, signum) if signum == signal.SIGINT else proc.send_signal(signum)  # Ctrl-C reaches the group
    _, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == code
    name = signal.Signals(signum).name
    assert err.strip().splitlines() == [f"asyncevo run: interrupted by {name}; the records so far are kept; finish the run with: asyncevo resume {out}"]
    assert not group_alive(proc.pid)  # no worker outlives the run
    assert json.loads((out / "manifest.json").read_text())["status"] == "interrupted"
    assert writer_of(out) is None and not list(out.rglob("*.tmp"))
    resumed = cli("resume", str(out), "--quiet", "--executor", executor)
    assert resumed.returncode == 0, resumed.stderr
    assert same_tables(out, ws / "reference")


def sweep_file(ws: Path, seeds: int) -> Path:
    path = ws / f"sweep{seeds}.toml"
    path.write_text(f'base = "cfg.toml"\nreplicates = {seeds}\n')
    return path


@pytest.mark.slow
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signalled_sweep_stops_its_points_starts_no_queued_one_and_an_immediate_rerun_completes(ws, tmp_path, signum, code):
    out = tmp_path / "sweep"
    proc = held(["sweep", str(sweep_file(ws, 3)), "--out", str(out), "--jobs", "2"], tmp_path / "faults")
    # both running points must pass evaluation HOLD_AT before finishing, and one waits there: neither
    # can finish, so the third point has not started
    os.killpg(proc.pid, signum) if signum == signal.SIGINT else proc.send_signal(signum)
    _, err = proc.communicate(timeout=BOUND_S)
    assert proc.returncode == code, err
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith(f"asyncevo sweep: interrupted by {signal.Signals(signum).name}")
    assert len(err.strip().splitlines()) == 1, err
    assert not group_alive(proc.pid)  # every point's process ended with the sweep
    started = sorted(p.name for p in out.iterdir() if p.is_dir())
    # the queued point s3 was never started; s2's process was, but on a busy machine it may not have
    # made its directory (or written its manifest) before the signal came
    assert started and "s3" not in started and set(started) <= {"s1", "s2"}
    for name in started:
        manifest = out / name / "manifest.json"
        assert not manifest.exists() or json.loads(manifest.read_text())["status"] == "interrupted"
        assert writer_of(out / name) is None
    again = cli("sweep", str(sweep_file(ws, 3)), "--out", str(out), "--jobs", "2")
    assert again.returncode == 0, again.stderr
    assert "summary of 3 runs" in again.stdout
    assert same_tables(out / "s1", _seeded_reference(ws, 1))


def _seeded_reference(ws: Path, seed: int) -> Path:
    ref = ws / f"reference-s{seed}"
    return ref if ref.exists() else reference_run(ws / "cfg.toml", ref, seed=seed)


@pytest.mark.slow
def test_a_sweeps_points_die_with_it_and_a_second_sweep_into_its_directory_is_refused_at_once(ws, tmp_path):
    out = tmp_path / "sweep"
    proc = held(["sweep", str(sweep_file(ws, 2)), "--out", str(out), "--jobs", "2"], tmp_path / "faults")
    second = cli("sweep", str(sweep_file(ws, 2)), "--out", str(out), "--jobs", "2")
    assert second.returncode == 2
    assert second.stderr.strip().splitlines() == [f"asyncevo sweep: error: {out} is being written by process {proc.pid}; wait or stop it"]
    os.kill(proc.pid, signal.SIGKILL)  # no chance to clean up: the kernel's parent-death signal stops the points
    proc.communicate(timeout=BOUND_S)
    deadline = time.monotonic() + BOUND_S
    while group_alive(proc.pid):
        assert time.monotonic() < deadline, "a sweep point outlived its killed sweep"
        time.sleep(0.05)
    for name in ("s1", "s2"):
        assert writer_of(out / name) is None
    again = cli("sweep", str(sweep_file(ws, 2)), "--out", str(out), "--jobs", "2")
    assert again.returncode == 0, again.stderr


def test_a_sweep_into_a_closed_pipe_ends_quietly(ws, tmp_path):
    out = tmp_path / "sweep"
    shell = subprocess.run(f"{sys.executable} -m asyncevo sweep {sweep_file(ws, 2)} --out {out} 2>{tmp_path / 'err'} | head -1",
                           shell=True, capture_output=True, text=True, timeout=BOUND_S)
    assert shell.stdout.startswith("sweep: 2 runs")
    assert (tmp_path / "err").read_text() == ""


# A sweep point's process (asyncevo.sweep_jobs) given SIGTERM the instant its SIGTERM handler is in
# place (a sweep stopped while the point is still starting up, e.g. on a busy machine): the point must
# still stop cleanly, not end with multiprocessing's "Process ...: Traceback" on the sweep's stderr.
SIGNALLED_AT_SET_UP = """
import os, signal, sys, tomllib
from multiprocessing import Pipe
import asyncevo.interrupts, asyncevo.sweep_jobs
from asyncevo.config import config_from_dict

real = asyncevo.interrupts.child_setup
def set_up_then_signalled(*args, **kw):
    real(*args, **kw)
    os.kill(os.getpid(), signal.SIGTERM)  # the handler runs at the next bytecode, still in here
for module in (asyncevo.interrupts, asyncevo.sweep_jobs):
    module.child_setup = set_up_then_signalled
reader, writer = Pipe(duplex=False)
try:
    asyncevo.sweep_jobs._child(writer, os.getppid(), config_from_dict(tomllib.loads(sys.argv[2])), sys.argv[1])
finally:
    print(reader.recv() if reader.poll() else "nothing sent")
"""


def test_a_sweep_point_signalled_as_its_handler_is_set_up_stops_cleanly(tmp_path):
    proc = subprocess.run([sys.executable, "-c", SIGNALLED_AT_SET_UP, str(tmp_path / "point"), CONFIG],
                          capture_output=True, text=True, timeout=BOUND_S)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert (proc.returncode, proc.stdout.strip()) == (143, "interrupted")
