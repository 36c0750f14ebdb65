"""The config reference (``docs/config.md``), written from the config classes themselves.

    python -m asyncevo.config_reference > docs/config.md

Every key of every section with its default and what it means, so the reference cannot drift from
the code (``tests/test_config_reference.py`` checks that the file is current).
"""

from __future__ import annotations

import dataclasses

from asyncevo.config import SECTIONS, toml_value
from asyncevo.config_tables import plugin_tables
from asyncevo.settings import keys
from asyncevo.learning import NIPESConfig
from asyncevo.settings import registered_names

INTRO = """# Config reference

A run config is a TOML file with the sections below (`asyncevo run CONFIG.toml`, `--set
section.key=value`). Every key has a default; unknown keys and bad values are rejected with a
one-line error. A run directory's `config.toml` holds the resolved config, every default filled in.
Top level: `seed` (integer, default 0), `name` (string) and `profile` (`"paper"`, the default: every
default below; or `"reference"`: the code as it ran for the paper, the values of
`asyncevo/profiles.py`, filled in where the config sets none). The defaults follow the reference
framework; where an option keeps another behaviour, docs/architecture.md ("Where we follow the
reference, where we do not") says why.

Each plug-in's own settings have their own table, named after it: the cost model's in
`[cost.<model>]` (`[cost.body]`, `[cost.trace]`, ...), the evaluator's in `[task.<evaluator>]`
(`[task.pybullet]`); set them in a file or with `--set cost.body.setup_s=0.03`. Only the chosen
plug-in's table is read: the tables of the others are checked (an unknown key or a bad value is still
an error) and otherwise ignored, and a run's `config.toml` carries only the chosen plug-ins' tables.
So one file may keep several models' tables and switch with `--set cost.model=...` or a sweep grid.
A `config.toml` recorded before these tables existed (every model's keys in `[cost]`) reads as the
same run (`asyncevo/profiles.py`, `FLAT_LAYOUT`); in a new config such a key is an error naming its
new place.

This file is generated: `python -m asyncevo.config_reference > docs/config.md`.
"""

LEARNING = """NIP-ES, the controller learner (`asyncevo.learning.NIPESConfig`; the rules are in
`asyncevo/learning/nipes.py`), plus `use_archive` (default true: a new learner starts from the
controller archive's entry for its body's wheels, leg joints and sensors, when there is one) and
`learner` (default `"nipes"`: a name of the `LEARNERS` registry, `asyncevo/learning/learners.py`;
written to `config.toml` only when another learner is chosen)."""


def _default(value: object) -> str:
    return "none" if value is None else f"`{toml_value(value)}`"


def _doc(f: dataclasses.Field) -> str:
    """A key's doc, and for a key naming a registry entry the registered names."""
    doc = f.metadata.get("doc", "")
    names = registered_names(f.metadata.get("check"))
    return doc if names is None else f"{doc} (registered: {', '.join(f'`{n}`' for n in names)})"


def _table(out: list[str], cls: type, name: str) -> None:
    out.append("| key | default | meaning |\n| --- | --- | --- |")
    for f in keys(cls).values():
        if name == "evolution" and f.name == "sync_ratio":
            out.append("| sync_ratio | unset | instead of n_sync: N = max(1, int(P * ratio)), ratio in [0, 1] (the reference's `#synchronicity`) |")
            continue
        out.append(f"| {f.name} | {_default(f.default)} | {_doc(f)} |")


def markdown() -> str:
    """The whole reference as Markdown."""
    out = [INTRO]
    for name, cls in SECTIONS.items():
        out.append(f"\n## [{name}]\n")
        _table(out, cls, name)
        for table, plugin in plugin_tables(cls).items():
            settings = plugin.settings(table)
            if dataclasses.fields(settings):
                out.append(f"\n### [{name}.{table}]\n\nread when {name}.{plugin.key} = \"{table}\"\n")
                _table(out, settings, f"{name}.{table}")
    out.append("\n## [learning]\n")
    out.append(LEARNING + "\n")
    doc = " ".join(line.strip() for line in (NIPESConfig.__doc__ or "").splitlines()[2:] if line.strip())
    out.append("| key | default |\n| --- | --- |")
    for f in dataclasses.fields(NIPESConfig):
        out.append(f"| {f.name} | {_default(f.default)} |")
    out.append("| use_archive | `true` |")
    out.append("| learner | `\"nipes\"` |")
    out.append("\n" + doc + "\n")
    return "\n".join(out)


if __name__ == "__main__":
    print(markdown(), end="")
