"""A one-line progress display for long runs (stderr): robots, the pool's fitness, virtual time,
evaluations/s, real time and an ETA.

The ETA is there from the first seconds: before the first robot enters the pool it comes from the
evaluations done against the run's expected evaluations (:mod:`asyncevo.estimate`); before the first
evaluation is done (a PyBullet warm-up) from the estimated CPU time. Rates and the ETA count real time
from the moment the display was made, so a warm-up is part of them. On a terminal the line is redrawn
in place; on a pipe or in a log a line is printed at once, then at most every ``every_s`` seconds, and
the final state once more only if it was not the last line printed.

While no evaluation has come back ``WARM_UP_NOTE_AFTER_S`` real seconds after the start, the line adds
the evaluator's ``WARM_UP_NOTE`` (its settings class's attribute: what a first call does, e.g. the
kinematic kernel compiling on a machine's first run), so a long silent start says why it is long.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO

from asyncevo.engine.driver import Progress

PIPE_EVERY_S = 5.0  # real seconds between lines on a pipe or in a log
TICK_S = 1.0  # real seconds between redraws while no progress arrives (a warm-up), when ticking
WARM_UP_NOTE_AFTER_S = 3.0  # real seconds without an evaluation before the evaluator's warm-up note is shown


def hms(seconds: float) -> str:
    """``h:mm:ss`` of a duration in seconds."""
    seconds = max(0, int(seconds))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h:d}:{m:02d}:{s:02d}"


def vtime(seconds: float) -> str:
    """A virtual time: ``6.96 s`` (hundredths) under 10 minutes, else ``h:mm:ss``."""
    return f"{max(0.0, seconds):.2f} s" if seconds < 600 else hms(seconds)


def run_fraction(p: Progress, expected_evaluations: float | None = None) -> float | None:
    """How far a run is (0..1; None: no basis yet): robots entered over the target once robots
    finish, else evaluations over the ``expected_evaluations`` (the run's estimate)."""
    by_evals = p.evaluations / expected_evaluations if expected_evaluations else None
    by_robots = p.robots_done / p.robots_target if p.robots_target and p.robots_done else None
    if by_evals is not None and by_evals < 1.0 and (by_robots is None or by_robots < 0.5):
        return by_evals if p.evaluations else None
    return by_robots


def warm_up_note(config: object) -> str:
    """The note of ``config``'s evaluator on what its first call does (its settings class's
    ``WARM_UP_NOTE``; "": none)."""
    from asyncevo.evaluators import EVALUATORS

    return getattr(EVALUATORS.settings(config.task.evaluator), "WARM_UP_NOTE", "")  # type: ignore[attr-defined]


class ProgressLine:
    """The progress display. ``expected_evaluations`` and ``expected_real_s`` (the run's estimate)
    give the ETA before robots finish; ``initial``: what the line shows until progress arrives;
    ``tick_s`` starts a thread redrawing the line every ``tick_s`` real seconds while nothing happens
    (None: no thread), paced by ``stop_event.wait(tick_s)`` (a ``threading.Event`` unless given: its
    ``set()`` ends the thread); ``every_s``: real seconds between lines on a pipe; ``warm_up_note``:
    shown while no evaluation is done ``WARM_UP_NOTE_AFTER_S`` seconds after the start ("": none)."""

    def __init__(self, label: str = "", stream: TextIO | None = None, every_s: float = PIPE_EVERY_S,
                 expected_evaluations: float | None = None, expected_real_s: float | None = None,
                 tick_s: float | None = None, initial: Progress | None = None,
                 stop_event: threading.Event | None = None, warm_up_note: str = "") -> None:
        self.warm_up_note = warm_up_note
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.every_s = every_s
        self.label = label
        self.expected_evaluations = expected_evaluations
        self.expected_real_s = expected_real_s
        self._t0 = time.monotonic()
        self._last: float | None = None  # monotonic time of the last printed line (None: none yet)
        self._printed: Progress | None = None  # the progress of the last line printed on a pipe
        self.initial = initial or Progress()  # shown while no progress has arrived (a warm-up); set before the thread starts
        self._shown = False
        self._latest: Progress | None = None
        self._lock = threading.Lock()
        self._stop = stop_event or threading.Event()
        self._thread: threading.Thread | None = None
        if tick_s:
            self._thread = threading.Thread(target=self._tick_loop, args=(tick_s,), daemon=True, name="asyncevo-progress")
            self._thread.start()

    def eta(self, p: Progress, real_s: float) -> float | None:
        """Real seconds left (None: no basis yet, or the estimate already spent before one)."""
        fraction = run_fraction(p, self.expected_evaluations)
        if fraction is not None and fraction > 0 and real_s > 0:
            return real_s * (1.0 - min(fraction, 1.0)) / fraction
        if self.expected_real_s is not None and real_s < self.expected_real_s:
            return self.expected_real_s - real_s
        return None  # an estimate overrun before any basis (a warm-up): no ETA rather than 0:00:00

    def format(self, p: Progress, real_s: float | None = None) -> str:
        """The line for ``p``; ``real_s``: real seconds since the start (default: the engine's own count)."""
        real_s = p.wall_s if real_s is None else real_s
        rate = p.evaluations / real_s if real_s > 0 else 0.0
        target = f"/{p.robots_target}" if p.robots_target else ""
        pool = ""
        if p.pool_mean_fitness is not None:
            pool = f"  pool mean {p.pool_mean_fitness:.3f} best {p.pool_best_fitness:.3f}"
        eta = self.eta(p, real_s)
        eta_text = "" if eta is None else f"  ETA {hms(eta)}" + ("" if p.evaluations else " (estimate)")
        warm_up = ""
        if self.warm_up_note and not p.evaluations and real_s >= WARM_UP_NOTE_AFTER_S:
            warm_up = f"  ({self.warm_up_note})"
        return (
            f"{self.label}robots {p.robots_done}{target}{pool}  virtual {vtime(p.virtual_time)}  "
            f"evals {p.evaluations} ({rate:.1f}/s)  real {hms(real_s)}{eta_text}{warm_up}"
        )

    def _real_s(self) -> float:
        return time.monotonic() - self._t0

    def _show(self, p: Progress) -> None:
        now = time.monotonic()
        line = self.format(p, max(self._real_s(), p.wall_s))
        if self.tty:
            self.stream.write("\r" + line.ljust(110))
            self.stream.flush()
            self._shown = True
        elif self._last is None or now - self._last >= self.every_s:
            print(line, file=self.stream, flush=True)
            self._printed = p
            self._last = now

    def __call__(self, p: Progress) -> None:
        with self._lock:
            self._latest = p
            self._show(p)

    def _tick_loop(self, tick_s: float) -> None:
        while not self._stop.wait(tick_s):
            with self._lock:
                self._show(self._latest or self.initial)

    def close(self) -> None:
        """End the display (on a pipe: print the final state, unless that was the last line)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        with self._lock:
            if self.tty and self._shown:
                self.stream.write("\n")
                self.stream.flush()
            elif not self.tty and self._latest is not None and not _same_state(self._latest, self._printed):
                print(self.format(self._latest, self._latest.wall_s), file=self.stream, flush=True)


def _same_state(a: Progress, b: Progress | None) -> bool:
    """Whether ``a`` and ``b`` say the same about the run (its robots, evaluations, virtual time)."""
    return b is not None and (a.robots_done, a.evaluations, a.virtual_time) == (b.robots_done, b.evaluations, b.virtual_time)


def run_progress(config: object, workers: int = 1, label: str = "") -> ProgressLine:
    """The display of a run of ``config``: the ETA from its estimate from the start, redrawn every
    second, and its evaluator's warm-up note."""
    from asyncevo.estimate import estimate_run

    est = estimate_run(config)
    real = None if est.cpu_s is None else est.cpu_s / max(1, workers)
    initial = Progress(robots_target=config.stop.robots)  # type: ignore[attr-defined]
    return ProgressLine(label, expected_evaluations=est.evaluations, expected_real_s=real, tick_s=TICK_S, initial=initial,
                        warm_up_note=warm_up_note(config))
