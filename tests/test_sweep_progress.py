"""A sweep's progress: runs done, failed and running, live lines while runs go on, and the sweep's ETA
(a fake clock: no test here waits for real time)."""

import io
import os
import re
import subprocess
import sys
import threading

import pytest

from asyncevo.engine.driver import Progress
from asyncevo.sweep_progress import PointPlan, SweepProgress, point_plans


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_lines_count_done_failed_running_and_give_an_eta():
    out = io.StringIO()
    tracker = SweepProgress(4, 2, estimate_real_s=100.0, stream=out)
    assert tracker.eta(10.0) == 90.0  # from the estimate before any run ended
    assert tracker.eta(120.0) is None  # the estimate spent before any work was done (a warm-up): no basis, not 0:00:00
    tracker.finished("a")
    tracker.failed("b", ValueError("broken\nmore"))
    assert tracker.running == 2 and tracker.failures == [("b", "broken")]
    assert tracker.eta(20.0) == 20.0  # 2 of 4 ended in 20 s
    lines = out.getvalue().splitlines()
    assert "[1/4 done, 0 failed, 2 running] a done" in lines[0]
    assert "[1/4 done, 1 failed, 2 running] b FAILED: broken" in lines[1] and "ETA" in lines[1]


def two_runs(out: io.StringIO, clock: Clock, every_s: float = 10.0) -> SweepProgress:
    plans = {"a": PointPlan(10, 100.0, "compiling"), "b": PointPlan(10, 300.0)}
    tracker = SweepProgress(2, 2, estimate_real_s=50.0, stream=out, plans=plans, every_s=every_s, clock=clock)
    tracker.started("a")
    tracker.started("b")
    return tracker


def test_live_lines_come_at_most_every_interval_and_only_when_something_changed():
    out, clock = io.StringIO(), Clock()
    tracker = two_runs(out, clock)
    assert tracker.pulse() == 10.0 and out.getvalue() == ""  # the first live line is due every_s after the start
    clock.now += 10
    assert tracker.pulse() == 60.0  # printed; nothing more to say until a run reports, or STILL_EVERY_S passed
    first = out.getvalue().splitlines()
    assert len(first) == 1 and "[0/2 done, 0 failed, 2 running] robots 0/20, evals 0 (0.0/s); running a starting, b starting" in first[0]
    assert "(a: compiling)" in first[0]  # a has had no evaluation for WARM_UP_NOTE_AFTER_S: its evaluator's note
    clock.now += 2
    tracker.update("a", Progress(robots_done=5, robots_target=10, evaluations=50, virtual_time=7.5))
    assert tracker.pulse() == 8.0 and len(out.getvalue().splitlines()) == 1  # changed, but the interval is not over
    clock.now += 8
    tracker.pulse()
    second = out.getvalue().splitlines()[1]
    # a is half done (weight 100 of 400 expected evaluations): 50 of 400 done in 20 s, 350 left -> 140 s
    assert "robots 5/20, evals 50 (2.5/s); running a 5/10 robots (virtual 7.50 s), b starting  (real 0:00:20, ETA 0:02:20)" in second
    assert "compiling" not in second
    clock.now += 30
    assert tracker.pulse() == 30.0 and len(out.getvalue().splitlines()) == 2  # nothing changed: no line yet
    clock.now += 30
    tracker.pulse()  # nothing changed for STILL_EVERY_S: the same counts once more, the sweep is alive
    lines = out.getvalue().splitlines()
    assert len(lines) == 3 and "robots 5/20, evals 50 (0.6/s)" in lines[2] and "real 0:01:20" in lines[2]


def test_a_run_ending_counts_its_robots_and_evaluations_and_postpones_the_next_live_line():
    out, clock = io.StringIO(), Clock()
    tracker = two_runs(out, clock)
    tracker.update("a", Progress(robots_done=10, robots_target=10, evaluations=100, virtual_time=20.0))
    tracker.update("b", Progress(robots_done=2, robots_target=10, evaluations=30, virtual_time=3.0))
    clock.now += 20
    tracker.finished("a")
    assert "[1/2 done, 0 failed, 1 running] a done" in out.getvalue()
    assert tracker.pulse() == 10.0  # a line was just printed
    clock.now += 10
    tracker.pulse()
    live = out.getvalue().splitlines()[-1]
    assert "[1/2 done, 0 failed, 1 running] robots 12/20, evals 130 (4.3/s); running b 2/10 robots (virtual 3.00 s)" in live
    # 100 (a) + 300 * 0.1 (b's evaluations over its expected ones) done of 400 in 30 s
    assert tracker.eta(30.0) == 30.0 * 270.0 / 130.0


def test_the_warm_up_note_is_a_change_worth_a_line_when_it_becomes_due():
    out, clock = io.StringIO(), Clock()
    tracker = two_runs(out, clock, every_s=0.0)
    tracker.pulse()
    assert "compiling" not in out.getvalue()
    assert tracker.pulse() == 3.0  # nothing changed, but a's note is due WARM_UP_NOTE_AFTER_S after its start
    clock.now += 3
    tracker.pulse()
    assert "(a: compiling)" in out.getvalue().splitlines()[-1]


def test_quiet_prints_nothing_and_asks_for_no_pulse():
    out, clock = io.StringIO(), Clock()
    tracker = SweepProgress(1, 1, stream=out, show=False, every_s=0.0, clock=clock)
    tracker.started("a")
    assert tracker.pulse() is None
    tracker.finished("a")
    assert out.getvalue() == ""


