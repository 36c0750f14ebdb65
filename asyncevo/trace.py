"""Reading evaluation-time traces in the reference framework's format: ``eval,id,start_us,end_us``
(one row per evaluation; ``id`` is the worker (core) that ran it, times in microseconds)."""

from __future__ import annotations

from pathlib import Path

import polars as pl

from asyncevo.errors import UserError

TRACE_COLUMNS = ("eval", "id", "start_us", "end_us")


def read_times_csv(path: Path) -> pl.DataFrame:
    """The trace as a frame with an added ``duration_s``; a missing file, missing columns, garbage
    or negative durations are a one-line UserError."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"trace file {path} does not exist")
    try:
        frame = pl.read_csv(path, infer_schema_length=0)
    except (pl.exceptions.ComputeError, pl.exceptions.NoDataError, UnicodeDecodeError) as exc:
        raise UserError(f"trace file {path} is not a readable CSV: {str(exc).splitlines()[0]}") from None
    frame = frame.rename({c: c.strip() for c in frame.columns})
    missing = [c for c in TRACE_COLUMNS if c not in frame.columns]
    if missing:
        raise UserError(f"trace file {path} lacks column(s) {', '.join(missing)}; expected header {','.join(TRACE_COLUMNS)}")
    try:
        frame = frame.select(pl.col(c).str.strip_chars().cast(pl.Int64, strict=True) for c in TRACE_COLUMNS)
    except pl.exceptions.InvalidOperationError:
        raise UserError(f"trace file {path} has non-integer values in {','.join(TRACE_COLUMNS)}") from None
    if frame.null_count().sum_horizontal().item():
        raise UserError(f"trace file {path} has empty cells")
    bad = frame.filter(pl.col("end_us") < pl.col("start_us"))
    if bad.height:
        raise UserError(f"trace file {path}: {bad.height} row(s) end before they start (first: eval {bad['eval'][0]})")
    return frame.with_columns(((pl.col("end_us") - pl.col("start_us")) / 1e6).alias("duration_s"))
