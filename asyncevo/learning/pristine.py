"""Kept pycma instances, small and quick to copy: pickled, their large diagonal matrices as diagonals.

A fresh pycma instance of dimension ``n`` holds two ``n x n`` matrices, the covariance matrix (diagonal,
slightly perturbed) and its eigenvectors (the identity): about 90 % of its memory (230 kB at n = 120).
:func:`compact_diagonals` replaces each such matrix, in every attribute dictionary of the instance that
refers to it, by a :class:`DiagonalStandIn` holding only its diagonal, which copies (``copy.deepcopy``,
pickling) as a new ``np.diag(diagonal)`` of the original's memory order: the same bytes, layout and dtype
as a deep copy of the original matrix, one new array per original (shared references stay shared).
A matrix is replaced only if it is exactly diagonal (its bytes are those of ``np.diag`` of its diagonal:
signed zeros and NaN payloads included) and every reference to it was found in an attribute dictionary
(checked with the interpreter's reference count); otherwise it is kept as it is. The search covers
everything reachable from the instance through dicts, attribute dictionaries, lists and tuples, or,
where the caller knows which objects hold the matrices, only their attribute dictionaries (the
reference count rules out a reference left elsewhere either way).

:func:`freeze` keeps an instance as pickle bytes (protocol 4: every array is rebuilt owning its data, as
a deep copy makes it), one object left out by name (the placeholder of a per-copy object, such as the
random source; the pickler's dispatch table saves it as a call that gives the object of the thaw in
progress, so no Python callback runs per saved object); :func:`thaw` makes a copy with that object given: the same instance as
``copy.deepcopy`` with the placeholder mapped to it, about 2.5 times faster (one C pass instead of
Python's recursive copy of a few thousand objects).
"""

from __future__ import annotations

import contextvars
import copyreg
import io
import pickle
import sys
import types
from collections.abc import Sequence
from typing import Any

import numpy as np


class DiagonalStandIn:
    """Stands in for a diagonal float matrix in a kept instance: its ``diagonal`` and memory ``order``."""

    __slots__ = ("diagonal", "order")

    def __init__(self, diagonal: np.ndarray, order: str) -> None:
        self.diagonal = diagonal
        self.order = order

    def __reduce__(self) -> tuple[Any, tuple[np.ndarray, str]]:
        return diagonal_matrix, (self.diagonal, self.order)


def diagonal_matrix(diagonal: np.ndarray, order: str) -> np.ndarray:
    """A new diagonal matrix of memory ``order`` ("C" or "F"): what a deep copy of the original gives."""
    return np.array(np.diag(diagonal), order=order)


_OPAQUE = (type, types.ModuleType, types.FunctionType, types.BuiltinFunctionType, types.MethodType,
           np.generic, str, bytes, int, float, complex)  # not searched: nothing of the instance's


def _is_exact_diagonal(x: Any, min_size: int) -> bool:
    """True if ``x`` is a contiguous square float matrix of at least ``min_size`` values with the bytes of
    ``np.diag`` of its diagonal: every value off the diagonal all zero bits (+0.0), counted on its bits."""
    if not (type(x) is np.ndarray and x.ndim == 2 and x.shape[0] == x.shape[1] and x.size >= min_size
            and x.dtype == np.float64 and (x.flags.c_contiguous or x.flags.f_contiguous)):
        return False
    bits = x.view(np.uint64)
    return bool(np.count_nonzero(bits) == np.count_nonzero(np.diagonal(bits)))


def _entries(root: Any) -> list[tuple[dict, Any, np.ndarray]]:
    """Every ``(dict, key, array)`` entry of the dicts and attribute dictionaries reachable from ``root``
    through dicts, attribute dictionaries, lists and tuples; an array met in a list or tuple is recorded
    with ``dict`` None."""
    found: list[tuple[dict, Any, np.ndarray]] = []
    seen: set[int] = set()
    stack = [root]
    while stack:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, _OPAQUE):
            continue
        seen.add(id(obj))
        mapping = obj if isinstance(obj, dict) else getattr(obj, "__dict__", None)
        if isinstance(mapping, dict):
            items: Any = mapping.items()
        elif isinstance(obj, (list, tuple)):
            mapping, items = None, enumerate(obj)
        else:
            continue
        for key, value in items:
            if type(value) is np.ndarray:
                found.append((mapping, key, value))
            else:
                stack.append(value)
    return found


