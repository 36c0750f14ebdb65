"""The append-only run store: rows buffered, written as parquet segments, consolidated at the end.

While a run goes on, ``segments/<table>-<seq>.parquet`` pieces appear (each written to a temporary
name and renamed, so a segment is complete or absent; a ``.tmp`` left by a crash is ignored). At the
end the segments of each table are concatenated, sorted by the table's key and written as
``<table>.parquet``; ``evaluations.parquet`` gets the learner's ``novelty`` and ``objective`` joined in
and ``robots.parquet`` the ``removed_at`` of removed robots.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from pathlib import Path
from typing import Any

import polars as pl

from asyncevo import __version__
from asyncevo.errors import UserError
from asyncevo.record.schema import SORT_KEYS, TABLES

MANIFEST = "manifest.json"
CONFIG = "config.toml"
SEGMENTS = "segments"


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def read_manifest(run_dir: Path) -> dict[str, Any]:
    path = Path(run_dir) / MANIFEST
    if not path.is_file():
        raise UserError(f"{run_dir} is not a run directory (no {MANIFEST})")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise UserError(f"{path} is not valid JSON ({exc.msg}); the run directory is damaged") from None


# Segments are written every FLUSH_ROWS evaluations or FLUSH_SECONDS of real time, whichever comes
# first: the time bound limits what a crash can lose; the row bound only limits memory, and each
# segment costs a file per table (at 2000 rows, writing segments was 40 % of the engine's overhead).
FLUSH_ROWS = 20_000
FLUSH_SECONDS = 10.0

class RunStore:
    """Writes one run directory; every table is buffered and written as segments together."""

    def __init__(self, run_dir: Path, flush_rows: int | None = None, flush_seconds: float = FLUSH_SECONDS) -> None:
        """``flush_rows``: evaluations buffered before every table is written as a segment (default
        :data:`FLUSH_ROWS`; also every ``flush_seconds``)."""
        flush_rows = FLUSH_ROWS if flush_rows is None else flush_rows
        self.dir = Path(run_dir)
        self.flush_rows = flush_rows
        self.flush_seconds = flush_seconds
        self._buffers: dict[str, list[tuple]] = {t: [] for t in TABLES}
        self._seq: dict[str, int] = {t: 0 for t in TABLES}
        self._last_flush = time.monotonic()
        self.manifest: dict[str, Any] = {}
        self._t0 = time.monotonic()
        self._skip_evals: set[int] = set()

    # -- creation ---------------------------------------------------------------------------------
    def create(self, config_toml: str, seed: int, deterministic: bool, extra: dict[str, Any] | None = None) -> None:
        """Start a new run directory; refuses one that already holds a run (nothing is overwritten).

        The directory is assembled under a temporary name and renamed into place, so a crash leaves
        either no run or a complete empty one."""
        if self.dir.exists() and not self.dir.is_dir():
            raise UserError(f"output path {self.dir} exists and is not a directory")
        if (self.dir / MANIFEST).exists():
            raise UserError(f"output directory {self.dir} already holds a run; choose another --out (or resume it)")
        if self.dir.exists() and any(self.dir.iterdir()):
            raise UserError(f"output directory {self.dir} is not empty; choose a new or empty --out")
        self.dir.parent.mkdir(parents=True, exist_ok=True)
        staging = self.dir.parent / f".{self.dir.name}.creating-{os.getpid()}"
        if staging.exists():
            shutil.rmtree(staging)
        (staging / SEGMENTS).mkdir(parents=True)
        (staging / CONFIG).write_text(config_toml, encoding="utf-8")
        self.manifest = {
            "asyncevo_version": __version__,
            "seed": seed,
            "config_hash": hashlib.sha256(config_toml.encode("utf-8")).hexdigest(),
            "status": "running",
            "deterministic": deterministic,
            "counts": {},
            "wall_clock_s": 0.0,
            **(extra or {}),
        }
        (staging / MANIFEST).write_text(json.dumps(self.manifest, indent=2, sort_keys=True) + "\n", encoding="utf-8")
        try:
            os.replace(staging, self.dir)  # onto a missing or empty directory
        except OSError as exc:
            shutil.rmtree(staging, ignore_errors=True)
            raise UserError(f"cannot create run directory {self.dir}: {exc.strerror}") from None

    def reopen(self, recorded_eval_ids: set[int]) -> None:
        """Continue a run directory: keep its evaluation segments (the checkpoint), delete the derived
        tables' segments (the engine writes them again while it replays), never write an evaluation
        twice."""
        self.manifest = read_manifest(self.dir)
        self._t0 = time.monotonic() - float(self.manifest.get("wall_clock_s", 0.0))
        self.manifest["status"] = "running"
        self.manifest["resumed"] = int(self.manifest.get("resumed", 0)) + 1
        seg_dir = self.dir / SEGMENTS
        for table in TABLES:
            paths = sorted(seg_dir.glob(f"{table}-*.parquet"))
            if table == "evaluations":
                self._seq[table] = max((int(p.stem.split("-")[-1]) for p in paths), default=-1) + 1
            else:
                for path in paths:
                    path.unlink()
        self._skip_evals = set(recorded_eval_ids)
        self.write_manifest()

    def write_manifest(self) -> None:
        self.manifest["wall_clock_s"] = round(time.monotonic() - self._t0, 3)
        _atomic_write_text(self.dir / MANIFEST, json.dumps(self.manifest, indent=2, sort_keys=True) + "\n")

    # -- rows -------------------------------------------------------------------------------------
    def add(self, table: str, row: "dict[str, Any] | tuple") -> None:
        """Buffer one row: a dict by column name, or a tuple in the table's schema order."""
        if isinstance(row, dict):
            row = tuple(row[name] for name in TABLES[table])
        if table == "evaluations":
            if row[0] in self._skip_evals:
                return  # already in the checkpoint
            self._buffers[table].append(row)
            if len(self._buffers[table]) >= self.flush_rows:
                self.flush()  # every table at once: what is on disk stays a consistent prefix
            return
        self._buffers[table].append(row)

    def add_many(self, table: str, rows: "list[dict[str, Any]] | list[tuple]") -> None:
        for row in rows:
            self.add(table, row)

    def maybe_flush(self) -> None:
        """Write every buffer as a segment when ``flush_seconds`` have passed since the last flush."""
        if time.monotonic() - self._last_flush >= self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        for table in TABLES:
            self._flush_table(table)
        self._last_flush = time.monotonic()

    def _flush_table(self, table: str) -> None:
        rows = self._buffers[table]
        if not rows:
            return
        schema = TABLES[table]
        frame = pl.DataFrame(dict(zip(schema, map(list, zip(*rows)))), schema=schema)
        name = f"{table}-{self._seq[table]:06d}.parquet"
        tmp = self.dir / SEGMENTS / (name + ".tmp")
        frame.write_parquet(tmp, statistics=False)
        os.replace(tmp, self.dir / SEGMENTS / name)
        self._seq[table] += 1
        self._buffers[table] = []

    # -- the end ----------------------------------------------------------------------------------
    def finalize(self, status: str, counts: dict[str, Any]) -> None:
        """Flush, consolidate every table into ``<table>.parquet`` and mark the run ``status``."""
        self.flush()
        self.consolidate()
        self.manifest["status"] = status
        self.manifest["counts"] = counts
        self.write_manifest()

    def consolidate(self, frames: dict[str, pl.DataFrame] | None = None) -> None:
        """Write every ``<table>.parquet`` from the segments, or from ``frames`` already made from them
        (atomically, one table at a time)."""
        for table, frame in (frames or consolidated_frames(self.dir)).items():
            tmp = self.dir / f"{table}.parquet.tmp"
            frame.write_parquet(tmp, statistics=False)
            os.replace(tmp, self.dir / f"{table}.parquet")


