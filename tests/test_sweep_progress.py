"""A sweep's progress: runs done, failed and running, and the sweep's ETA."""

import io

from asyncevo.sweep_progress import SweepProgress


def test_lines_count_done_failed_running_and_give_an_eta():
    out = io.StringIO()
    tracker = SweepProgress(4, 2, estimate_real_s=100.0, stream=out)
    assert tracker.eta(10.0) == 90.0  # from the estimate before any run ended
    tracker.finished("a")
    tracker.failed("b", ValueError("broken\nmore"))
    assert tracker.running == 2 and tracker.failures == [("b", "broken")]
    assert tracker.eta(20.0) == 20.0  # 2 of 4 ended in 20 s
    lines = out.getvalue().splitlines()
    assert "[1/4 done, 0 failed, 2 running] a done" in lines[0]
    assert "[1/4 done, 1 failed, 2 running] b FAILED: broken" in lines[1] and "ETA" in lines[1]
