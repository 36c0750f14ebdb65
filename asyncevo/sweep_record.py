"""A sweep directory's record of its sweep: ``sweep.toml``, the sweep file it was last run with, whole.

A sweep directory holds its runs, each recording its own config, and the summary and answer of the
sweep that last finished there; ``sweep.toml`` says which sweep that is: its seeds, levels and targets,
its fixed settings (``[set]``), its grid, its variants and its base scenario as a ``[base]`` table
(inline, its input files as absolute paths, so the record does not depend on the scenario file staying
where it was). It is itself a sweep file: ``asyncevo sweep DIR/sweep.toml --out DIR`` runs the same sweep
again (every run found complete, the same summary). Values of ``[set]``, ``[grid]`` and ``[variants]``
are recorded as given, as the runs' own configs hold them: an input file given there by a relative
path is relative to the directory the sweep ran from, so run the record from there.

:meth:`~asyncevo.sweep.Sweep.run` writes it, atomically, once the sweep can start and before its first
run, so an interrupted sweep records what it was; the same sweep writes the same bytes. Its first line
marks it as a record (:func:`is_record`): a ``sweep.toml`` without it is someone's own sweep file, which
a sweep never replaces.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from asyncevo.config import toml_key, toml_pairs, toml_tables, toml_value
from asyncevo.errors import UserError

if TYPE_CHECKING:
    from asyncevo.sweep import Sweep

SWEEP_RECORD = "sweep.toml"
RECORD_MARK = "# The sweep this directory was last run with (written by asyncevo sweep before its runs)."
_HEAD = (RECORD_MARK + "\n# It is a sweep file: asyncevo sweep DIR/sweep.toml --out DIR runs it again (an input file given by a\n"
         "# relative path in [set], [grid] or [variants] is relative to where the sweep ran, as in its runs' configs).\n")


def is_record(path: Path) -> bool:
    """Whether ``path`` is a sweep record asyncevo wrote (a file whose first line is :data:`RECORD_MARK`)."""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.readline().rstrip("\n") == RECORD_MARK
    except OSError:  # missing, a folder, unreadable
        return False


def _value(value: Any, where: str) -> str:
    """One TOML value (:func:`~asyncevo.config.toml_value`); a UserError naming ``where`` for one TOML cannot
    hold (None among the sweep's own values: a run would get the string "None", the record nothing)."""
    if value is not None:
        try:
            return toml_value(value)
        except TypeError:
            pass
    raise UserError(f"sweep: {where} = {value!r} cannot be written to the sweep's record (sweep.toml); give "
                    "numbers, strings, booleans, lists or tables")


def _pairs(table: dict[str, Any], where: str) -> list[str]:
    return [f"{toml_key(str(k))} = {_value(v, f'{where}.{k}')}" for k, v in table.items()]


def sweep_toml(sweep: "Sweep") -> str:
    """The TOML text of ``sweep`` as a sweep file (dotted keys quoted, the base scenario inline as
    ``[base]``: its None values left out, as in a run's config.toml); :meth:`~asyncevo.sweep.Sweep.from_toml`
    reads it back equal."""
    lines = [f"seeds = {_value(sweep.seeds, 'seeds')}", f"levels = {_value(sweep.levels, 'levels')}"]
    if sweep.targets is not None:
        lines.append(f"targets = {_value(sweep.targets, 'targets')}")
    for name, table in (("set", sweep.sets), ("grid", sweep.grid)):
        if table:
            lines += ["", f"[{name}]", *_pairs(table, name)]
    for variant, overrides in sweep.variants.items():
        lines += ["", f"[variants.{toml_key(variant)}]", *_pairs(overrides, f"variants.{variant}")]
    try:
        base = toml_pairs(sweep.base) + toml_tables(sweep.base, "base.")
    except TypeError as exc:
        raise UserError(f"sweep: its base scenario cannot be written to the sweep's record (sweep.toml): {exc}") from None
    lines += ["", "[base]", *base]
    return _HEAD + "\n".join(lines) + "\n"


def check_record_place(out: Path) -> None:
    """A UserError if ``out`` holds a ``sweep.toml`` that is not a record (someone's own sweep file: the
    record would replace it), before anything is written."""
    path = out / SWEEP_RECORD
    if path.is_file() and not is_record(path):
        raise UserError(f"sweep {out}: its {SWEEP_RECORD} is not a sweep record (a sweep file of yours?), and the sweep "
                        f"records itself there; give the sweep another --out, or move {path} away")


def write_sweep_record(out: Path, text: str) -> None:
    """``out/sweep.toml``: the record ``text`` (:func:`sweep_toml`), atomically (a temporary file renamed over it)."""
    path = out / SWEEP_RECORD
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
