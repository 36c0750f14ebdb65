"""Reading evaluation-time traces in the reference framework's format: ``eval,id,start_us,end_us``
(one row per evaluation; ``id`` is the worker (core) that ran it, times in microseconds)."""

from __future__ import annotations

from pathlib import Path

import polars as pl

from asyncevo.errors import UserError

TRACE_COLUMNS = ("eval", "id", "start_us", "end_us")


# ids and microsecond times in a trace are at most 1e15 (31.7 years of microseconds): past that a
# value is not a time a cluster recorded but a corrupted or foreign file
MAX_TRACE_VALUE = 10**15


def read_times_csv(path: Path) -> pl.DataFrame:
    """The trace as a frame with an added ``duration_s``; a missing file, missing columns, garbage
    or negative durations are a one-line UserError."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"trace file {path} is a directory; give a times.csv file")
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
    text = frame.select(pl.col(c).str.strip_chars() for c in TRACE_COLUMNS).with_row_index("row")
    for c in TRACE_COLUMNS:
        empty = text.filter(pl.col(c).is_null() | (pl.col(c) == ""))
        if empty.height:
            raise UserError(f"trace file {path} has an empty {c} cell on line {int(empty['row'][0]) + 2}")
        bad = text.filter(~pl.col(c).str.contains(r"^[+-]?[0-9]+$"))
        if bad.height:
            raise UserError(f"trace file {path}, line {int(bad['row'][0]) + 2}: {c} = {bad[c][0]!r} is not an integer")
        huge = text.filter(pl.col(c).cast(pl.Int64, strict=False).is_null())
        if huge.height:
            raise UserError(f"trace file {path}, line {int(huge['row'][0]) + 2}: {c} = {huge[c][0]} is past the 64-bit integer range")
    frame = text.select("row", *(pl.col(c).cast(pl.Int64) for c in TRACE_COLUMNS))
    for c in TRACE_COLUMNS:
        bad = frame.filter((pl.col(c) < 0) | (pl.col(c) > MAX_TRACE_VALUE))
        if bad.height:
            unit = " microseconds" if c.endswith("_us") else ""
            raise UserError(f"trace file {path}, line {int(bad['row'][0]) + 2}: {c} = {bad[c][0]}{unit} is outside 0 .. {MAX_TRACE_VALUE:.0e}")
    bad = frame.filter(pl.col("end_us") < pl.col("start_us"))
    if bad.height:
        raise UserError(f"trace file {path}: {bad.height} row(s) end before they start (first: eval {bad['eval'][0]}, line {int(bad['row'][0]) + 2})")
    frame = frame.drop("row")
    return frame.with_columns(((pl.col("end_us") - pl.col("start_us")) / 1e6).alias("duration_s"))
