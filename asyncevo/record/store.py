"""The append-only run store: rows buffered, written as parquet segments, consolidated at the end.

While a run goes on, ``segments/<table>-<seq>.parquet`` pieces appear (each written to a temporary
name and renamed, so a segment is complete or absent; a ``.tmp`` left by a crash is ignored). At the
end the segments of each table are concatenated, sorted by the table's key and written as
``<table>.parquet``; ``evaluations.parquet`` gets the learner's ``novelty`` and ``objective`` joined in
and ``robots.parquet`` the ``removed_at`` of removed robots.
"""

from __future__ import annotations

import gc
import hashlib
import io
import json
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import polars as pl

from asyncevo import __version__
from asyncevo.errors import UserError
from asyncevo.record.disk import RecordsNotWritten, writing
from asyncevo.record.schema import SORT_KEYS, TABLES, pack_descriptors

MANIFEST = "manifest.json"
CONFIG = "config.toml"
SEGMENTS = "segments"


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with writing(path.parent, tmp):
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)


def write_frame(frame: pl.DataFrame, path: Path) -> str:
    """Write ``frame`` as parquet to ``path`` (no statistics); returns the sha256 of its bytes, hex
    (hashed in memory, not read back)."""
    buffer = io.BytesIO()
    frame.write_parquet(buffer, statistics=False)
    data = buffer.getvalue()
    path.write_bytes(data)
    return hashlib.sha256(data).hexdigest()


def file_sha256(path: Path) -> str:
    """The sha256 of a file's bytes, hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


SEGMENT_DIGEST = 32  # hex digits of the sha256 a segment's name carries


def segment_seq(path: Path) -> int:
    """The sequence number of ``segments/<table>-<seq>[.<sha256>].parquet``."""
    return int(path.name.split("-", 1)[1].split(".")[0])


def segment_intact(path: Path) -> bool:
    """Whether a segment's bytes match the checksum in its name (a segment written before names carried
    one has nothing to check and passes)."""
    parts = path.name.split(".")
    if len(parts) != 3:
        return True
    try:
        return file_sha256(path)[:SEGMENT_DIGEST] == parts[1]
    except OSError:
        return False


def is_torn_creation(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds only what a creation that never wrote its manifest leaves (a config, an
    empty segments folder): a run starting there clears it."""
    if (run_dir / MANIFEST).is_file() or not run_dir.is_dir():
        return False
    names = {p.name for p in run_dir.iterdir()}
    if not names or not names <= {CONFIG, CONFIG + ".tmp", MANIFEST + ".tmp", SEGMENTS}:
        return False
    return not ((run_dir / SEGMENTS).is_dir() and any((run_dir / SEGMENTS).iterdir()))


def _clear_torn_creation(run_dir: Path) -> None:
    """Remove what a creation that never wrote its manifest left (:func:`is_torn_creation`)."""
    if not is_torn_creation(run_dir):
        return
    names = {p.name for p in run_dir.iterdir()}
    for name in names:
        path = run_dir / name
        path.rmdir() if path.is_dir() else path.unlink()


def read_manifest(run_dir: Path) -> dict[str, Any]:
    path = Path(run_dir) / MANIFEST
    if not path.is_file():
        raise UserError(f"{run_dir} is not a run directory (no {MANIFEST})")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise UserError(f"{path} is not valid JSON ({exc.msg}); the run directory is damaged") from None
    except (RecursionError, UnicodeDecodeError):
        raise UserError(f"{path} is not a manifest asyncevo wrote; the run directory is damaged") from None


# Segments are written every flush_rows evaluations: a count, never a real-time clock, so that the same
# config and seed give the same segment files on any machine, executor or load (a clock made them
# depend on the machine's speed). The runner sets the count to about FLUSH_SECONDS of evaluations of
# the run's evaluator (runner.flush_rows_for: what a crash can lose), at most FLUSH_ROWS (memory, and a
# file per table a segment: at 2000 rows, writing segments was 40 % of the engine's overhead).
FLUSH_ROWS = 20_000
FLUSH_SECONDS = 10.0
# Rows of the segments a store wrote that it keeps as frames to consolidate from at the end (no segment
# read back, ~1 us per evaluation of bench study); past this many the frames are let go and the
# segments are read from disk instead (the same tables).
KEEP_ROWS = 2_000_000

