"""The Python API's argument checks: one rule per kind (path, count, flag, seed) for every entry point."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from asyncevo.arguments import count_arg, flag_arg, is_whole, path_arg, seed_arg
from asyncevo.errors import UserError


def test_a_path_is_a_str_or_pathlike_and_not_empty():
    assert path_arg("runs/a", "out") == Path("runs/a") and path_arg(Path("b"), "out") == Path("b")
    for bad in (None, 3, b"runs", ["a"], "", " "):
        with pytest.raises(UserError, match="^out="):
            path_arg(bad, "out")


def test_a_count_is_a_whole_number_at_least_the_minimum():
    assert count_arg(np.int64(3), "workers") == 3 and type(count_arg(np.int64(3), "workers")) is int
    assert count_arg(0, "n", minimum=0) == 0
    for bad in (0, -1, True, np.bool_(True), 2.5, "2", None):
        with pytest.raises(UserError, match="^workers=.*whole number of at least 1"):
            count_arg(bad, "workers")
    assert not is_whole(True) and is_whole(np.uint8(2))


def test_a_flag_is_a_bool_only():
    assert flag_arg(True, "progress") is True and flag_arg(np.bool_(False), "progress") is False
    for bad in ("yes", "no", 1, 0, None):
        with pytest.raises(UserError, match="expected True or False"):
            flag_arg(bad, "progress")


def test_a_seed_is_a_python_int_in_range():
    assert seed_arg(np.int64(7)) == 7 and type(seed_arg(np.int64(7))) is int
    for bad in (True, -1, 1.5, 2**70, "3"):
        with pytest.raises(UserError, match="^seed .*non-negative integer"):
            seed_arg(bad)