def test_many_running_runs_are_counted_not_all_named():
    out, clock = io.StringIO(), Clock()
    tracker = SweepProgress(5, 5, stream=out, every_s=0.0, clock=clock)
    for name in "abcde":
        tracker.started(name)
    assert "running a starting, b starting, c starting and 2 more" in tracker.live_line()
    assert "robots 0," in tracker.live_line()  # no plans: the sweep's robots total is unknown


class ClosedStream(io.StringIO):
    def __init__(self) -> None:
        super().__init__()
        self.tried = threading.Event()

    def write(self, text: str) -> int:
        self.tried.set()
        raise BrokenPipeError(32, "Broken pipe")


def test_the_ticking_thread_ends_quietly_on_a_closed_stdout():
    stream = ClosedStream()
    tracker = SweepProgress(1, 1, stream=stream, every_s=0.0)
    tracker.started("a")
    with tracker.ticking(tick_s=0.001):
        assert stream.tried.wait(60)  # a bound against a hang, not a timing: the thread tried a line
    # leaving the block joined the thread; its BrokenPipeError did not escape


def test_point_plans_take_the_budget_the_estimate_and_the_warm_up_note():
    import tomllib

    from asyncevo.config import config_from_dict
    from engine_helpers import trivial_toml

    kinematic = config_from_dict(tomllib.loads(trivial_toml(7).replace('"trivial"', '"kinematic"')))
    plan = point_plans({"k": kinematic})["k"]
    assert plan.robots == 7 and plan.evaluations and plan.evaluations > 0 and "kinematic kernel" in plan.note


HOLD_AT = 40  # every point's evaluation 40 waits (the fault injector's wait fault) until the test releases it


@pytest.mark.parametrize("jobs", [2, pytest.param(1, marks=pytest.mark.slow)])
def test_a_sweep_prints_a_live_line_before_its_first_point_ends(tmp_path, jobs):
    """End to end: the points cannot end before the test has read a live line that counts evaluations
    (they are held at HOLD_AT until then), so no timing decides the outcome."""
    from engine_helpers import trivial_toml

    (tmp_path / "cfg.toml").write_text(trivial_toml(12))
    (tmp_path / "sweep.toml").write_text('base = "cfg.toml"\nreplicates = 2\n')
    faults = tmp_path / "faults"
    faults.mkdir()
    env = dict(os.environ, ASYNCEVO_INJECT_FAULTS=f"{HOLD_AT}:wait", ASYNCEVO_FAULT_DIR=str(faults))
    proc = subprocess.Popen([sys.executable, "-m", "asyncevo", "sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "out"),
                             "--jobs", str(jobs), "--progress-every", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    seen: list[str] = []
    try:
        while not (seen and re.search(r"running .*s\d \d+/12 robots \(virtual", seen[-1])):
            line = proc.stdout.readline()  # bounded: a held evaluation goes on by itself after WAIT_LIMIT_S
            assert line, f"the sweep ended before a live line: {seen} {proc.stderr.read()}"
            seen.append(line)
    finally:
        (faults / "release").touch()
    rest, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert not any(" done  (real" in line for line in seen)  # the live line came before any point ended
    assert re.search(r"\[0/2 done, 0 failed, \d running\] robots \d+/24, evals \d+ \(\d+\.\d/s\); running ", seen[-1])
    assert "s1 done" in rest and "s2 done" in rest and "summary of 2 runs" in rest


def test_quiet_sweeps_print_nothing(tmp_path):
    from engine_helpers import trivial_toml

    (tmp_path / "cfg.toml").write_text(trivial_toml(6))
    (tmp_path / "sweep.toml").write_text('base = "cfg.toml"\n')
    done = subprocess.run([sys.executable, "-m", "asyncevo", "sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "out"),
                           "--quiet", "--progress-every", "0"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and done.stdout == "" and done.stderr == ""
    assert (tmp_path / "out" / "summary.parquet").is_file()


def test_an_infinite_interval_means_no_live_line_and_no_wake_up():
    out, clock = io.StringIO(), Clock()
    tracker = two_runs(out, clock, every_s=float("inf"))
    clock.now += 1e9
    assert tracker.pulse() is None and out.getvalue() == ""


def test_the_eta_keeps_the_estimate_until_a_percent_of_the_work_is_done():
    out, clock = io.StringIO(), Clock()
    tracker = two_runs(out, clock)  # estimate 50 s; 400 evaluations expected
    tracker.update("b", Progress(robots_target=10, evaluations=3))  # 3 of 400: under MEASURED_BASIS
    assert tracker.eta(10.0) == 40.0
    assert tracker.eta(60.0) == 60.0 * 397.0 / 3.0  # the estimate spent: the measured rate, however early
    tracker.update("b", Progress(robots_target=10, evaluations=6))  # 6 of 400: 1.5 %
    assert tracker.eta(10.0) == 10.0 * 394.0 / 6.0


def test_a_negative_interval_is_a_one_line_error(tmp_path, capsys):
    from asyncevo.cli import main
    from engine_helpers import trivial_toml

    (tmp_path / "cfg.toml").write_text(trivial_toml(6))
    (tmp_path / "sweep.toml").write_text('base = "cfg.toml"\n')
    assert main(["sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "out"), "--progress-every", "-1"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "asyncevo sweep: error: --progress-every -1: give a number of seconds, 0 or more"]
    assert not (tmp_path / "out").exists()
