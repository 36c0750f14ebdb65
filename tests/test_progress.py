import io

from asyncevo.engine.driver import Progress
from asyncevo.progress import ProgressLine, hms


def test_hms():
    assert hms(0) == "0:00:00" and hms(3725.7) == "1:02:05" and hms(-3) == "0:00:00"


def test_progress_line_says_robots_virtual_time_rate_and_eta():
    line = ProgressLine(stream=io.StringIO()).format(Progress(robots_done=5, robots_target=20, evaluations=300, virtual_time=7200.0, wall_s=60.0))
    assert "robots 5/20" in line and "virtual 2:00:00" in line and "(5.0/s)" in line and "ETA 0:03:00" in line


def test_on_a_pipe_it_prints_now_and_then_and_the_final_state():
    out = io.StringIO()
    show = ProgressLine(stream=out, every_s=3600)
    show(Progress(robots_done=1, robots_target=4, evaluations=10, wall_s=1.0))
    show(Progress(robots_done=2, robots_target=4, evaluations=20, wall_s=2.0))
    show.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "robots 1/4" in lines[0] and "robots 2/4" in lines[1]


def test_the_first_line_comes_at_once_even_just_after_a_boot(monkeypatch):
    # time.monotonic() starts near 0 after a boot: the display must not wait for every_s to pass first
    import asyncevo.progress as progress

    from types import SimpleNamespace

    clock = iter([0.001, 0.002, 5.0, 11.0])
    monkeypatch.setattr(progress, "time", SimpleNamespace(monotonic=lambda: next(clock)))  # this module's clock only
    out = io.StringIO()
    show = ProgressLine(stream=out, every_s=10.0)
    for i in range(4):
        show(Progress(robots_done=i, robots_target=4, evaluations=10 * i, wall_s=1.0 + i))
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "robots 0/4" in lines[0] and "robots 3/4" in lines[1]


def test_the_engine_reports_progress_at_once_even_just_after_a_boot(monkeypatch):
    import asyncevo.engine.driver as driver
    from engine_helpers import small_config
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.learning.trivial import trivial_factory
    from asyncevo.executors.inline import InlineExecutor

    from types import SimpleNamespace

    monkeypatch.setattr(driver, "time", SimpleNamespace(monotonic=lambda: 0.0))  # the driver's clock, frozen near 0
    seen = []
    engine = driver.Engine(small_config(stop={"robots": 2}), InlineExecutor(TrivialEvaluator),
                           learner_factory=trivial_factory(), progress=seen.append)
    engine.run()
    assert len(seen) >= 2 and seen[0].evaluations <= 1  # the first report came with the first completion
