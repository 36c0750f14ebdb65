"""How a settings dataclass declares its keys: a default, a check and a one-line doc per field.

Every config section (``[evolution]``, ``[task]``, ``[cost]``, ...) is a frozen dataclass whose fields
are made with :func:`setting`. The config loader reads the check (a function returning None or what
is wrong) and the doc (which ``docs/config.md`` shows). A section key that chooses a plug-in from a
registry (``cost.model``, ``task.evaluator``: a :class:`Plugins`) gives the chosen plug-in's own
settings their own table, ``[cost.body]``, ``[task.pybullet]``: the plug-in's ``Settings`` dataclass,
declared with :func:`setting` too. A leaf module: it imports nothing of asyncevo at import time, so
every package can declare its own settings here without import circles.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, fields, make_dataclass
from typing import Any

Check = Callable[[Any], "str | None"]


def setting(default: Any, check: Check | None = None, doc: str = "") -> Any:
    """A dataclass field with ``default``, a value ``check`` and a one-line ``doc`` (units included)."""
    return field(default=default, metadata={"check": check, "doc": doc})


def choice(*options: str) -> Check:
    def check(v: Any) -> str | None:
        return None if v in options else f"must be one of {', '.join(options)}"

    return check


def registered(module: str, registry: str) -> Check:
    """A check that the value names an entry of ``module.registry`` (imported when first checked, so
    that the registry's module may import the one declaring the setting)."""

    def names() -> list[str]:
        return list(getattr(importlib.import_module(module), registry))

    def canonical(v: Any) -> Any:
        """The name ``v`` is read as (a renamed entry's old name gives the new one)."""
        found = getattr(importlib.import_module(module), registry)
        return found.canonical(v) if isinstance(v, str) and hasattr(found, "canonical") else v

    def check(v: Any) -> str | None:
        found = getattr(importlib.import_module(module), registry)
        hint = getattr(found, "HINT", "")  # a Registry says how a plug-in of one's own is named
        return None if v in found else f"must be one of {', '.join(names())}" + (f" ({hint})" if hint else "")

    check.names = names  # type: ignore[attr-defined]  # docs/config.md lists the registered names
    check.canonical = canonical  # type: ignore[attr-defined]  # the config loader reads old names as new ones
    return check


def registered_names(check: Check | None) -> list[str] | None:
    """The names a :func:`registered` check accepts (None for any other check)."""
    names = getattr(check, "names", None)
    return None if names is None else names()


def at_least(lo: float) -> Check:
    def check(v: Any) -> str | None:
        return None if v >= lo else f"must be >= {lo}"

    return check


def between(lo: float, hi: float) -> Check:
    def check(v: Any) -> str | None:
        return None if lo <= v <= hi else f"must be between {lo:g} and {hi:g}"

    return check


def positive(v: Any) -> str | None:
    return None if v > 0 else "must be > 0"


def above(lo: float, hi: float) -> Check:
    """``lo < v <= hi``."""

    def check(v: Any) -> str | None:
        return None if lo < v <= hi else f"must be > {lo:g} and <= {hi:g}"

    return check


# upper bounds of time settings (seconds): far past any study, and finite, so that no virtual clock
# can overflow into inf
MAX_SIM_S = 86_400.0  # simulated seconds of one evaluation (a day)
MAX_EVAL_S = 86_400.0  # virtual seconds one evaluation may occupy a core
MAX_VIRTUAL_S = 1e10  # virtual seconds of a whole run (over 300 years)


@dataclass(frozen=True)
class NoSettings:
    """The settings of a plug-in without keys of its own (it has no config table)."""


@dataclass(frozen=True)
class Plugins:
    """A section key that names a plug-in of a registry: ``Plugins("model", "asyncevo.costs",
    "COST_MODELS")`` in ``[cost]``. The chosen plug-in's settings (its ``Settings``, an instance held by
    the section's field :attr:`field`) are the table ``[<section>.<plug-in name>]``; every plug-in has
    its own table, so two plug-ins' keys never collide."""

    key: str
    module: str
    registry: str

    @property
    def field(self) -> str:
        """The section's field holding the chosen plug-in's settings (not a config key)."""
        return f"{self.key}_settings"

    def entries(self) -> Any:
        """The registry (imported when first asked for)."""
        return getattr(importlib.import_module(self.module), self.registry)

    def settings(self, name: str) -> type:
        """The settings dataclass of plug-in ``name``."""
        return self.entries().settings(name)


def section(name: str, leading: list[tuple[str, str, Any]], owners: Iterable[type], namespace: dict[str, Any] | None = None,
            module: str = __name__, doc: str = "", plugins: Iterable[Plugins] = ()) -> type:
    """A frozen config-section dataclass: the ``leading`` fields ``(name, type, setting(...))``, then every
    field of each settings dataclass in ``owners`` in order, so each key is declared once, by the part
    of the code it belongs to. A key declared twice (by two owners, or by an owner and the leading
    fields) raises ``ValueError`` naming both owners: keys never collide silently. Each of ``plugins``
    (its key among the leading fields) adds the field holding the chosen plug-in's settings, by default
    those of the plug-in the key names; the class lists them as ``PLUGINS``."""
    plugins = tuple(plugins)
    spec: list[tuple[str, Any, Any]] = list(leading)
    seen = {key: f"{module}.{name}" for key, _, _ in spec}
    for owner in owners:
        for f in fields(owner):
            here = f"{owner.__module__}.{owner.__qualname__}"
            if f.name in seen:
                raise ValueError(f"config section {name}: key {f.name!r} is declared by both {seen[f.name]} and {here}; "
                                 "rename one (prefix it with its owner's name)")
            seen[f.name] = here
            spec.append((f.name, f.type, setting(f.default, f.metadata.get("check"), f.metadata.get("doc", ""))))
    names = {key for key, _, _ in spec}
    for plugin in plugins:
        if plugin.key not in names or plugin.field in names:
            raise ValueError(f"config section {name}: plug-in key {plugin.key!r} must be a leading field, and {plugin.field!r} none")
        spec.append((plugin.field, Any, field(default=None, metadata={"plugin": plugin})))
    extra = {"PLUGINS": plugins, "__post_init__": _chosen_settings} if plugins else {}
    cls = make_dataclass(name, spec, frozen=True, namespace={**(namespace or {}), **extra})
    cls.__module__, cls.__doc__ = module, doc or cls.__doc__
    return cls


def _chosen_settings(self: Any) -> None:
    """A section's ``__post_init__``: a plug-in settings field left unset holds the defaults of the
    plug-in its key names; settings of another plug-in raise ``TypeError``."""
    for plugin in type(self).PLUGINS:
        expected = plugin.settings(getattr(self, plugin.key))
        given = getattr(self, plugin.field)
        if given is None:
            object.__setattr__(self, plugin.field, expected())
        elif type(given) is not expected:
            raise TypeError(f"{type(self).__name__}: {plugin.field} must be {expected.__name__} for {plugin.key} = "
                            f"{getattr(self, plugin.key)!r}, not {type(given).__name__}")


def keys(cls: type) -> dict[str, Any]:
    """The config keys of a settings dataclass or section, by name (a section's plug-in settings fields
    are tables, not keys)."""
    return {f.name: f for f in fields(cls) if "plugin" not in f.metadata}