def consolidated_frames(run_dir: Path) -> dict[str, pl.DataFrame]:
    """The consolidated tables as the segments make them: evaluations with their scores, robots with
    their removal times (``record/schema.py``'s ``CONSOLIDATED``)."""
    return join_consolidated({t: read_segments(run_dir, t) for t in TABLES})


def join_consolidated(frames: dict[str, pl.DataFrame]) -> dict[str, pl.DataFrame]:
    """The consolidated tables made of the per-table frames read from the segments."""
    return {
        "evaluations": frames["evaluations"].join(frames["scores"], on="eval_id", how="left"),
        "robots": frames["robots"].join(frames["removals"], on="robot_id", how="left"),
        "pool": frames["pool"],
        "trajectories": frames["trajectories"],
        "unfinished": frames["unfinished"],
    }


def read_segments(run_dir: Path, table: str) -> pl.DataFrame:
    """All complete segments of ``table`` concatenated and sorted by its key (empty frame if none)."""
    paths = sorted((Path(run_dir) / SEGMENTS).glob(f"{table}-*.parquet"))
    schema = TABLES[table]
    if not paths:
        return pl.DataFrame(schema=schema)
    frame = pl.concat([pl.read_parquet(p) for p in paths], how="vertical")
    return frame.sort(SORT_KEYS[table])
