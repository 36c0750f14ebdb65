"""A consistent snapshot of a run directory that is being written, read without the writer's lock.

The writer (:class:`~asyncevo.record.store.RunStore`) flushes every table as a new segment, one table
after the other in :data:`~asyncevo.record.schema.TABLES` order, each segment written under a
temporary name and renamed into place (so a segment is either absent or complete). Reading the tables
in the *reverse* of that order makes every table read later at least as new as every table read
before it: the pool's robots are all in ``robots``, every robot's evaluations are in ``evaluations``,
every trajectory's robot is known. Nothing is written, no lock is taken, the writer is never blocked.
A segment deleted while it is read (a resume starting) makes the reader try again.
"""

from __future__ import annotations

from pathlib import Path

import polars as pl

from asyncevo.errors import UserError
from asyncevo.record.schema import TABLES
from asyncevo.record.store import join_consolidated, read_segments

ATTEMPTS = 5  # reads tried when segments vanish under the reader (a resume deleting derived segments)


def snapshot_frames(run_dir: str | Path) -> dict[str, pl.DataFrame]:
    """The consolidated tables (``record/schema.py``'s ``CONSOLIDATED``) of what ``run_dir``'s
    segments hold now, mutually consistent; a UserError if the segments keep vanishing."""
    for _ in range(ATTEMPTS):
        try:
            frames = {t: read_segments(Path(run_dir), t) for t in reversed(tuple(TABLES))}
        except (FileNotFoundError, pl.exceptions.ComputeError):
            continue
        return join_consolidated(frames)
    raise UserError(f"{run_dir}: its segments changed under every one of {ATTEMPTS} reads; try again")


def robots_entered(frames: dict[str, pl.DataFrame]) -> int:
    """How many robots had entered the parents' pool in ``frames`` (a snapshot's progress, robots)."""
    robots = frames["robots"]
    return int(robots.filter(pl.col("pool_index") >= 0).height)
