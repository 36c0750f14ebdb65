"""One reader of a run directory: its manifest, its config (hash-checked) and its tables (schema-checked).

Replay, resume, sweep summaries, reports and ``show --run`` all read through :class:`RunDir`, so a
damaged or foreign directory gets the same one-line :class:`~asyncevo.errors.UserError` everywhere,
and the contract (``record/schema.py``) is checked in one place.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import polars as pl

from asyncevo.errors import UserError
from asyncevo.record.lock import writer_of
from asyncevo.record.schema import CONSOLIDATED
from asyncevo.record.store import CONFIG, MANIFEST, file_sha256, read_manifest

if TYPE_CHECKING:
    from asyncevo.body.plan import BodyPlan


_MANIFEST_KINDS: dict[str, Any] = {"status": str, "config_hash": str, "counts": dict, "tables": dict, "inputs": dict,
                                   "wall_clock_s": (int, float)}
_KIND_NAMES = {str: "string", dict: "object"}


class RunDir:
    """A run directory, read lazily: ``.manifest``, ``.config_text`` / ``.config`` (checked against the
    manifest's hash), ``.table(name)`` (columns and types checked against the schema)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_dir():
            raise UserError(f"{self.path} does not exist or is not a directory")
        if not (self.path / MANIFEST).is_file():
            raise UserError(f"{self.path} is not a run directory (no {MANIFEST})")
        self._tables: dict[str, pl.DataFrame] = {}

    @property
    def name(self) -> str:
        return self.path.name

    @cached_property
    def manifest(self) -> dict[str, Any]:
        manifest = read_manifest(self.path)
        if not isinstance(manifest, dict):
            raise UserError(f"{self.path / MANIFEST} is not a JSON object; the run directory is damaged")
        for key, kind in _MANIFEST_KINDS.items():  # every reader trusts these fields' kinds: checked once, here
            if key in manifest and (not isinstance(manifest[key], kind) or isinstance(manifest[key], bool)):
                raise UserError(f"{self.path / MANIFEST}: {key} = {json.dumps(manifest[key])[:60]} is not a JSON "
                                f"{_KIND_NAMES.get(kind, 'number')}, as asyncevo writes it; the run directory is damaged")
        return manifest

    def recorded(self, key: str, within: str | None = None) -> float | None:
        """The number the manifest recorded under ``key`` (in its ``within`` object, e.g. ``"counts"``),
        None when it recorded none: a reader shows "not recorded", never a made-up 0; a value that is
        not a number is a UserError naming it (the directory is damaged)."""
        where = self.manifest if within is None else self.manifest.get(within, {})
        value = where.get(key) if isinstance(where, dict) else None
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            name = key if within is None else f"{within}.{key}"
            raise UserError(f"{self.path / MANIFEST}: {name} = {json.dumps(value)[:60]} is not a JSON number, as "
                            "asyncevo writes it; the run directory is damaged")
        return float(value)

    @property
    def real_time_s(self) -> float | None:
        """The run's real (wall-clock) seconds, over all its processes, once it is complete; None before
        (a run being written holds only the time of its last manifest write, 0.0 at its start) or where
        the run recorded none: never a made-up figure."""
        return self.recorded("wall_clock_s") if self.complete else None

    @property
    def status(self) -> str:
        return str(self.manifest.get("status"))

    @property
    def complete(self) -> bool:
        return self.status == "complete"

    def require_complete(self) -> "RunDir":
        """This run directory, if its run is complete; else a UserError saying how to finish it."""
        if not self.complete:
            writer = writer_of(self.path)
            if writer is not None:
                raise UserError(f"{self.path} is still being written by process {writer or '?'} (status {self.status!r}); "
                                "its records are incomplete: read it once the run has finished")
            raise UserError(f"{self.path} is not a complete run (status {self.status!r}); finish it first with: asyncevo resume {self.path}")
        return self

    def count_mismatches(self, frames: dict[str, pl.DataFrame] | None = None) -> list[str]:
        """Where the consolidated tables (or ``frames``, tables made from the segments) disagree with the
        manifest (a truncated, replaced or changed table), one sentence each; empty when they agree.
        Every table is checked against the rows and sha256 the manifest recorded (``tables``); a run
        recorded before those were kept is checked on its evaluations' and robots' counts."""
        expected = self._expected_tables()
        out = []
        for table, want in expected.items():
            path = self.path / f"{table}.parquet"
            changed = frames is None and bool(want.get("sha256")) and path.is_file() and file_sha256(path) != want["sha256"]
            try:  # the row count is in the file's footer: damaged data pages are not read
                rows = frames[table].height if frames is not None else (
                    pl.scan_parquet(path).select(pl.len()).collect().item())
            except (KeyboardInterrupt, SystemExit):
                raise
            except BaseException:  # noqa: BLE001 -- damaged bytes can make the reader panic (not an Exception)
                rows = None
            if rows != want["rows"]:
                out.append(f"{table}.parquet holds {'no readable table' if rows is None else f'{rows} rows'}, the manifest counts {want['rows']}")
            elif changed:
                out.append(f"{table}.parquet is not the table this run wrote (its sha256 differs from the manifest's)")
        return out

    def _expected_tables(self) -> dict[str, dict[str, Any]]:
        tables = self.manifest.get("tables")
        if isinstance(tables, dict) and tables:
            return {t: v for t, v in tables.items() if isinstance(v, dict) and "rows" in v}
        counts = self.manifest.get("counts", {})
        old = {"evaluations": counts.get("evaluations"), "robots": counts.get("robots_born")}
        return {t: {"rows": n} for t, n in old.items() if n is not None}

    @cached_property
    def config_text(self) -> str:
        """The resolved ``config.toml``, checked against the hash the manifest recorded at the start."""
        path = self.path / CONFIG
        if not path.is_file():
            raise UserError(f"{self.path} has no {CONFIG}; the run directory is damaged")
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            raise UserError(f"{path} is not a text file; the run directory is damaged") from None
        recorded = self.manifest.get("config_hash")
        if recorded is not None and hashlib.sha256(text.encode("utf-8")).hexdigest() != recorded:
            raise UserError(f"{path} was changed after the run started (its hash differs from the manifest's)")
        return text

    @cached_property
    def raw_config(self) -> dict[str, Any]:
        """The recorded config as a dict in today's layout (a config.toml written in an older layout
        reads as today's writes it: :func:`asyncevo.profiles.current_layout`), so runs of several
        versions compare key by key."""
        from asyncevo.config import parse_toml
        from asyncevo.profiles import current_layout

        return current_layout(parse_toml(self.config_text, self.path / CONFIG))

    @cached_property
    def config(self) -> Any:
        """The run's :class:`~asyncevo.config.RunConfig`, as it ran (:func:`asyncevo.profiles.recorded_config`:
        an older layout read, defaults changed since filled in as they were)."""
        from asyncevo.config import config_from_dict
        from asyncevo.profiles import recorded_config

        return config_from_dict(recorded_config(self.raw_config))

    def table(self, name: str, checksum: bool = True) -> pl.DataFrame:
        """The consolidated ``<name>.parquet``, read once and kept; a UserError when it is missing,
        unreadable, lacks a column of ``record/schema.py`` (or has it with another type), or (``checksum``)
        of a complete run, is not the file the manifest's sha256 names."""
        if name in self._tables:
            return self._tables[name]
        schema = CONSOLIDATED.get(name)
        if schema is None:
            raise UserError(f"unknown run table {name!r}; the tables are {', '.join(CONSOLIDATED)}")
        self.require_tables([name])
        path = self.path / f"{name}.parquet"
        want = self._expected_tables().get(name, {}).get("sha256") if self.complete and checksum else None
        if want and file_sha256(path) != want:
            raise UserError(f"{path} is not the table this run wrote (its sha256 differs from the manifest's); "
                            f"restore it from the segments with: asyncevo resume {self.path}")
        try:
            frame = pl.read_parquet(path)
        except (pl.exceptions.PolarsError, OSError) as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise UserError(f"{path} is not a readable parquet file ({first})") from None
        for column, dtype in schema.items():
            if column not in frame.columns:
                raise UserError(f"{path} has no column {column}; was it written by another asyncevo version?")
            if frame.schema[column] != dtype:
                raise UserError(f"{path}: column {column} is {frame.schema[column]}, expected {dtype}; the run directory is damaged")
        self._tables[name] = frame
        return frame

    def robot(self, robot_id: int, flag: str = "robot") -> dict[str, Any]:
        """Robot ``robot_id``'s row of the robots table (a dict of its columns); a UserError naming
        ``flag`` (how the caller names the argument) if the run has no such robot."""
        if isinstance(robot_id, bool) or not isinstance(robot_id, (int, np.integer)):
            raise UserError(f"{flag} {robot_id!r}: a robot_id is an integer (robots.parquet's robot_id column)")
        robots = self.table("robots")
        rows = robots.filter(pl.col("robot_id") == int(robot_id))
        if rows.height == 0:
            span = f"0..{robots['robot_id'].max()}" if robots.height else "none"
            raise UserError(f"{flag} {robot_id}: no such robot_id in {self.path / 'robots.parquet'} (its robots: {span})")
        return rows.row(0, named=True)

    def body(self, robot_id: int, flag: str = "robot") -> "BodyPlan":
        """Robot ``robot_id``'s body-plan, decoded from its recorded genome with the run's body encoding."""
        from asyncevo.body.encoding import plan_from_json

        evolution = self.config.evolution
        return plan_from_json(self.robot(robot_id, flag)["genome"], evolution.body_encoding, evolution.cppn_sums)

    def require_tables(self, names: Iterable[str]) -> None:
        """A UserError naming the first of ``names`` whose ``<name>.parquet`` is missing."""
        for name in names:
            if not (self.path / f"{name}.parquet").is_file():
                raise UserError(f"{self.path} has no {name}.parquet; is the run complete? (asyncevo resume {self.path})")

    def load_snapshot(self) -> int:
        """Read every table from the segments recorded so far (a run being written), as one consistent
        snapshot (:mod:`asyncevo.record.snapshot`, no lock taken); returns the robots that had entered
        the parents' pool in it."""
        from asyncevo.record.snapshot import robots_entered, snapshot_frames

        frames = snapshot_frames(self.path)
        self._tables.update(frames)
        return robots_entered(frames)

    def drop_tables(self, *names: str) -> None:
        """Forget tables read so far (to keep memory low over many runs)."""
        for name in names or tuple(self._tables):
            self._tables.pop(name, None)


def is_run_dir(path: str | Path) -> bool:
    """Whether ``path`` is a run directory (it holds a run's manifest), finished or not."""
    return (Path(path) / MANIFEST).is_file()


def enclosing_run(path: str | Path) -> Path | None:
    """The run directory that ``path`` (a directory) is or lies inside (the nearest with a manifest), or None."""
    here = Path(path).resolve()
    for candidate in (here, *here.parents):
        if is_run_dir(candidate):
            return candidate
    return None


def check_file_beside_records(out: Path, flag: str = "--out") -> None:
    """A UserError if the file ``out`` (a report, a page) would go inside a run directory's own folders
    (its ``segments``: the run's records) or into a run directory another process is writing (the one
    writer's alone): such a file goes next to the run. A run's top level takes it when no one writes it."""
    run = enclosing_run(out.parent)
    if run is None:
        return
    if out.parent.resolve() != run:
        raise UserError(f"{flag} {out} is inside the run directory {run} (in {out.parent.name}/, which holds the "
                        f"run's records); write it next to the run, or as {run / out.name}")
    writer = writer_of(run)
    if writer is not None:
        raise UserError(f"{flag} {out}: {run} is being written by process {writer or '?'}, and its directory is that "
                        f"writer's alone; write it next to the run, e.g. {run.parent / (run.name + '-' + out.name)}")
