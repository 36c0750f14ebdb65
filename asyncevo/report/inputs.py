"""What a report is given: run directories and sweep directories, read and checked.

A *run directory* has ``manifest.json`` (status ``complete``), ``config.toml`` and the parquet tables
of the run-directory contract; a *sweep directory* has ``summary.parquet`` and one run directory per
row (its ``run`` column). Several run directories are grouped into *variants* by the config keys in
which they differ (the seed aside). Every problem is a one-line :class:`~asyncevo.errors.UserError`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from asyncevo.errors import UserError
from asyncevo.record.lock import writer_of
from asyncevo.record.rundir import RunDir, is_run_dir

TABLES = ("evaluations", "unfinished", "robots", "pool", "trajectories")  # what a report reads
SUMMARY = "summary.parquet"
SHORT_NAMES = {"evolution.n_sync": "N", "cluster.cores": "M"}
IGNORED_KEYS = {"seed"}
TARGET_PREFIX = "t_mean_to_"  # summary columns of the sweep's targets (asyncevo.sweep.run_summary)
SUMMARY_FIXED = {
    "run", "variant", "seed", "final_fitness", "best_fitness", "robots", "evaluations", "virtual_makespan_s",
    "mean_core_utilisation", "wall_clock_s",
}


class Run(RunDir):
    """One complete run directory as a report sees it: a :class:`~asyncevo.record.rundir.RunDir`
    (tables read when first asked for, checked against the schema, and kept) with a label."""

    def __init__(self, path: str | Path, label: str = "") -> None:
        super().__init__(path)
        self.label = label
        self.in_progress_at: int | None = None  # robots in the pool of a snapshot of a run being written

    @property
    def n_sync(self) -> int:
        return self.config.n_sync

    @property
    def cores(self) -> int:
        return self.config.cluster.cores

    @property
    def seed(self) -> int:
        return self.config.seed


@dataclass
class SweepInput:
    path: Path
    summary: pl.DataFrame
    runs: list[Run]
    grid_keys: list[str]
    targets: list[float] | None = None  # the sweep file's targets (from the summary's t_mean_to_F columns)


def read_parquet(path: Path, missing: str) -> pl.DataFrame:
    if not path.is_file():
        raise UserError(missing)
    try:
        return pl.read_parquet(path)
    except (pl.exceptions.PolarsError, OSError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"{path} is not a readable parquet file ({first})") from None


def is_sweep_dir(path: Path) -> bool:
    return (path / SUMMARY).is_file()


def load_run(path: str | Path, live: bool = False) -> Run:
    """Read and check one run directory (complete, its config hash-checked, every table present).
    ``live``: a run being written is read as a consistent snapshot of its segments instead (no lock
    taken; ``run.in_progress_at`` says how far it had got)."""
    run = Run(path)
    if live and not run.complete and writer_of(run.path) is not None:
        run.in_progress_at = run.load_snapshot()
    else:
        run.require_complete()
        run.require_tables(TABLES)
    run.config  # noqa: B018  (a config that no longer validates is reported now)
    return run


def load_sweep(path: str | Path) -> SweepInput:
    """Read a sweep directory: its summary and every run it lists."""
    path = Path(path)
    summary = read_parquet(path / SUMMARY, f"{path} has no {SUMMARY}")
    if "run" not in summary.columns:
        raise UserError(f"{path / SUMMARY} has no 'run' column; is it a sweep summary?")
    if summary.height == 0:
        raise UserError(f"{path / SUMMARY} lists no runs")
    check_roster(path, summary)
    runs = [load_run(path / str(name)) for name in summary["run"].to_list()]
    grid_keys = [c for c in summary.columns if c not in SUMMARY_FIXED and not c.startswith(("t_to_", TARGET_PREFIX))]
    labels = sweep_labels(summary, grid_keys)
    for run, label in zip(runs, labels):
        run.label = label
    targets = sorted(float(c[len(TARGET_PREFIX):]) for c in summary.columns if c.startswith(TARGET_PREFIX)) or None
    return SweepInput(path=path, summary=summary, runs=runs, grid_keys=grid_keys, targets=targets)


def _run_dirs(path: Path) -> list[Path]:
    return sorted(d for d in path.iterdir() if d.is_dir() and is_run_dir(d))


def check_roster(path: Path, summary: pl.DataFrame) -> None:
    """A UserError unless the sweep directory holds exactly the complete runs its summary lists: a
    listed run missing or no longer complete, or a run directory the summary does not list (a run
    added, interrupted or failed since the summary was written), is named with the fix."""
    finish = f"finish the sweep with: asyncevo sweep SWEEP.toml --out {path}"
    names = [str(n) for n in summary["run"].to_list()]
    for name in names:
        if not (path / name).is_dir():
            raise UserError(f"sweep {path}: run {name} listed in {SUMMARY} is missing or not a directory; {finish}")
        RunDir(path / name).require_complete()  # the UserError naming `asyncevo resume`, or the damage
    listed = set(names)
    unlisted = [d for d in _run_dirs(path) if d.name not in listed]
    if unlisted:
        try:
            status = RunDir(unlisted[0]).status
        except UserError:
            status = "damaged"
        raise UserError(f"sweep {path}: run {unlisted[0].name} (status {status}) is not in {SUMMARY}, which is older than the "
                        f"runs (or {unlisted[0].name} is another sweep's); {finish}")


def unfinished_sweep(path: Path) -> str | None:
    """Why ``path`` is an unfinished sweep directory (run directories, no summary yet), or None."""
    if not path.is_dir() or is_run_dir(path) or is_sweep_dir(path):
        return None
    from asyncevo.sweep_record import SWEEP_RECORD, is_record

    runs, recorded = _run_dirs(path), is_record(path / SWEEP_RECORD)
    if not runs and not recorded:
        return None
    why = f"{path} is an unfinished sweep: {len(runs)} run directories but no {SUMMARY} yet; finish it with: "
    if recorded:  # the sweep recorded itself: the exact command
        return why + f"asyncevo sweep {path / SWEEP_RECORD} --out {path}"
    return why + f"asyncevo sweep SWEEP.toml --out {path} (if they are separate runs, give them themselves: {path / runs[0].name} ...)"


def short_key(key: str) -> str:
    return SHORT_NAMES.get(key, key.split(".")[-1])


def _fmt(value: Any) -> str:
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def sweep_labels(summary: pl.DataFrame, grid_keys: list[str]) -> list[str]:
    labels = []
    for row in summary.iter_rows(named=True):
        parts = [str(row["variant"])] if row.get("variant") else []
        parts += [f"{short_key(k)}={_fmt(row[k])}" for k in grid_keys]
        labels.append(", ".join(parts) if parts else "all runs")
    return labels


def flatten(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested config tables as dotted keys."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        full = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, full + "."))
        else:
            out[full] = value
    return out


def resolved(run: Run) -> dict[str, Any]:
    """The run's config as it ran, flattened (dotted keys): every key filled in, including keys added
    after the run was recorded (their value then, :data:`asyncevo.profiles.RECORDED_BEFORE`, else the
    default), so runs recorded by several versions compare by what they did, not by what their
    config.toml spells out."""
    return flatten(run.config.to_dict())


def differing_keys(runs: list[Run]) -> list[str]:
    """Config keys (dotted) whose value is not the same in every run, the seed aside, in config order.
    A key of a plug-in's own table (``cost.body.setup_s``) that only some runs have, with one value in
    all of them, does not count: those runs chose another plug-in, which its own key already tells."""
    flats = [resolved(r) for r in runs]
    keys = list(dict.fromkeys(k for f in flats for k in f))

    def differs(key: str) -> bool:
        values = {json.dumps(f.get(key), sort_keys=True, default=str) for f in flats if key in f or key.count(".") < 2}
        return len(values) > 1

    return [k for k in keys if k not in IGNORED_KEYS and differs(k)]


def _sort_value(value: Any) -> tuple[int, float, str]:
    if isinstance(value, bool) or value is None:
        return (1, 0.0, str(value))
    if isinstance(value, (int, float)) and not (isinstance(value, float) and math.isnan(value)):
        return (0, float(value), "")
    return (1, 0.0, str(value))


def label_runs(runs: list[Run]) -> list[str]:
    """Give every run a variant label from the config keys that differ between runs (the seed aside):
    the config ``name`` when it alone tells the groups apart, else ``key=value`` pairs. Returns the
    variant labels in a natural order (numbers ascending)."""
    keys = differing_keys(runs)
    flats = [resolved(r) for r in runs]
    others = [k for k in keys if k != "name"]
    by_name = "name" in keys and len({f.get("name") for f in flats}) == len({tuple(json.dumps(f.get(k), default=str) for k in keys) for f in flats})
    if by_name or (keys and not others):
        for run, f in zip(runs, flats):
            run.label = str(f.get("name") or run.name)
        order_keys = {r.label: (0, 0.0, r.label) for r in runs}
        return sorted(dict.fromkeys(r.label for r in runs), key=lambda lab: order_keys[lab])
    shorts = [short_key(k) for k in others]
    names = [s if shorts.count(s) == 1 else k for s, k in zip(shorts, others)]
    sort_of: dict[str, tuple] = {}
    for run, f in zip(runs, flats):
        run.label = ", ".join(f"{n}={_fmt(f.get(k))}" for n, k in zip(names, others)) if others else str(f.get("name") or "all runs")
        sort_of[run.label] = tuple(_sort_value(f.get(k)) for k in others)
    return sorted(dict.fromkeys(r.label for r in runs), key=lambda lab: sort_of[lab])


def classify(paths: list[str | Path]) -> tuple[str, list[Run], SweepInput | None]:
    """``("run", [run], None)``, ``("runs", runs, None)`` or ``("sweep", runs, sweep)`` for the paths
    given to ``asyncevo report``."""
    if not paths:
        raise UserError("give a run directory, several run directories or a sweep directory")
    paths = [Path(p) for p in paths]
    for p in paths:
        if not p.exists():
            raise UserError(f"{p} does not exist")
        if not p.is_dir():
            raise UserError(f"{p} is not a directory (give a run directory or a sweep directory)")
        if (why := unfinished_sweep(p)) is not None:
            raise UserError(why)
        if not is_run_dir(p) and not is_sweep_dir(p):
            raise UserError(f"{p} is neither a run directory (manifest.json) nor a sweep directory (summary.parquet)")
    sweeps = [p for p in paths if is_sweep_dir(p) and not is_run_dir(p)]
    if sweeps:
        if len(paths) > 1:
            raise UserError(f"give one sweep directory on its own ({sweeps[0]} is a sweep, with {len(paths) - 1} other path(s))")
        sweep = load_sweep(sweeps[0])
        return "sweep", sweep.runs, sweep
    runs = [load_run(p, live=True) for p in paths]
    resolved = [r.path.resolve() for r in runs]
    if len(set(resolved)) != len(resolved):
        raise UserError("the same run directory is given twice")
    if len(runs) == 1:
        runs[0].label = runs[0].config.name or runs[0].name
        return "run", runs, None
    label_runs(runs)
    return "runs", runs, None


def variant_order(runs: list[Run], sweep: SweepInput | None = None) -> list[str]:
    """Variant labels in display order (a sweep's own order; else as :func:`label_runs` sorted them)."""
    if sweep is not None:
        return list(dict.fromkeys(r.label for r in runs))
    return label_runs(runs) if len(runs) > 1 else [runs[0].label]