def _held(holders: Sequence[Any]) -> list[tuple[dict, Any, np.ndarray]]:
    """The ``(attribute dict, name, array)`` entries of ``holders``' attribute dictionaries."""
    return [(vars(h), k, v) for h in holders for k, v in vars(h).items() if type(v) is np.ndarray]


def compact_diagonals(root: Any, min_size: int, holders: Sequence[Any] | None = None) -> tuple[DiagonalStandIn, ...]:
    """Replace, in place, every exactly diagonal float matrix of at least ``min_size`` values reachable
    from ``root`` (see the module docstring) by a :class:`DiagonalStandIn`, and every view of one by its
    own copy (what a deep copy of the view is anyway); returns the stand-ins. ``holders``: look for the
    matrices in these objects' attribute dictionaries only, instead of everything reachable from ``root``
    (a matrix referred to from anywhere else is kept as it is, by the same reference count)."""
    entries = _entries(root) if holders is None else _held(holders)
    matrices = {id(a): a for _, _, a in entries if _is_exact_diagonal(a, min_size)}
    for mapping, _, a in entries:
        if mapping is None:  # in a list or tuple: left as it is
            matrices.pop(id(a), None)
    stand_ins = []
    for key in list(matrices):
        matrix = matrices.pop(key)
        order = "C" if matrix.flags.c_contiguous else "F"
        stand_in = DiagonalStandIn(np.diag(matrix).copy(), order)
        places = [(m, k) for m, k, a in entries if a is matrix]
        views = [(m, k, a) for m, k, a in entries if a.base is matrix]
        for m, k in places:
            m[k] = stand_in
        for m, k, a in views:
            m[k] = a.copy(order="K")
        # references left: ``matrix``, getrefcount's argument, ``entries``' own and the views' bases
        if sys.getrefcount(matrix) > 2 + len(places) + len(views):  # another one, not found above
            for m, k in places:
                m[k] = matrix
            for m, k, a in views:
                m[k] = a
            continue
        stand_ins.append(stand_in)
    return tuple(stand_ins)


_THAWED: contextvars.ContextVar[Any] = contextvars.ContextVar("asyncevo_pristine_thawed")

_FAST_PATH = (type(None), bool, int, float, complex, str, bytes, bytearray, tuple, list, dict, set, frozenset,
              type, types.FunctionType, types.BuiltinFunctionType)
"""Types the pickler saves without consulting its dispatch table: not a placeholder's."""


def placeholder_value() -> Any:
    """The object the :func:`thaw` in progress puts where the placeholder was (called by the unpickler)."""
    return _THAWED.get()


def freeze(instance: Any, placeholder: Any, min_size: int, holders: Sequence[Any] | None = None) -> bytes:
    """``instance`` (changed: :func:`compact_diagonals` of ``min_size`` and ``holders``) as bytes,
    ``placeholder`` left out: saved as a call of :func:`placeholder_value`, through the pickler's dispatch
    table for the placeholder's type (looked up in C: no Python call per saved object)."""
    kind = type(placeholder)
    if kind in _FAST_PATH:
        raise ValueError(f"a placeholder of type {kind.__name__} cannot be left out: use an object of a class")
    compact_diagonals(instance, min_size, holders)
    table = copyreg.dispatch_table.copy()
    default = table.get(kind)

    def reduce(obj: Any) -> Any:
        if obj is placeholder:
            return placeholder_value, ()
        return default(obj) if default is not None else obj.__reduce_ex__(4)

    table[kind] = reduce
    buffer = io.BytesIO()
    pickler = pickle.Pickler(buffer, protocol=4)
    pickler.dispatch_table = table
    pickler.dump(instance)
    return buffer.getvalue()


def thaw(data: bytes, value: Any) -> Any:
    """A new copy of a :func:`freeze`-d instance holding ``value`` where the placeholder was."""
    token = _THAWED.set(value)
    try:
        return pickle.loads(data)
    finally:
        _THAWED.reset(token)
