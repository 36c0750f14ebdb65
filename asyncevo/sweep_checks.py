"""The checks of a sweep's inputs and of its directory, before any of its runs starts (:mod:`asyncevo.sweep`):
one rule each for a sweep file and a :class:`~asyncevo.sweep.Sweep` made in Python, each a one-line UserError
naming the place and the value."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from asyncevo.errors import UserError
from asyncevo.record.rundir import is_run_dir
from asyncevo.record.store import is_torn_creation
from asyncevo.report.inputs import SUMMARY
from asyncevo.sweep_record import SWEEP_RECORD, is_record
from asyncevo.seeding import seed_problem
from asyncevo.task.scoring import fitness_values_problem


def check_fitness_lists(where: str, assign: str, levels: Any, targets: Any) -> None:
    """``levels`` (a list, maybe empty) and ``targets`` (None or a non-empty list) must be fitness values,
    else a UserError naming ``where`` and the value (``assign``: how the place writes a key's value)."""
    for name, values in (("levels", levels), ("targets", targets)):
        if values is not None and (problem := fitness_values_problem(values, empty_ok=name == "levels")):
            raise UserError(f"{where}: {name}{assign}{values!r}: {problem}, e.g. {name}{assign}[0.2, 0.3]")


def check_design(where: str, seeds: Any, grid: Any, variants: Any) -> None:
    """The sweep's seeds (a non-empty list of seeds), grid (axes of non-empty lists) and variants (tables of
    overrides), else a UserError naming ``where`` and the value: one rule for a sweep file and a Sweep."""
    if not isinstance(seeds, (list, tuple, range)) or not seeds:
        raise UserError(f"{where}: seeds must be a non-empty list of non-negative integers, not {seeds!r}")
    for s in seeds:
        if (problem := seed_problem(s)) is not None:
            raise UserError(f"{where}: seeds: {s!r}: {problem}")
    for key, values in grid.items():
        if not isinstance(values, (list, tuple, range)) or not values:
            raise UserError(f"{where}: grid.\"{key}\" must be a non-empty list of values, not {values!r}")
    for name, overrides in variants.items():
        if not isinstance(overrides, dict):
            raise UserError(f"{where}: variants.{name} must be a table of overrides")


def check_out_holds(out: Path, points: Sequence[Any]) -> None:
    """A UserError unless every run already in ``out`` is a point of this sweep, recorded with that
    point's config: another sweep file's runs are never skipped as done, resumed or dropped from the summary;
    and unless ``out`` is new, empty or a sweep's (its summary or record, a run or a point's directory in it): a
    directory of other files would get a summary.parquet of ours beside them, or over one of theirs."""
    if not out.is_dir():
        return
    from asyncevo.config import to_toml
    from asyncevo.runner import same_config

    by_name = {p.name: p for p in points}
    children = list(out.iterdir())
    owned = (out / SUMMARY).is_file() or is_record(out / SWEEP_RECORD)  # a sweep's, finished or not
    if not owned and not any(x.name in by_name or is_run_dir(x) for x in children):
        other = sorted(x.name for x in children)
        if other:  # a directory of someone else's files: a sweep writes its summary and runs only where it owns the place
            raise UserError(f"sweep output {out} is not empty and holds no sweep ({', '.join(other[:3])}"
                            f"{', ...' if len(other) > 3 else ''}); choose a new or empty --out, or this sweep's own directory")
    taken = next((out / name for name in by_name if (out / name).exists() and not (out / name).is_dir()), None)
    if taken is not None:
        raise UserError(f"sweep {out}: {taken} is a file where the sweep keeps run {taken.name}; move it away and run the sweep again")
    damaged = next((out / name for name in by_name if (out / name).is_dir() and not is_run_dir(out / name)
                    and any((out / name).iterdir()) and not is_torn_creation(out / name)), None)
    if damaged is not None:  # a run would refuse it as "not empty", naming the wrong fix (another --out)
        raise UserError(f"sweep {out}: {damaged} holds files but no manifest.json (a damaged run directory, or not one of "
                        "asyncevo's); move it away, or restore its manifest, and run the sweep again")
    for run_dir in sorted(d for d in children if d.is_dir() and is_run_dir(d)):
        point = by_name.get(run_dir.name)
        if point is None:
            raise UserError(f"sweep {out}: it holds run {run_dir.name}, which is no point of this sweep file (another design's, or "
                            f"a grid value or seed left out this time); give this sweep another --out, include that point again, "
                            f"or move {run_dir} away")
        text = to_toml(point.config.to_dict())
        recorded = (run_dir / "config.toml").read_text(encoding="utf-8", errors="replace") if (run_dir / "config.toml").is_file() else ""
        if recorded != text and not same_config(run_dir, text):
            raise UserError(f"sweep {out}: run {run_dir.name} was recorded with another config than this sweep file gives it "
                            f"(another design's, or its config.toml is damaged); give this sweep another --out (or move {run_dir} away)")
