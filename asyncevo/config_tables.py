"""Each plug-in's settings in its own table: ``[cost.body]``, ``[cost.trace]``, ``[task.pybullet]``.

A config section whose key chooses a plug-in (``cost.model``, ``task.evaluator``: the section's
``PLUGINS``, see :class:`asyncevo.settings.Plugins`) reads the chosen plug-in's settings from the
table named after it, ``[<section>.<plug-in>]``, every key defaulted. The rules:

- the table of a plug-in that is **not** chosen is checked like any other (unknown keys and bad values
  are errors: a typo in a table kept for later is caught now) and then **ignored**: it has no effect
  and the run's ``config.toml`` does not carry it. So one file may keep the tables of several models
  and switch between them with ``--set cost.model=...`` or a sweep grid;
- a table named after no plug-in of the section (``[cost.bdy]``) is an error naming the plug-ins;
- a plug-in with no settings has no table (``[cost.measured]`` would be empty: it is not written).

Before a run starts, :func:`check_plugins` calls every chosen plug-in's own check (``Settings.check``,
see :class:`asyncevo.protocols.CheckedSettings`), for rules that span keys or read an input file.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from asyncevo.errors import UserError
from asyncevo.profiles import FLAT_LAYOUT
from asyncevo.protocols import CheckedSettings


def plugin_tables(cls: type) -> dict[str, Any]:
    """Table name -> its :class:`~asyncevo.settings.Plugins` for a section class (empty when it has
    none). A plug-in named like one of the section's own keys, or two plug-in kinds of one section
    sharing a name, raise ``ValueError`` (their tables would be the same)."""
    tables: dict[str, Any] = {}
    own = {f.name for f in dataclasses.fields(cls)}
    for plugin in getattr(cls, "PLUGINS", ()):
        for name in plugin.entries():
            if name in own or name in tables:
                raise ValueError(f"{cls.__name__}: plug-in {name!r} of {plugin.key} has the name of another key or table; rename it")
            tables[name] = plugin
    return tables


def moved_hint(dotted: str) -> str:
    """``"; it is now cost.lognormal.mean_s ..."`` for a key of the flat layout before issue 22, else ``""``."""
    new = FLAT_LAYOUT.get(dotted)
    if new is None:
        return ""
    table = new.rsplit(".", 1)[0]
    return f"; it is now {new} (each plug-in's settings are in its own table, [{table}])"


def build_with_plugins(name: str, cls: type, data: dict[str, Any], build: Callable[[str, type, dict[str, Any]], Any]) -> Any:
    """The section ``cls`` from ``data`` (``build(name, cls, data)`` validates a table of keys), its
    chosen plug-ins' settings read from their tables; every plug-in table is validated (see the module
    docstring for the rules)."""
    tables = plugin_tables(cls)
    for key, value in data.items():
        if isinstance(value, dict) and key not in tables:
            named = ", ".join(f"[{name}.{t}]" for t in tables) or "none"
            raise UserError(f"unknown config table [{name}.{key}]; the tables in [{name}] are its plug-ins' settings: {named}")
    own = {k: v for k, v in data.items() if k not in tables}
    section = build(name, cls, own)
    chosen: dict[str, Any] = {}
    for key, value in data.items():
        if key not in tables:
            continue
        plugin = tables[key]
        if not isinstance(value, dict):
            raise UserError(f"config key {name}.{key} must be a [{name}.{key}] table (the settings of {plugin.key} = {key!r})"
                            + moved_hint(f"{name}.{key}"))
        settings = build(f"{name}.{key}", plugin.settings(key), value)
        if getattr(section, plugin.key) == key:
            chosen[plugin.field] = settings
    for plugin in getattr(cls, "PLUGINS", ()):
        if plugin.field not in chosen:
            chosen[plugin.field] = plugin.settings(getattr(section, plugin.key))()
    return dataclasses.replace(section, **chosen)


def nest_plugins(section: Any, data: dict[str, Any]) -> dict[str, Any]:
    """``data`` (a section as a dict) with each plug-in settings field replaced by the chosen plug-in's
    table, left out when the plug-in has no settings: what ``config.toml`` holds."""
    for plugin in getattr(type(section), "PLUGINS", ()):
        values = data.pop(plugin.field)
        if values:
            data[getattr(section, plugin.key)] = values
    return data


def check_plugins(config: Any) -> None:
    """Every chosen plug-in's own check of its settings and inputs (``Settings.check(task)``), before a
    run starts; a UserError from the first that fails."""
    task = config.task.settings()
    for part in dataclasses.fields(config):
        section = getattr(config, part.name)
        for plugin in getattr(type(section), "PLUGINS", ()):
            settings = getattr(section, plugin.field)
            if isinstance(settings, CheckedSettings):
                settings.check(task)