class RunStore:
    """Writes one run directory; every table is buffered and written as segments together."""

    def __init__(self, run_dir: Path, flush_rows: int | None = None) -> None:
        """``flush_rows``: evaluations buffered before every table is written as a segment (default
        :data:`FLUSH_ROWS`)."""
        flush_rows = FLUSH_ROWS if flush_rows is None else flush_rows
        self.dir = Path(run_dir)
        self.flush_rows = flush_rows
        self._buffers: dict[str, list[tuple]] = {t: [] for t in TABLES}
        self._seq: dict[str, int] = {t: 0 for t in TABLES}
        self.manifest: dict[str, Any] = {}
        self._t0 = time.monotonic()
        self._skip_evals: set[int] = set()
        # the frames of every segment on disk when this store wrote them all (create; None: read them)
        self._written: dict[str, list[pl.DataFrame]] | None = None
        self._kept_rows = 0

    # -- creation ---------------------------------------------------------------------------------
    def create(self, config_toml: str, seed: int, deterministic: bool, extra: dict[str, Any] | None = None) -> None:
        """Start a new run directory; refuses one that already holds a run (nothing is overwritten).

        The directory itself is kept (its writer holds its lock, :mod:`asyncevo.record.lock`): the
        config and the segments folder are written into it and the manifest last, atomically, so a
        crash leaves either no run (what it left is cleared by the next ``create``) or a complete empty one."""
        if self.dir.exists() and not self.dir.is_dir():
            raise UserError(f"output path {self.dir} exists and is not a directory")
        if (self.dir / MANIFEST).is_file():
            raise UserError(f"output directory {self.dir} already holds a run; choose another --out (or resume it)")
        self.dir.mkdir(parents=True, exist_ok=True)
        _clear_torn_creation(self.dir)
        if any(self.dir.iterdir()):
            raise UserError(f"output directory {self.dir} is not empty; choose a new or empty --out")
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
        try:
            (self.dir / SEGMENTS).mkdir()
            _atomic_write_text(self.dir / CONFIG, config_toml)
            self.write_manifest()
        except (OSError, RecordsNotWritten) as exc:
            _clear_torn_creation(self.dir)
            why = exc.strerror if isinstance(exc, OSError) else str(exc).split(";")[0]
            raise UserError(f"cannot create run directory {self.dir}: {why}; nothing was recorded") from None
        self._written = {t: [] for t in TABLES}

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
                self._seq[table] = max((segment_seq(p) for p in paths), default=-1) + 1
            else:
                for path in paths:
                    path.unlink()
        self._skip_evals = set(recorded_eval_ids)
        earlier = self._skip_evals or self._seq["evaluations"] > 0  # evaluation segments of an earlier process
        self._written = None if earlier else {t: [] for t in TABLES}  # None: they are read at the end
        self.write_manifest()

    def write_manifest(self) -> None:
        self.manifest["wall_clock_s"] = round(time.monotonic() - self._t0, 3)
        _atomic_write_text(self.dir / MANIFEST, json.dumps(self.manifest, indent=2, sort_keys=True) + "\n")

    # -- rows -------------------------------------------------------------------------------------
    def add(self, table: str, row: "dict[str, Any] | tuple") -> None:
        """Buffer one row: a dict by column name, or a tuple in the table's schema order (an evaluation's
        ``descriptor`` packed, or its 8x8 visited matrix, packed when the segment is written)."""
        if isinstance(row, dict):
            row = tuple(row[name] for name in TABLES[table])
        if table == "evaluations":
            self._add_evaluation_row(row)  # not the public method: bench study times that one alone
            return
        self._buffers[table].append(row)

    def add_evaluation(self, row: tuple) -> None:
        """:meth:`add` of one ``evaluations`` row, a tuple in schema order: the engine's path once per evaluation
        (its own method, so that bench study times it apart from :meth:`add`)."""
        self._add_evaluation_row(row)

    def _add_evaluation_row(self, row: tuple) -> None:
        """Buffer one ``evaluations`` row (schema order) unless the checkpoint holds it already; written,
        with every table, once ``flush_rows`` are buffered."""
        if self._skip_evals and row[0] in self._skip_evals:
            return  # already in the checkpoint
        buffer = self._buffers["evaluations"]
        buffer.append(row)
        if len(buffer) >= self.flush_rows:
            self.flush()  # every table at once: what is on disk stays a consistent prefix

    def add_many(self, table: str, rows: "list[dict[str, Any]] | list[tuple]") -> None:
        """Buffer rows (as :meth:`add` does, each a dict or a tuple in schema order)."""
        if table == "evaluations":
            for row in rows:
                self.add(table, row)
            return
        if all(type(row) is tuple for row in rows):  # the engine's rows: in schema order already
            self._buffers[table].extend(rows)
            return
        names = TABLES[table]
        self._buffers[table].extend(tuple(row[n] for n in names) if isinstance(row, dict) else row for row in rows)

    def flush(self) -> None:
        """Write every buffer as a segment (the collector paused meanwhile: :func:`_collector_paused`)."""
        with _collector_paused():
            for table in TABLES:
                self._flush_table(table)

    def _flush_table(self, table: str) -> None:
        rows = self._buffers[table]
        if not rows:
            return
        schema = TABLES[table]
        columns = dict(zip(schema, map(list, zip(*rows))))
        if "descriptor" in columns:  # rows may carry visited matrices: packed here, a segment at once
            columns["descriptor"] = pack_descriptors(columns["descriptor"])
        frame = pl.DataFrame(columns, schema=schema)
        tmp = self.dir / SEGMENTS / f"{table}-{self._seq[table]:06d}.parquet.tmp"
        with writing(self.dir, tmp):
            name = f"{table}-{self._seq[table]:06d}.{write_frame(frame, tmp)[:SEGMENT_DIGEST]}.parquet"  # it proves itself
            os.replace(tmp, self.dir / SEGMENTS / name)
        self._seq[table] += 1
        self._buffers[table] = []
        self._keep(table, frame)

    def _keep(self, table: str, frame: pl.DataFrame) -> None:
        """Keep a written segment's frame for :meth:`finalize` (all of them let go past ``KEEP_ROWS``)."""
        if self._written is None:
            return
        self._kept_rows += frame.height
        if self._kept_rows > KEEP_ROWS:
            self._written = None
            return
        self._written[table].append(frame)

    def _written_frames(self) -> dict[str, pl.DataFrame] | None:
        """The consolidated tables made of the frames this store wrote as every segment on disk (what
        :func:`consolidated_frames` reads back from them), or None when it did not keep them all."""
        if self._written is None:
            return None
        return join_consolidated({t: table_frame(t, (parts[0] if len(parts) == 1 else pl.concat(parts)) if parts else None)
                                  for t, parts in self._written.items()})

    # -- the end ----------------------------------------------------------------------------------
    def finalize(self, status: str, counts: dict[str, Any]) -> None:
        """Flush, consolidate every table into ``<table>.parquet`` and mark the run ``status``."""
        with _collector_paused():
            self.flush()
            self.manifest["tables"] = self.consolidate(self._written_frames())
        self.manifest["status"] = status
        self.manifest["counts"] = counts
        self.write_manifest()

    def repair(self, frames: dict[str, pl.DataFrame]) -> None:
        """Write a complete run's tables again from ``frames`` (made from its checked segments); the
        manifest's checksums follow if the bytes differ (another polars writes other bytes)."""
        self.manifest = read_manifest(self.dir)
        self._t0 = time.monotonic() - float(self.manifest.get("wall_clock_s", 0.0))
        tables = self.consolidate(frames)
        if "tables" in self.manifest and tables != self.manifest["tables"]:
            self.manifest["tables"] = tables
            self.write_manifest()

    def consolidate(self, frames: dict[str, pl.DataFrame] | None = None) -> dict[str, dict[str, Any]]:
        """Write every ``<table>.parquet`` from the segments, or from ``frames`` already made from them
        (atomically, one table at a time); returns each table's rows and sha256 (for the manifest)."""
        tables: dict[str, dict[str, Any]] = {}
        for table, frame in (frames or consolidated_frames(self.dir)).items():
            tmp = self.dir / f"{table}.parquet.tmp"
            with writing(self.dir, tmp):
                tables[table] = {"rows": frame.height, "sha256": write_frame(frame, tmp)}
                os.replace(tmp, self.dir / f"{table}.parquet")
        return tables


@contextmanager
def _collector_paused() -> Iterator[None]:
    """No garbage collection inside the block (restored after it). Building segments and a run's tables
    makes many short-lived objects and no reference cycles: with the collector running, young
    collections (every 700 of them after a run, every 10 000 during one) and older ones every ten of
    those (about 2 us per evaluation of ``bench study``) would find nothing to free."""
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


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
    """All complete segments of ``table`` concatenated and sorted by its key (empty frame if none); a
    segment whose bytes fail the checksum in its name is a UserError naming it."""
    paths = sorted((Path(run_dir) / SEGMENTS).glob(f"{table}-*.parquet"))
    for path in paths:
        if not segment_intact(path):
            raise UserError(f"segment {path} fails its checksum (its bytes changed after it was written); "
                            "the run directory is damaged")
    # one read of every segment, in order (half the time of one read each)
    return table_frame(table, pl.read_parquet(paths) if paths else None)


def table_frame(table: str, rows: pl.DataFrame | None) -> pl.DataFrame:
    """``table``'s segment rows sorted by its key; its empty frame when there are none (``rows`` None)."""
    return pl.DataFrame(schema=TABLES[table]) if rows is None else rows.sort(SORT_KEYS[table])
