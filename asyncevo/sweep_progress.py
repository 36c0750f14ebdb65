"""A sweep's progress lines: runs done, failed and running, real time spent and the sweep's ETA.

Before the first run finishes the ETA comes from the sweep's estimate (:mod:`asyncevo.estimate`);
afterwards from the real time the finished runs took, shared over the job slots.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from asyncevo.progress import hms


class SweepProgress:
    """Counts a sweep's runs as they end and prints a line for each (``stream``, default stdout)."""

    def __init__(self, total: int, jobs: int, estimate_real_s: float | None = None, stream: TextIO | None = None,
                 show: bool = True) -> None:
        self.total, self.jobs = total, max(1, jobs)
        self.estimate_real_s = estimate_real_s
        self.stream = stream or sys.stdout
        self.show = show
        self.done = 0
        self.failures: list[tuple[str, str]] = []
        self._t0 = time.monotonic()

    @property
    def running(self) -> int:
        return min(self.jobs, self.total - self.done - len(self.failures))

    def eta(self, spent_s: float) -> float | None:
        """Real seconds until the sweep ends (None: no basis)."""
        ended = self.done + len(self.failures)
        if ended:
            return spent_s * (self.total - ended) / ended
        return None if self.estimate_real_s is None else max(self.estimate_real_s - spent_s, 0.0)

    def line(self, name: str, what: str, spent_s: float) -> str:
        eta = self.eta(spent_s)
        return (f"  [{self.done}/{self.total} done, {len(self.failures)} failed, {self.running} running] {name} {what}"
                f"  (real {hms(spent_s)}" + ("" if eta is None else f", ETA {hms(eta)}") + ")")

    def finished(self, name: str) -> None:
        self.done += 1
        self._print(name, "done")

    def failed(self, name: str, error: BaseException) -> None:
        first = (str(error).splitlines() or [type(error).__name__])[0]
        self.failures.append((name, first))
        self._print(name, f"FAILED: {first}")

    def _print(self, name: str, what: str) -> None:
        if self.show:
            print(self.line(name, what, time.monotonic() - self._t0), file=self.stream, flush=True)
