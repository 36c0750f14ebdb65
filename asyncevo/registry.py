"""Named registries of plug-ins: evaluators, executors, cost models, dispatch orders.

A registry maps a name (what a config or a command-line flag says) to a class, or to a lazy
``"module:Class"`` string imported only when the name is used (PyBullet, numba and Ray load only in
the processes that need them). A lazy entry whose module is heavy may name its settings apart, as a
pair ``("module:Class", "light_module:Settings")``: :meth:`Registry.settings` then reads the settings
(the plug-in's ``[kind.name]`` config table) without importing the class. Config validation and the CLI's choice lists read the names from it.
A name registered twice by two different owners raises at import (:class:`DuplicateName`), so a new
plug-in can never silently replace another.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


class DuplicateName(ValueError):
    """A registry name, or a config key, claimed by two owners."""


def owner(entry: Any) -> str:
    """``"module:Name"`` of a registry entry (a lazy entry already is one)."""
    if isinstance(entry, str):
        return entry
    if isinstance(entry, tuple):
        return entry[0]
    return f"{getattr(entry, '__module__', '?')}:{getattr(entry, '__qualname__', type(entry).__qualname__)}"


class Registry(dict[str, Any]):
    """``name -> class`` (or ``"module:Class"``) of one ``kind`` of plug-in, in registration order."""

    def __init__(self, kind: str, entries: dict[str, Any] | None = None) -> None:
        super().__init__()
        self.kind = kind
        for name, entry in (entries or {}).items():
            self.add(name, entry)

    def register(self, name: str) -> Callable[[T], T]:
        """Class decorator: ``@REGISTRY.register("name")`` makes the class available by that name."""

        def add(cls: T) -> T:
            self.add(name, cls)
            return cls

        return add

    def add(self, name: str, entry: Any) -> None:
        """Register ``entry`` (a class or ``"module:Class"``) as ``name``; DuplicateName when another
        owner holds the name (the same owner again, as on a module reload, is allowed)."""
        if name in self and owner(self[name]) != owner(entry):
            raise DuplicateName(f"{self.kind} {name!r} is registered twice: by {owner(self[name])} and by {owner(entry)}; rename one")
        self[name] = entry

    def copy(self) -> "Registry":  # type: ignore[override]
        """A registry of the same kind and entries (tests register into a copy)."""
        return Registry(self.kind, dict(self))

    def load(self, name: str) -> Any:
        """The class registered as ``name`` (imported now if lazy); ValueError naming the choices."""
        entry = self.get(name)
        if entry is None:
            raise ValueError(f"unknown {self.kind} {name!r}; choose from {', '.join(self)}")
        return _resolve(entry[0] if isinstance(entry, tuple) else entry)

    def settings(self, name: str) -> type:
        """The settings dataclass of the plug-in ``name`` (its ``Settings``; a class without one has
        :class:`~asyncevo.settings.NoSettings`), read without importing a lazy pair's class."""
        from asyncevo.settings import NoSettings

        entry = self.get(name)
        if isinstance(entry, tuple):
            return _resolve(entry[1])
        return getattr(self.load(name), "Settings", NoSettings)


def _resolve(entry: Any) -> Any:
    """A class, or the class a ``"module:Class"`` string names (imported now)."""
    if isinstance(entry, str):
        module, attr = entry.split(":")
        return getattr(importlib.import_module(module), attr)
    return entry
