"""A sweep's progress lines on stdout: a line when a run ends, and live lines while runs go on.

A run's line: runs done, failed and running, its name and ``done`` or ``FAILED: why``, real time spent
and the sweep's ETA. A live line (while at least one run is running): the same counts, the sweep's
robots done of all its robots and its evaluations (and evaluations per real second), each running
run's robots of its budget and virtual time, real time and ETA; while a run has no evaluation
``WARM_UP_NOTE_AFTER_S`` seconds after it started, its evaluator's warm-up note (the kinematic kernel
compiling on a machine's first run). A live line is printed at most every ``every_s`` real seconds
after the previous line of either kind, when something it counts changed since the last live line,
else every ``STILL_EVERY_S`` (a long warm-up or evaluation shows the sweep alive without filling a
log); every line is a whole line (no redraw), for a terminal, a log file and CI alike.

The ETA counts the running runs' partial progress (:func:`asyncevo.progress.run_fraction`, the same
fraction ``asyncevo run``'s line uses), each run weighted by its expected evaluations
(:mod:`asyncevo.estimate`): real time spent times the work left over the work done. Before any
work is done (``MEASURED_BASIS`` of it, or a run ended) it comes from the sweep's estimate while that
is not spent: the first evaluations' rate is mostly the runs' start-up.

The running runs report their :class:`~asyncevo.engine.driver.Progress` through :meth:`update`
(:mod:`asyncevo.sweep_jobs` forwards what each child's engine reports); :meth:`pulse` prints a live
line when one is due and says how long until the next could be.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TextIO

from asyncevo.engine.driver import Progress
from asyncevo.progress import TICK_S, WARM_UP_NOTE_AFTER_S, hms, run_fraction, vtime, warm_up_note

LIVE_EVERY_S = 15.0  # real seconds between a sweep's live lines at most (when something changed)
STILL_EVERY_S = 60.0  # real seconds between live lines while nothing changes (a warm-up, long evaluations): still alive
MEASURED_BASIS = 0.01  # work done (a fraction of the sweep's) from which the ETA is measured, not estimated
SHOWN_RUNNING = 3  # running runs named in a live line (the others counted)


@dataclass(frozen=True)
class PointPlan:
    """What a sweep's run is expected to do: its robots budget, its expected evaluations (None:
    unknown) and its evaluator's warm-up note ("": none)."""

    robots: int
    evaluations: float | None = None
    note: str = ""


def point_plans(configs: Mapping[str, Any]) -> dict[str, PointPlan]:
    """The plan of each run (name -> its config): ``stop.robots``, the estimate's evaluations, the note."""
    from asyncevo.estimate import estimate_run

    cache: dict[tuple, float] = {}
    return {name: PointPlan(int(c.stop.robots), estimate_run(c, cache).evaluations, warm_up_note(c)) for name, c in configs.items()}


@dataclass
class _Running:
    since: float  # clock time the run started (real s)
    latest: Progress | None = None


