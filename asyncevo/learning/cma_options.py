"""pycma's option set for a dimension and population size, each option string evaluated once if it can be.

pycma evaluates its ~80 option strings (``"int(100 + 100 * N**1.5 / popsize)"``, ``"np.inf"``, ``"True"``)
in ``CMAOptions.evalall``, each through ``CMAOptions.__call__``, which copies the module's globals per
option: about 2.5 ms per (dimension, population size). The value of a string depends on the dimension
``N`` and the population size only if its compiled code names them: :class:`OptionValues` evaluates a
string whose code (nested code included) names nothing but the constant, deterministic names of
:data:`FIXED_NAMES` once, with pycma's own ``CMAOptions.__call__``, and reuses that value for every
(dimension, population size); every other option (naming ``N``, ``dim``, ``popsize``, ``time``, the
random module, ...) is evaluated by pycma for each one, as ``evalall`` does. Tested equal to
``CMAOptions(...).complement().evalall({"N": n})`` over many dimensions and population sizes.
"""

from __future__ import annotations

import copy
import types
import warnings
from typing import Any

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # "Could not import matplotlib.pyplot" and similar import-time notes
    import cma
    from cma import options_parameters as _op

FIXED_NAMES = frozenset({"int", "math", "log", "np", "inf", "linalg", "eigh", "BoundTransform", "is_feasible"})
"""Names whose value is the same at every evaluation: builtins, numpy's and math's functions and
constants, pycma's classes and functions (``safe_str`` admits only a few names at all)."""


def _names(code: types.CodeType) -> set[str]:
    """Every name ``code`` and the code objects nested in it look up."""
    out = set(code.co_names) | set(code.co_varnames) | set(code.co_freevars)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            out |= _names(const)
    return out


def is_fixed(text: str) -> bool:
    """True if pycma's evaluation of the option string ``text`` cannot depend on the dimension, the
    population size or anything else that changes: it compiles (as pycma's ``eval`` reads it, after
    ``safe_str``) to code naming only :data:`FIXED_NAMES`."""
    try:
        code = compile(_op.safe_str(text.split("#")[0].strip()).lstrip(" \t"), "<option>", "eval")
    except Exception:  # pycma's eval fails too (and keeps the text): evaluated by pycma every time
        return False
    return _names(code) <= FIXED_NAMES


class OptionValues:
    """pycma's evaluated options for ``inopts`` (without ``popsize``) per (dimension, population size)."""

    def __init__(self, inopts: dict[str, Any]) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._template = cma.CMAOptions(dict(inopts, popsize=1)).complement()
        self._empty = copy.copy(self._template)  # its attributes, no options: copied and filled per evaluation
        self._empty.clear()
        self._fixed: dict[str, bool] = {}
        self._values: dict[str, Any] = {}
        self._codes: dict[tuple[str, Any], types.CodeType | None] = {}

    def _source(self, key: str, value: Any) -> str | None:
        """The string pycma's ``__call__`` evaluates for option ``key`` of ``value`` (None if none)."""
        if isinstance(value, str):
            return value
        default = _op.cma_default_options.get(key)
        return default if value is None and isinstance(default, str) else None

    def _code(self, key: str, value: Any, default: Any) -> types.CodeType | None:
        """The compiled expression pycma's ``__call__`` evaluates for option ``key`` of ``value`` (its
        ``eval(safe_str(...))``, compiled once per string); None where ``__call__`` does anything else
        (returns the value as it is, special keys, a string ``safe_str`` rejects or that does not compile)."""
        if isinstance(value, str):
            text = value.split("#")[0].strip()
            if key == "CMA_const_trace" or "filename" in key or (key == "seed" and text.startswith("time")):
                return None
        elif value is None and default is not None:
            text = default
        else:
            return None
        if (key, text) not in self._codes:
            try:  # eval of a string skips its leading spaces and tabs; compile does not
                self._codes[key, text] = compile(_op.safe_str(text).lstrip(" \t"), "<string>", "eval")
            except Exception:
                self._codes[key, text] = None
        return self._codes[key, text]

    def _evaluated(self, opts: Any, key: str, default: Any, loc: dict[str, Any], env: dict[str, Any]) -> Any:
        """``opts(key, default, loc)``: pycma's evaluation of one option, its compiled expression evaluated
        in pycma's environment ``env`` (``__call__`` copies it per option); pycma's own call where
        :meth:`_code` is None or the evaluation raises (pycma's warning and value then)."""
        value = opts[key]
        if not isinstance(value, str) and not (value is None and default is not None):
            return value  # what __call__ returns for it
        code = self._code(key, value, default)
        if code is not None:
            try:
                return eval(code, env, loc)
            except Exception:
                pass
        return opts(key, default, loc)

    def evaluate(self, n: int, popsize: int) -> dict[str, Any]:
        """What ``CMAOptions(dict(inopts, popsize=popsize)).complement().evalall({"N": n})`` holds (a new
        dict; a value evaluated once is shared between the dicts: copy before changing it)."""
        opts = copy.copy(self._empty)
        opts.update(self._template)  # copy.copy(self._template), its items in one C pass
        opts["popsize"] = popsize
        defaults = _op.cma_default_options
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loc = {"N": n, "popsize": opts("popsize", defaults["popsize"], {"N": n})}
            env = dict(vars(_op))  # __call__'s environment: the options module's globals and its names
            env.update(_op.options_environment)
            for key in list(opts):
                if key.startswith("_"):
                    continue
                if key not in self._fixed:
                    source = self._source(key, self._template[key])
                    self._fixed[key] = key != "popsize" and source is not None and is_fixed(source)
                if not self._fixed[key]:
                    opts[key] = self._evaluated(opts, key, defaults[key], loc, env)
                    continue
                if key not in self._values:
                    self._values[key] = opts(key, defaults[key], loc)
                opts[key] = self._values[key]
        return dict(opts)
