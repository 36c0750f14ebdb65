"""A one-line progress display for long runs (stderr): robots, virtual time, evaluations/s, ETA."""

from __future__ import annotations

import sys
import time
from typing import TextIO

from asyncevo.engine.driver import Progress


def hms(seconds: float) -> str:
    """``h:mm:ss`` of a duration in seconds."""
    seconds = max(0, int(seconds))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h:d}:{m:02d}:{s:02d}"


class ProgressLine:
    """Redraws one line on a terminal; on a pipe or file prints the first update at once, then a line
    at most every ``every_s`` seconds (never depends on how long the machine has been up)."""

    def __init__(self, label: str = "", stream: TextIO | None = None, every_s: float = 10.0) -> None:
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.every_s = every_s
        self.label = label
        self._last: float | None = None  # monotonic time of the last printed line (None: none yet)
        self._shown = False
        self._latest: Progress | None = None

    def format(self, p: Progress) -> str:
        rate = p.evaluations / p.wall_s if p.wall_s > 0 else 0.0
        eta = ""
        if p.robots_target and p.robots_done and p.wall_s > 0:
            left = p.wall_s * (p.robots_target - p.robots_done) / p.robots_done
            eta = f"  ETA {hms(left)}"
        target = f"/{p.robots_target}" if p.robots_target else ""
        return (
            f"{self.label}robots {p.robots_done}{target}  virtual {hms(p.virtual_time)}  "
            f"evals {p.evaluations} ({rate:.1f}/s)  wall {hms(p.wall_s)}{eta}"
        )

    def __call__(self, p: Progress) -> None:
        self._latest = p
        now = time.monotonic()
        if self.tty:
            self.stream.write("\r" + self.format(p).ljust(100))
            self.stream.flush()
            self._shown = True
        elif self._last is None or now - self._last >= self.every_s:
            self._last = now
            print(self.format(p), file=self.stream, flush=True)

    def close(self) -> None:
        """End the display (on a pipe: print the final state once more)."""
        if self.tty and self._shown:
            self.stream.write("\n")
            self.stream.flush()
        elif not self.tty and self._latest is not None:
            print(self.format(self._latest), file=self.stream, flush=True)
