"""A sweep's local jobs: each point runs in its own child process, at most ``jobs`` at a time.

The parent starts a child only when a slot is free, so a point that was never started is simply not
started when the sweep stops (no queue inside a worker pool that would go on by itself). Each child
dies with the parent (:func:`asyncevo.interrupts.child_setup`, SIGTERM on parent death) and turns
SIGTERM into a clean stop: its run flushes, marks itself ``interrupted`` and releases its lock. When
the sweep ends for any reason (a signal, a closed stdout, a failed point) the children still running
get SIGTERM and are waited for, so no process of the sweep outlives it.

With a ``watch`` (:class:`~asyncevo.sweep_progress.SweepProgress`), each child sends what its run's
engine reports (a :class:`~asyncevo.engine.driver.Progress`, at most every 0.5 s real time) through
the pipe its end message takes, and the parent, waiting on the pipes and the children at once, hands
them to ``watch.update`` and calls ``watch.pulse()`` (a live line when due) at the time it asks for.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any, Protocol

from asyncevo.engine.driver import Progress
from asyncevo.errors import UserError
from asyncevo.interrupts import delivered, raise_if_swallowed, sigint_blocked, stop_helper_processes


class Watch(Protocol):
    """What follows the running points (:class:`~asyncevo.sweep_progress.SweepProgress`)."""

    def started(self, name: str) -> None: ...
    def update(self, name: str, progress: Progress) -> None: ...
    def pulse(self) -> float | None: ...  # real seconds until it wants to be called again (None: at the next event)


def _child(conn: Connection, parent_pid: int, config: Any, out: str, report: bool = False) -> None:
    from asyncevo.interrupts import Interrupted, child_setup

    try:  # a SIGTERM the moment its handler is set (the sweep stopping) is this point's interruption
        child_setup(parent_pid, death_signal=signal.SIGTERM, handle_term=True)
        from asyncevo.runner import run

        run(config, out, executor="inline", progress=(lambda p: _to_parent(conn, p)) if report else None)
    except UserError as exc:
        _to_parent(conn, str(exc))
        sys.exit(2)
    except Interrupted as exc:
        _to_parent(conn, "interrupted")
        sys.exit(exc.exit_code)
    except Exception as exc:  # reported by the parent as the point's failure, in one line
        _to_parent(conn, f"{type(exc).__name__}: {exc}")
        sys.exit(1)
    _to_parent(conn, None)


def _to_parent(conn: Connection, message: Any) -> None:
    """A message to the parent (a Progress, or the end message: None for success); lost quietly when the
    parent, stopping, has closed the pipe."""
    try:
        conn.send(message)
    except OSError:
        pass


@dataclass
class _Child:
    proc: Any
    point: Any
    reader: Connection
    message: str | None = None  # its end message (None: success, or none came)
    open: bool = True  # its pipe not yet at its end

    def drain(self, watch: Watch | None) -> None:
        """Read what the child has sent so far: progress to ``watch``, its end message kept."""
        try:
            while self.open and self.reader.poll():
                message = self.reader.recv()
                if isinstance(message, Progress):
                    if watch is not None:
                        watch.update(self.point.name, message)
                else:
                    self.message = message
        except (EOFError, OSError):
            self.open = False


def run_points(points: Sequence[Any], out: Path, jobs: int, on_done: Callable[[Any], None],
               on_failed: Callable[[Any, str], None] | None = None, watch: Watch | None = None) -> None:
    """Run every point (``.name``, ``.config``) into ``out / name``, ``jobs`` at a time; ``on_done(point)``
    after each success. A failed point: with ``on_failed``, ``on_failed(point, message)`` and the other
    points go on; without, the sweep stops once the running ones are finished (a UserError naming it).
    An interruption stops the running ones at once (SIGTERM) and starts nothing new. ``watch``: told
    of each start and of the children's progress, pulsed while they run (see the module docstring)."""
    ctx = get_context("spawn")
    queue = list(points)
    running: dict[Any, _Child] = {}  # by the process's sentinel
    failure = None
    interruptions = delivered()  # one raised later, yet the sweep still going on: it was swallowed
    try:
        while queue or running:
            raise_if_swallowed(interruptions)
            while queue and failure is None and len(running) < jobs:
                point = queue.pop(0)
                reader, writer = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(writer, os.getpid(), point.config, str(out / point.name), watch is not None),
                                   name=f"asyncevo-sweep-{point.name}")
                with sigint_blocked():
                    proc.start()
                writer.close()
                running[proc.sentinel] = _Child(proc, point, reader)
                if watch is not None:
                    watch.started(point.name)
            if not running:
                break
            timeout = watch.pulse() if watch is not None else None
            pipes = {child.reader: child for child in running.values() if child.open}
            for ready in wait([*running, *pipes], timeout):
                if ready in pipes:
                    pipes[ready].drain(watch)
                elif ready in running:
                    child = running.pop(ready)
                    child.proc.join()
                    child.drain(watch)
                    child.reader.close()
                    failure = _settle(child, on_done, on_failed, failure)
        if failure is not None:
            raise UserError(failure + "; the other points' records are kept (run the sweep again to go on)")
    finally:
        _stop(running.values())


def _settle(child: _Child, on_done: Callable[[Any], None], on_failed: Callable[[Any, str], None] | None,
            failure: str | None) -> str | None:
    """Report an ended child's point done or failed; returns the sweep's failure (the first, without ``on_failed``)."""
    point, code = child.point, child.proc.exitcode
    if code == 0:
        on_done(point)
    elif on_failed is not None:
        on_failed(point, child.message or f"its process ended with exit code {code}")
    elif failure is None:
        return f"sweep point {point.name}: {child.message or f'its process ended with exit code {code}'}"
    return failure


def _stop(children: Any) -> None:
    """SIGTERM every child still running, then wait for each (its run marks itself interrupted). Their
    pipes are closed first, so none can block on a full pipe that nobody reads any more."""
    children = list(children)
    for child in children:
        if child.proc.is_alive():
            child.proc.terminate()
    for child in children:
        child.reader.close()
    for child in children:
        child.proc.join()
    stop_helper_processes()
