"""A sweep's local jobs: each point runs in its own child process, at most ``jobs`` at a time.

The parent starts a child only when a slot is free, so a point that was never started is simply not
started when the sweep stops (no queue inside a worker pool that would go on by itself). Each child
dies with the parent (:func:`asyncevo.interrupts.child_setup`, SIGTERM on parent death) and turns
SIGTERM into a clean stop: its run flushes, marks itself ``interrupted`` and releases its lock. When
the sweep ends for any reason (a signal, a closed stdout, a failed point) the children still running
get SIGTERM and are waited for, so no process of the sweep outlives it.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable, Sequence
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from asyncevo.errors import UserError
from asyncevo.interrupts import sigint_blocked, stop_helper_processes


def _child(conn: Connection, parent_pid: int, config: Any, out: str) -> None:
    from asyncevo.interrupts import Interrupted, child_setup

    child_setup(parent_pid, death_signal=signal.SIGTERM, handle_term=True)
    try:
        from asyncevo.runner import run

        run(config, out, executor="inline")
    except UserError as exc:
        conn.send(str(exc))
        sys.exit(2)
    except Interrupted as exc:
        conn.send("interrupted")
        sys.exit(exc.exit_code)
    except Exception as exc:  # reported by the parent as the point's failure, in one line
        conn.send(f"{type(exc).__name__}: {exc}")
        sys.exit(1)
    conn.send(None)


def run_points(points: Sequence[Any], out: Path, jobs: int, on_done: Callable[[Any], None],
               on_failed: Callable[[Any, str], None] | None = None) -> None:
    """Run every point (``.name``, ``.config``) into ``out / name``, ``jobs`` at a time; ``on_done(point)``
    after each success. A failed point: with ``on_failed``, ``on_failed(point, message)`` and the other
    points go on; without, the sweep stops once the running ones are finished (a UserError naming it).
    An interruption stops the running ones at once (SIGTERM) and starts nothing new."""
    ctx = get_context("spawn")
    queue = list(points)
    running: dict[Any, tuple[Any, Any, Connection]] = {}
    failure = None
    try:
        while queue or running:
            while queue and failure is None and len(running) < jobs:
                point = queue.pop(0)
                reader, writer = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(writer, os.getpid(), point.config, str(out / point.name)),
                                   name=f"asyncevo-sweep-{point.name}")
                with sigint_blocked():
                    proc.start()
                writer.close()
                running[proc.sentinel] = (proc, point, reader)
            if not running:
                break
            for sentinel in wait(list(running)):
                proc, point, reader = running.pop(sentinel)
                proc.join()
                message = reader.recv() if reader.poll() else None
                reader.close()
                if proc.exitcode == 0:
                    on_done(point)
                elif on_failed is not None:
                    on_failed(point, message or f"its process ended with exit code {proc.exitcode}")
                elif failure is None:
                    failure = f"sweep point {point.name}: {message or f'its process ended with exit code {proc.exitcode}'}"
        if failure is not None:
            raise UserError(failure + "; the other points' records are kept (run the sweep again to go on)")
    finally:
        _stop(running.values())


def _stop(children: Any) -> None:
    """SIGTERM every child still running, then wait for each (its run marks itself interrupted)."""
    children = list(children)
    for proc, _, _ in children:
        if proc.is_alive():
            proc.terminate()
    for proc, _, reader in children:
        proc.join()
        reader.close()
    stop_helper_processes()
