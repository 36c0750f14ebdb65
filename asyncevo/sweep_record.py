"""A sweep directory's record of its sweep: ``sweep.toml``, the sweep file it was last run with, whole.

A sweep directory holds its runs, each recording its own config, and the summary and answer of the
sweep that last finished there; ``sweep.toml`` says which sweep that is: its seeds, levels and targets,
its fixed settings (``[set]``), its grid, its variants and its base scenario as a ``[base]`` table
(inline, its input files as absolute paths, so the record does not depend on the scenario file staying
where it was). It is itself a sweep file: ``asyncevo sweep sweep.toml --out .`` in the directory runs the
same sweep again (every run found complete, the same summary). :meth:`~asyncevo.sweep.Sweep.run` writes
it, atomically, once the sweep's inputs are checked and before its first run, so an interrupted sweep
records what it was; the same sweep writes the same bytes.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from asyncevo.config import toml_value
from asyncevo.overrides import overrides_dict

SWEEP_RECORD = "sweep.toml"
_HEAD = ("# The sweep this directory was last run with (written by asyncevo sweep before its runs). It is a\n"
         "# sweep file: run it again from this directory with  asyncevo sweep sweep.toml --out .\n")


def _key(key: str) -> str:
    """A TOML key: bare where TOML allows it, else quoted (a dotted override key stays one key)."""
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else toml_value(key)


def sweep_toml(sweep: Any) -> str:
    """The TOML text of the :class:`~asyncevo.sweep.Sweep` ``sweep`` as a sweep file (dotted keys quoted,
    the base scenario inline as ``[base]``); :meth:`~asyncevo.sweep.Sweep.from_toml` reads it back equal."""
    lines = [f"seeds = {toml_value(list(sweep.seeds))}", f"levels = {toml_value(list(sweep.levels))}"]
    if sweep.targets is not None:
        lines.append(f"targets = {toml_value(list(sweep.targets))}")
    for name, table in (("set", overrides_dict(sweep.sets)), ("grid", sweep.grid)):
        if table:
            lines += ["", f"[{name}]", *(f"{_key(k)} = {toml_value(v)}" for k, v in table.items())]
    for variant, overrides in sweep.variants.items():
        lines += ["", f"[variants.{_key(variant)}]",
                  *(f"{_key(k)} = {toml_value(v)}" for k, v in overrides_dict(overrides).items())]
    lines += ["", *_table(["base"], sweep.base)]
    return _HEAD + "\n".join(lines) + "\n"


def _table(path: list[str], data: dict[str, Any]) -> list[str]:
    """``data`` as the TOML table ``path``, then its sub-tables; None values left out (TOML has no null)."""
    lines = [f"[{'.'.join(map(_key, path))}]"]
    lines += [f"{_key(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict) and v is not None]
    for key, value in data.items():
        if isinstance(value, dict):
            lines += ["", *_table([*path, key], value)]
    return lines


def write_sweep_record(out: Path, sweep: Any) -> None:
    """``out/sweep.toml`` for ``sweep``, atomically (a temporary file renamed over it)."""
    path = out / SWEEP_RECORD
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(sweep_toml(sweep), encoding="utf-8")
    os.replace(tmp, path)
