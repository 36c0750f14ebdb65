"""asyncevo: synchrony in joint robot body + controller evolution, on a virtual cluster.

```python
import asyncevo
run = asyncevo.run("scenarios/quickstart.toml", "runs/q", **{"task.evaluator": "kinematic"})
run.pool_stats()                     # the pool's curves as a polars frame (virtual seconds)
study = asyncevo.sweep("scenarios/sweeps/n_by_cores.toml", "runs/nm", jobs=2, replicates=2)
study.summary                        # one row per run
```

:func:`run`, :func:`load`, :func:`sweep` (in :mod:`asyncevo.api`) and the result types :class:`Run`,
:class:`Study` (in :mod:`asyncevo.results`) are imported when first used, so ``import asyncevo`` stays light.
"""

from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = ["Run", "Study", "__version__", "load", "run", "sweep"]

_LAZY = {"run": "asyncevo.api", "load": "asyncevo.api", "sweep": "asyncevo.api",
         "Run": "asyncevo.results", "Study": "asyncevo.results"}

if TYPE_CHECKING:  # pragma: no cover
    from asyncevo.api import load, run, sweep
    from asyncevo.results import Run, Study


class _Package(types.ModuleType):
    """The package module: an API function keeps its name when a submodule of the same name is imported
    (``asyncevo.sweep`` is the function; the module stays importable as ``from asyncevo.sweep import Sweep``)."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _LAZY and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        for each, module in _LAZY.items():  # all at once, in one order: the package reads the same however it was reached
            globals()[each] = getattr(importlib.import_module(module), each)
        return globals()[name]
    raise AttributeError(f"module 'asyncevo' has no attribute {name!r}")
