import io
import threading
from types import SimpleNamespace

from asyncevo.engine.driver import Progress
from asyncevo.progress import ProgressLine, hms, run_progress, vtime


class Clock:
    def __init__(self, now: float = 0.001) -> None:
        self.now = now

    def monotonic(self) -> float:
        return self.now


def test_hms_and_virtual_time():
    assert hms(0) == "0:00:00" and hms(3725.7) == "1:02:05" and hms(-3) == "0:00:00"
    assert vtime(6.96) == "6.96 s" and vtime(0.0) == "0.00 s" and vtime(7200.0) == "2:00:00"


def test_progress_line_says_robots_pool_fitness_virtual_time_rate_and_eta():
    line = ProgressLine(stream=io.StringIO()).format(Progress(robots_done=5, robots_target=20, evaluations=300, virtual_time=7200.0, wall_s=60.0,
                                                              pool_mean_fitness=0.1234, pool_best_fitness=0.5))
    assert "robots 5/20" in line and "virtual 2:00:00" in line and "(5.0/s)" in line and "ETA 0:03:00" in line
    assert "pool mean 0.123 best 0.500" in line
    small = ProgressLine(stream=io.StringIO()).format(Progress(robots_done=1, robots_target=2, evaluations=3, virtual_time=6.96, wall_s=1.0))
    assert "virtual 6.96 s" in small


def test_the_eta_is_there_before_the_first_robot_and_before_the_first_evaluation():
    show = ProgressLine(stream=io.StringIO(), expected_evaluations=1000, expected_real_s=90.0)
    assert "ETA 0:01:30 (estimate)" in show.format(Progress(robots_target=20), 0.0)
    assert "ETA 0:01:30 (estimate)" not in show.format(Progress(robots_target=20), 30.0) and "ETA 0:01:00" in show.format(Progress(robots_target=20), 30.0)
    assert "ETA 0:00:30" in show.format(Progress(robots_target=20, evaluations=250), 10.0)  # 25 % of the expected evaluations in 10 s
    assert "ETA" not in show.format(Progress(robots_target=20), 120.0)  # the estimate spent in a warm-up: no basis, not 0:00:00


def test_on_a_pipe_it_prints_now_and_then_and_the_final_state_once(monkeypatch):
    import asyncevo.progress as progress

    clock = Clock()
    monkeypatch.setattr(progress, "time", SimpleNamespace(monotonic=clock.monotonic))
    out = io.StringIO()
    show = ProgressLine(stream=out, every_s=3600)
    show(Progress(robots_done=1, robots_target=4, evaluations=10, wall_s=1.0))
    show(Progress(robots_done=2, robots_target=4, evaluations=20, wall_s=2.0))
    show.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "robots 1/4" in lines[0] and "robots 2/4" in lines[1]
    out = io.StringIO()
    show = ProgressLine(stream=out, every_s=3600)
    show(Progress(robots_done=4, robots_target=4, evaluations=40, wall_s=1.0))
    show.close()
    assert len(out.getvalue().splitlines()) == 1  # the final state was the last line: no duplicate


def test_the_first_line_comes_at_once_even_just_after_a_boot(monkeypatch):
    # time.monotonic() starts near 0 after a boot: the display must not wait for every_s to pass first
    import asyncevo.progress as progress

    clock = Clock()
    monkeypatch.setattr(progress, "time", SimpleNamespace(monotonic=clock.monotonic))  # this module's clock only
    out = io.StringIO()
    show = ProgressLine(stream=out, every_s=10.0)
    for i, now in enumerate([0.001, 0.002, 5.0, 11.0]):
        clock.now = now
        show(Progress(robots_done=i, robots_target=4, evaluations=10 * i, wall_s=1.0 + i))
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "robots 0/4" in lines[0] and "robots 3/4" in lines[1]


class Ticks:
    """A stop event for the ticker that lets ``ticks`` ticks through at once (whatever the clock or
    the load), then waits, for real, until it is set."""

    def __init__(self, ticks: int) -> None:
        self.left, self.stopped = ticks, threading.Event()

    def wait(self, timeout: float | None = None) -> bool:
        if self.left > 0:
            self.left -= 1
            return False  # not stopped: the ticker redraws
        return self.stopped.wait()

    def set(self) -> None:
        self.stopped.set()


def test_while_nothing_arrives_the_ticker_keeps_the_line_going():
    """Two ticks, possibly before the constructor has even returned: each draws the initial state given
    to the constructor, with the estimate's ETA; closing waits for the ticker, so the lines are known."""
    out = io.StringIO()
    show = ProgressLine(stream=out, every_s=0.0, expected_real_s=60.0, tick_s=0.01, initial=Progress(robots_target=7), stop_event=Ticks(2))
    show.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and all("robots 0/7" in line and "(estimate)" in line for line in lines), lines


def test_a_run_display_knows_the_runs_estimate():
    from asyncevo.config import config_from_dict

    config = config_from_dict({"task": {"evaluator": "kinematic"}, "stop": {"robots": 10}})
    show = run_progress(config, workers=2)
    show.close()
    assert show.expected_evaluations and show.expected_real_s and show.initial.robots_target == 10


def test_the_engine_reports_progress_at_once_even_just_after_a_boot(monkeypatch):
    import asyncevo.engine.driver as driver
    from engine_helpers import small_config
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.learning.trivial import trivial_factory
    from asyncevo.executors.inline import InlineExecutor

    monkeypatch.setattr(driver, "time", SimpleNamespace(monotonic=lambda: 0.0))  # the driver's clock, frozen near 0
    seen = []
    from asyncevo.runner import engine_parts

    config = small_config(stop={"robots": 2})
    engine = driver.Engine(config, engine_parts(config, InlineExecutor(TrivialEvaluator), learner_factory=trivial_factory()),
                           progress=seen.append)
    engine.run()
    assert len(seen) >= 2 and seen[0].evaluations <= 1  # the first report came with the first completion
    assert seen[-1].pool_mean_fitness is not None and seen[-1].pool_best_fitness >= seen[-1].pool_mean_fitness


def test_a_long_start_without_evaluations_says_what_the_evaluator_is_doing():
    show = ProgressLine(stream=io.StringIO(), warm_up_note="compiling")
    waiting = Progress(robots_target=20)
    assert "(compiling)" not in show.format(waiting, 1.0)  # a normal start: no note yet
    assert show.format(waiting, 10.0).endswith("(compiling)")
    assert "(compiling)" not in show.format(Progress(robots_target=20, evaluations=1), 10.0)  # one is back: warmed up
    assert "(" not in ProgressLine(stream=io.StringIO()).format(waiting, 10.0).split("real")[-1]  # no note given: none shown


def test_a_run_gets_its_evaluators_warm_up_note():
    from asyncevo.config import config_from_dict
    from asyncevo.evaluators.kinematic_settings import KinematicSettings

    kinematic = run_progress(config_from_dict({"task": {"evaluator": "kinematic"}, "stop": {"robots": 10}}))
    kinematic.close()
    physics = run_progress(config_from_dict({"task": {"evaluator": "pybullet"}, "stop": {"robots": 10}}))
    physics.close()
    assert kinematic.warm_up_note == KinematicSettings.WARM_UP_NOTE and "compiles" in kinematic.warm_up_note
    assert physics.warm_up_note == ""
