"""How a settings dataclass declares its keys: a default, a check and a one-line doc per field.

Every config section (``[evolution]``, ``[task]``, ``[cost]``, ...) is a frozen dataclass whose fields
are made with :func:`setting`. The config loader reads the check (a function returning None or what
is wrong) and the doc (which ``docs/config.md`` shows). A leaf module: it imports nothing of asyncevo,
so every package can declare its own settings here without import circles.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import field, fields, make_dataclass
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


def section(name: str, leading: list[tuple[str, str, Any]], owners: Iterable[type], namespace: dict[str, Any] | None = None,
            module: str = __name__, doc: str = "") -> type:
    """A frozen config-section dataclass: the ``leading`` fields ``(name, type, setting(...))``, then every
    field of each settings dataclass in ``owners`` in order, so each key is declared once, by the part
    of the code it belongs to. A key declared twice (by two owners, or by an owner and the leading
    fields) raises ``ValueError`` naming both owners: keys never collide silently."""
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
    cls = make_dataclass(name, spec, frozen=True, namespace=namespace)
    cls.__module__, cls.__doc__ = module, doc or cls.__doc__
    return cls
