"""A package's public names imported on first use (PEP 562), for packages whose modules pull in slow
imports (pycma imports scipy.stats: ~1-2 CPU-seconds; the body decoder scipy.ndimage and networkx) that
a command which never needs them (``asyncevo --version``, a config error, ``report``) should not pay.

At the end of the package's ``__init__``::

    lazy_package(__name__, {"NIPESLearner": "nipes", ...})  # public name -> the module defining it

with the same names imported under ``if TYPE_CHECKING:`` for type checkers and readers. A public name
may be its module's name too (``asyncevo.body.decode``, the function, in ``asyncevo/body/decode.py``):
importing that submodule then binds the name to the function, as an eager ``from .decode import
decode`` in ``__init__`` did, not to the module.
"""

from __future__ import annotations

import importlib
import sys
from types import ModuleType
from typing import Any

_HOMES = "_lazy_homes"  # the package's attribute holding its {public name: module}


class _LazyPackage(ModuleType):
    """A package whose public names are imported from their modules when first read."""

    def __getattr__(self, name: str) -> Any:
        home = vars(self).get(_HOMES, {}).get(name)
        if home is None:
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{self.__name__}.{home}"), name)
        super().__setattr__(name, value)
        return value

    def __setattr__(self, name: str, value: Any) -> None:
        # the import system binds a loaded submodule to its package's attribute: for a public name
        # spelled like its module, bind the public object instead
        if (isinstance(value, ModuleType) and value.__name__ == f"{self.__name__}.{name}"
                and vars(self).get(_HOMES, {}).get(name) == name):
            value = getattr(value, name)
        super().__setattr__(name, value)

    def __dir__(self) -> list[str]:
        return sorted(set(vars(self)) | set(vars(self).get(_HOMES, {})))


def lazy_package(package: str, homes: dict[str, str]) -> None:
    """Make ``package`` (a package's ``__name__``) import name ``n`` of ``homes`` from
    ``package.<homes[n]>`` when first read; sets its ``__all__`` to the names, sorted."""
    module = sys.modules[package]
    vars(module)[_HOMES] = dict(homes)
    vars(module)["__all__"] = sorted(homes)
    module.__class__ = _LazyPackage
