"""Tests of asyncevo.evaluators.kinematic_body_arrays: the kernel's per-body arrays are, byte for byte,
those ``kinematic_jit._body_arrays`` gave at b83e320, before it was replaced (``tests/data/kinematic_models.npz``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from asyncevo.evaluators.kinematic_body_arrays import kernel_arrays
from asyncevo.evaluators.kinematic_model import build_body
from kinematic_model_cases import KERNEL, arenas, bodies, unpack

FIXTURE = Path(__file__).parent / "data" / "kinematic_models.npz"


@pytest.fixture(scope="module")
def cases() -> list:
    """``kernel_arrays`` of every case, body-major then arena."""
    out = []
    for plan in bodies():
        for arena in arenas():
            body = build_body(plan, arena)
            out.append(kernel_arrays(body, len(arena.obstacles)))
    return out


def test_kernel_arrays_are_mains(cases: list) -> None:
    with np.load(FIXTURE) as data:
        pinned = {name: unpack(data, name) for name in KERNEL}
    for i, got in enumerate(cases):
        for name, value in zip(KERNEL, got):
            want = pinned[name][i]
            assert np.asarray(value).dtype == want.dtype and np.asarray(value).tobytes() == want.tobytes(), (name, i)
