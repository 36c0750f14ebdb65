"""A researcher's own plug-ins, loaded without editing the package.

A plug-in module (an evaluator, cost model, dispatch order, executor, learner or report figure) is one
file that registers itself with one line (``@EVALUATORS.register("mine")``, ``DISPATCH_ORDERS.add(...)``,
``RUN_PARTS["evolution"].add("name", ...)``). asyncevo imports it from either place:

- ``ASYNCEVO_PLUGINS``: a comma-separated list of module names (``mylab.orders``: importable, e.g. on
  ``PYTHONPATH``) or of paths to ``.py`` files (``./my_cost.py``: its directory is put on ``sys.path``);
- the ``asyncevo.plugins`` entry-point group of an installed package
  (``[project.entry-points."asyncevo.plugins"] mine = "mylab.orders"`` in its ``pyproject.toml``).

They are imported once per process: at the start of every ``asyncevo`` command and of
``asyncevo.run`` / ``load`` / ``sweep``, and, in any other process (a worker, a sweep point), the first
time a registry is asked for a name it does not hold. The environment variable is inherited by the
worker processes and sweep points a run starts, so they see the same plug-ins. Ray's workers do not
inherit it (on a cluster they were started by ``ray start`` on their own node): the Ray executor and a
Ray sweep send :func:`plugins_for_workers` with each actor or task, which loads them with
:func:`load_worker_plugins` before it reads anything that may name a plug-in. A module that cannot
be found, or that registers a name another plug-in already holds, is a one-line error.
"""

from __future__ import annotations

import importlib
import os
import sys
from importlib import metadata
from pathlib import Path

from asyncevo.errors import DuplicateName, UserError

ENV = "ASYNCEVO_PLUGINS"
ENTRY_POINTS = "asyncevo.plugins"

_loaded: dict[str, str] = {}  # what this process imported: spec -> module name (imports are process-wide)
_loading = False
_done_for: str | None = None  # the $ASYNCEVO_PLUGINS every plug-in of which is imported (None: not yet)


def plugin_specs() -> list[tuple[str, str]]:
    """``(where it was named, module name or file path)`` of every plug-in: ``$ASYNCEVO_PLUGINS`` first,
    then the installed entry points, each once."""
    specs = [(ENV, part.strip()) for part in os.environ.get(ENV, "").split(",") if part.strip()]
    for entry in metadata.entry_points(group=ENTRY_POINTS):
        specs.append((f"entry point {entry.name!r} of {ENTRY_POINTS}", entry.value.split(":")[0].strip()))
    seen: set[str] = set()
    return [(where, spec) for where, spec in specs if not (spec in seen or seen.add(spec))]


def _import(where: str, spec: str) -> str:
    """Import one plug-in (a module name or a ``.py`` path); its module name."""
    if spec.endswith(".py") or os.sep in spec or "/" in spec:
        path = Path(spec).expanduser().resolve()
        if not path.is_file() or path.suffix != ".py":
            raise UserError(f"{where}: {spec!r} is not a Python file; give a module name or the path of a .py file")
        if str(path.parent) not in sys.path:
            sys.path.insert(0, str(path.parent))  # spawned workers inherit sys.path
        name = path.stem
    else:
        name = spec
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name is None or not (name == exc.name or name.startswith(exc.name + ".")):
            raise  # the plug-in itself imports something missing: its own traceback says what
        raise UserError(f"{where}: no module named {name!r}; put its directory on PYTHONPATH or give the path of its .py file") from None
    except DuplicateName as exc:
        raise UserError(f"{where}: plug-in {name!r}: {exc}") from None
    except SyntaxError as exc:
        raise UserError(f"{where}: plug-in {name!r} is not valid Python: {exc.msg} ({exc.filename}, line {exc.lineno})") from None
    return name


def load_plugins() -> list[str]:
    """Import every plug-in not imported yet in this process; the module names of all loaded so far."""
    global _loading, _done_for
    env = os.environ.get(ENV, "")
    if _loading or _done_for == env:
        return list(_loaded.values())
    _loading = True
    try:
        for where, spec in plugin_specs():
            if spec not in _loaded:
                _loaded[spec] = _import(where, spec)
        _done_for = env
    finally:
        _loading = False
    return list(_loaded.values())


def plugins_for_workers() -> str:
    """This process's ``$ASYNCEVO_PLUGINS`` for a worker that does not inherit it, ``.py`` paths made
    absolute (a worker's working directory is not ours; on another node the path must exist there,
    e.g. on a shared file system). Entry points are not included: each node finds its own installed ones."""
    specs = [part.strip() for part in os.environ.get(ENV, "").split(",") if part.strip()]
    return ",".join(str(Path(s).expanduser().resolve()) if s.endswith(".py") or os.sep in s or "/" in s else s for s in specs)


def load_worker_plugins(specs: str) -> list[str]:
    """In a worker: take ``specs`` (from :func:`plugins_for_workers`) as ``$ASYNCEVO_PLUGINS`` (unless
    empty: then the worker's own is kept) and import them; the module names loaded."""
    if specs:
        os.environ[ENV] = specs
    return load_plugins()
