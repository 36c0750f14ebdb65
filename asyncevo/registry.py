"""Named registries of plug-ins: evaluators, executors, cost models, dispatch orders.

A registry maps a name (what a config or a command-line flag says) to a class, or to a lazy
``"module:Class"`` string imported only when the name is used (PyBullet, numba and Ray load only in
the processes that need them). A lazy entry whose module is heavy may name its settings apart, as a
pair ``("module:Class", "light_module:Settings")``: :meth:`Registry.settings` then reads the settings
(the plug-in's ``[kind.name]`` config table) without importing the class. Config validation and the CLI's choice lists read the names from it.
A name registered twice by two different owners raises at import (:class:`DuplicateName`), so a new
plug-in can never silently replace another. Registries that share a ``namespace`` (the run report's
sections: a part's name is its figure's file name) also refuse a name another of them holds.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, TypeVar

from asyncevo.errors import DuplicateName

T = TypeVar("T")


def owner(entry: Any) -> str:
    """``"module:Name"`` of a registry entry (a lazy entry already is one)."""
    if isinstance(entry, str):
        return entry
    if isinstance(entry, tuple):
        return entry[0]
    return f"{getattr(entry, '__module__', '?')}:{getattr(entry, '__qualname__', type(entry).__qualname__)}"


class Registry(dict[str, Any]):
    """``name -> class`` (or ``"module:Class"``) of one ``kind`` of plug-in, in registration order."""

    HINT = "a plug-in of your own: name its module in ASYNCEVO_PLUGINS"  # what an unknown name's message adds

    def __init__(self, kind: str, entries: dict[str, Any] | None = None, aliases: dict[str, str] | None = None,
                 namespace: dict[str, "Registry"] | None = None) -> None:
        super().__init__()
        self.kind = kind
        self.namespace = namespace  # name -> the registry holding it, shared by sibling registries (or None)
        self.aliases: dict[str, str] = dict(aliases or {})  # old name -> the name it is read as (a renamed entry)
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
        if dict.__contains__(self, name) and owner(self[name]) != owner(entry):
            raise DuplicateName(f"{self.kind} {name!r} is registered twice: by {owner(self[name])} and by {owner(entry)}; rename one")
        if name in self.aliases:
            raise DuplicateName(f"{self.kind} {name!r} is the old name of {self.aliases[name]!r} (old configs read it so); choose another")
        holder = None if self.namespace is None else self.namespace.get(name)
        if holder is not None and holder is not self:
            raise DuplicateName(f"{self.kind}: the name {name!r} is taken already by the {holder.kind} ({owner(holder[name])}), "
                                "and the two share one namespace; rename one")
        if self.namespace is not None:
            self.namespace[name] = self
        self[name] = entry

    def alias(self, old: str, new: str) -> None:
        """Read ``old`` (a renamed entry's former name, in old configs and run directories) as ``new``."""
        if dict.__contains__(self, old):
            raise DuplicateName(f"{self.kind} {old!r} is registered, so it cannot also be the old name of {new!r}")
        self.aliases[old] = new

    def canonical(self, name: str) -> str:
        """``name``, or the name it was renamed to."""
        return self.aliases.get(name, name)

    def __contains__(self, name: object) -> bool:
        """Whether ``name`` is registered; a name not found loads the user's plug-ins
        (:mod:`asyncevo.plugins`) once and looks again, so every process sees them."""
        if dict.__contains__(self, name) or name in self.aliases:
            return True
        from asyncevo.plugins import load_plugins

        load_plugins()
        return dict.__contains__(self, name) or name in self.aliases

    def copy(self, namespace: dict[str, "Registry"] | None = None) -> "Registry":  # type: ignore[override]
        """A registry of the same kind and entries (tests register into a copy), in ``namespace`` (a
        new one shared by the copies of sibling registries; none: names checked within this one only)."""
        return Registry(self.kind, dict(self), self.aliases, namespace)

    def load(self, name: str) -> Any:
        """The class registered as ``name`` (imported now if lazy); ValueError naming the choices."""
        if name not in self:
            raise ValueError(f"unknown {self.kind} {name!r}; choose from {', '.join(self)} ({self.HINT})")
        entry = self[self.canonical(name)]
        return _resolve(entry[0] if isinstance(entry, tuple) else entry)

    def settings(self, name: str) -> type:
        """The settings dataclass of the plug-in ``name`` (its ``Settings``; a class without one has
        :class:`~asyncevo.settings.NoSettings`), read without importing a lazy pair's class."""
        from asyncevo.settings import NoSettings

        entry = self.get(self.canonical(name))
        if isinstance(entry, tuple):
            return _resolve(entry[1])
        return getattr(self.load(name), "Settings", NoSettings)


def _resolve(entry: Any) -> Any:
    """A class, or the class a ``"module:Class"`` string names (imported now)."""
    if isinstance(entry, str):
        module, attr = entry.split(":")
        return getattr(importlib.import_module(module), attr)
    return entry
