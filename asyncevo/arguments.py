"""The checks of the Python API's own arguments (paths, counts, flags, seeds), one rule per kind for
every entry point (:func:`asyncevo.run`, :func:`asyncevo.load`, :func:`asyncevo.sweep`, ``Run`` and
``Study``): a wrong value is a one-line :class:`~asyncevo.errors.UserError` naming the argument and
the fix, never a TypeError from deep inside nor a value quietly taken as something else (``workers=0``
as "one per CPU", ``progress="no"`` as True, ``seed=1.5`` as 1)."""

from __future__ import annotations

import numbers
import os
from pathlib import Path

import numpy as np

from asyncevo.errors import UserError
from asyncevo.seeding import seed_problem


def path_arg(value: object, what: str) -> Path:
    """``value`` (a str or os.PathLike naming a file or directory) as a Path; ``what`` names the argument."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str):
        raise UserError(f"{what}={value!r}: expected a path (a str or pathlib.Path), not {type(value).__name__}")
    if not value.strip():
        raise UserError(f"{what}={value!r}: an empty path; give a file or directory name, e.g. {what}='runs/r1'")
    return Path(value)


def is_whole(value: object) -> bool:
    """True for an int or numpy integer (never a bool, a float or a str)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def count_arg(value: object, what: str, minimum: int = 1) -> int:
    """``value`` as a Python int of at least ``minimum`` (numpy integers taken); ``what`` names the argument."""
    if not is_whole(value) or int(value) < minimum:  # type: ignore[call-overload]
        raise UserError(f"{what}={value!r}: expected a whole number of at least {minimum}, e.g. {what}={max(minimum, 2)}")
    return int(value)  # type: ignore[call-overload]


def flag_arg(value: object, what: str) -> bool:
    """``value`` as a bool: True or False only (``"no"`` is not False)."""
    if not isinstance(value, (bool, np.bool_)):
        raise UserError(f"{what}={value!r}: expected True or False")
    return bool(value)


def seed_arg(value: object, what: str = "seed") -> int:
    """``value`` as a run seed, a Python int from 0 to 2**63 - 1 (numpy integers taken)."""
    if (problem := seed_problem(value)) is not None:
        raise UserError(f"{what} {value!r}: {problem}")
    return int(value)  # type: ignore[call-overload]