class SweepProgress:
    """Counts a sweep's runs and prints their lines (``stream``, default stdout; ``show=False``:
    nothing). ``plans``: each run's :class:`PointPlan` (robots and work of the whole sweep, warm-up
    notes); ``every_s``: real seconds between live lines at most; ``still_every_s``: between live lines
    while nothing changes (at least ``every_s``); ``clock``: real seconds (monotonic)."""

    def __init__(self, total: int, jobs: int, estimate_real_s: float | None = None, stream: TextIO | None = None,
                 show: bool = True, plans: Mapping[str, PointPlan] | None = None, every_s: float = LIVE_EVERY_S,
                 clock: Callable[[], float] = time.monotonic, still_every_s: float = STILL_EVERY_S) -> None:
        self.total, self.jobs = total, max(1, jobs)
        self.estimate_real_s = estimate_real_s
        self.stream = stream or sys.stdout
        self.show = show
        self.plans = dict(plans or {})
        self.every_s = every_s
        self.still_every_s = max(still_every_s, every_s)
        self.clock = clock
        self.done = 0
        self.failures: list[tuple[str, str]] = []
        self._by_evals = bool(self.plans) and all(p.evaluations for p in self.plans.values())
        self._running: dict[str, _Running] = {}
        self._ended = [0, 0, 0.0]  # the ended runs' robots, evaluations and work
        self._lock = threading.RLock()
        self._t0 = clock()
        self._last_line = self._t0  # clock time of the last line printed (the first live line comes every_s after the start)
        self._last_key: tuple | None = None  # what the last live line counted

    @property
    def running(self) -> int:
        return min(self.jobs, self.total - self.done - len(self.failures))

    def _weight(self, name: str) -> float:
        plan = self.plans.get(name)
        return float(plan.evaluations) if self._by_evals and plan is not None and plan.evaluations else 1.0

    def _work(self) -> tuple[float, float]:
        """(work done, all work): ended runs count whole, running ones by their fraction."""
        done = self._ended[2] + sum(self._weight(name) * min(run_fraction(r.latest, self._plan_evals(name)) or 0.0, 1.0)
                                    for name, r in self._running.items() if r.latest is not None)
        whole = sum(self._weight(n) for n in self.plans) if self._by_evals else float(self.total)
        return done, whole

    def _plan_evals(self, name: str) -> float | None:
        plan = self.plans.get(name)
        return None if plan is None else plan.evaluations

    def eta(self, spent_s: float) -> float | None:
        """Real seconds until the sweep ends (None: no basis, or the estimate spent before any work was
        done: a warm-up)."""
        with self._lock:
            done, whole = self._work()
            measured = spent_s * max(whole - done, 0.0) / done if done > 0 else None
            if done >= MEASURED_BASIS * whole or self._ended[2] > 0:
                return measured
            if self.estimate_real_s is not None and spent_s < self.estimate_real_s:
                return self.estimate_real_s - spent_s  # the first evaluations' rate still holds the points' start-up
            return measured

    def _counts(self, running: int) -> str:
        return f"[{self.done}/{self.total} done, {len(self.failures)} failed, {running} running]"

    def _timing(self, spent_s: float) -> str:
        eta = self.eta(spent_s)
        return f"  (real {hms(spent_s)}" + ("" if eta is None else f", ETA {hms(eta)}") + ")"

    def line(self, name: str, what: str, spent_s: float) -> str:
        return f"  {self._counts(self.running)} {name} {what}" + self._timing(spent_s)

    # -- the runs' lives ------------------------------------------------------------------------
    def started(self, name: str) -> None:
        """Run ``name`` has started."""
        with self._lock:
            self._running[name] = _Running(self.clock())

    def update(self, name: str, progress: Progress) -> None:
        """The latest progress run ``name``'s engine reported."""
        with self._lock:
            self._running.setdefault(name, _Running(self.clock())).latest = progress

    def _end(self, name: str) -> None:
        entry = self._running.pop(name, None)
        latest = entry.latest if entry is not None else None
        if latest is not None:
            self._ended[0] += latest.robots_done
            self._ended[1] += latest.evaluations
        self._ended[2] += self._weight(name)

    def finished(self, name: str) -> None:
        with self._lock:
            self.done += 1
            self._end(name)
            self._print(self.line(name, "done", self.clock() - self._t0))

    def failed(self, name: str, error: BaseException) -> None:
        first = (str(error).splitlines() or [type(error).__name__])[0]
        with self._lock:
            self.failures.append((name, first))
            self._end(name)
            self._print(self.line(name, f"FAILED: {first}", self.clock() - self._t0))

    def _print(self, text: str) -> None:
        if self.show:
            self._last_line = self.clock()
            print(text, file=self.stream, flush=True)

    # -- live lines -----------------------------------------------------------------------------
    def _warming(self, name: str, r: _Running) -> str:
        """Run ``name``'s warm-up note while it has no evaluation ("": none, or it has one)."""
        plan = self.plans.get(name)
        return plan.note if plan is not None and not (r.latest and r.latest.evaluations) else ""

    def _note(self, now: float) -> str:
        """The warm-up note of the first running run with no evaluation WARM_UP_NOTE_AFTER_S after its start."""
        for name, r in self._running.items():
            note = self._warming(name, r)
            if note and now - r.since >= WARM_UP_NOTE_AFTER_S:
                return f"{name}: {note}"
        return ""

    def _key(self, now: float) -> tuple:
        """What a live line counts, to tell whether anything changed since the last one."""
        latest = [(n, r.latest.robots_done, r.latest.evaluations) if r.latest else (n,) for n, r in self._running.items()]
        return self.done, len(self.failures), tuple(latest), self._note(now)

    def live_line(self, now: float | None = None) -> str:
        """The live line at clock time ``now`` (default: the clock's)."""
        with self._lock:
            now = self.clock() if now is None else now
            spent = now - self._t0
            latest = [r.latest for r in self._running.values() if r.latest is not None]
            robots = self._ended[0] + sum(p.robots_done for p in latest)
            evals = self._ended[1] + sum(p.evaluations for p in latest)
            of = f"/{sum(p.robots for p in self.plans.values())}" if self.plans else ""
            runs = [self._run_text(name, r) for name, r in list(self._running.items())[:SHOWN_RUNNING]]
            more = len(self._running) - SHOWN_RUNNING
            note = self._note(now)
            return (f"  {self._counts(len(self._running))} robots {robots}{of}, evals {evals} ({evals / spent if spent > 0 else 0.0:.1f}/s); "
                    f"running {', '.join(runs)}{f' and {more} more' if more > 0 else ''}"
                    + self._timing(spent) + (f"  ({note})" if note else ""))

    def _run_text(self, name: str, r: _Running) -> str:
        p = r.latest
        if p is None or not p.evaluations:
            return f"{name} starting"
        target = p.robots_target or (self.plans[name].robots if name in self.plans else 0)
        return f"{name} {p.robots_done}{f'/{target}' if target else ''} robots (virtual {vtime(p.virtual_time)})"

    def pulse(self) -> float | None:
        """Print a live line if one is due; returns the real seconds until the next could be (None:
        not before something changes)."""
        with self._lock:
            if not self.show or not self._running:
                return None
            now = self.clock()
            due = self._last_line + self.every_s - now
            key = self._key(now)
            if (key != self._last_key and due <= 0) or now - self._last_line >= self.still_every_s:
                self._last_key = key
                self._print(self.live_line(now))
                return self._wait_s(self.clock())
            return self._wait_s(now)

    def _wait_s(self, now: float) -> float | None:
        due = max(self._last_line + self.every_s - now, 0.0)
        if due == math.inf:
            return None  # every_s = inf: no live line at all
        if self._key(now) != self._last_key:
            return due
        notes = [r.since + WARM_UP_NOTE_AFTER_S - now for name, r in self._running.items()
                 if self._warming(name, r) and now - r.since < WARM_UP_NOTE_AFTER_S]
        soonest = min([self._last_line + self.still_every_s - now, *notes])
        return None if soonest == math.inf else max(due, soonest, 0.0)

    @contextmanager
    def ticking(self, tick_s: float = TICK_S) -> Iterator[None]:
        """Within: a thread calls :meth:`pulse` every ``tick_s`` real seconds (for runs in this process,
        whose engine only calls :meth:`update`). A closed stdout ends the thread quietly: the main
        thread's next line meets it and ends the sweep the usual way."""
        if not self.show:
            yield
            return
        stop = threading.Event()

        def loop() -> None:
            try:
                while not stop.wait(tick_s):
                    self.pulse()
            except (BrokenPipeError, ValueError):  # a closed stdout (ValueError: a closed stream object)
                pass

        thread = threading.Thread(target=loop, daemon=True, name="asyncevo-sweep-progress")
        thread.start()
        try:
            yield
        finally:
            stop.set()
            thread.join()
