"""Tests of asyncevo.evaluators.kinematic_model: every array of a body's model is, byte for byte, what
main's code computed before ``build_body`` was reworked (``tests/data/kinematic_models.npz``, see
``tests/kinematic_model_cases.py``), for 300 bodies in three arenas."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kinematic_model_cases import all_arrays, unpack

FIXTURE = Path(__file__).parent / "data" / "kinematic_models.npz"


@pytest.fixture(scope="module")
def pinned() -> dict:
    with np.load(FIXTURE) as data:
        return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def now() -> dict:
    return all_arrays()


def test_the_same_arrays_are_pinned(pinned: dict, now: dict) -> None:
    assert sorted(now) == sorted(pinned)


@pytest.mark.parametrize("name", ["voxels", "layout", "corners", "ray_origin", "ray_dir", "ray_height", "leg_face",
                                  "leg_n", "leg_a", "leg_u", "ground_z", "leg_ground", "gains", "wheel_contact",
                                  "ray_below", "start", "body_f", "rays", "below", "legs", "kernel_gains", "n_w",
                                  "n_l"])
def test_every_case_has_the_pinned_bytes(pinned: dict, now: dict, name: str) -> None:
    assert now[name].dtype == pinned[name].dtype
    np.testing.assert_array_equal(now[name + ":shape"], pinned[name + ":shape"])
    for case, (a, b) in enumerate(zip(unpack(now, name), unpack(pinned, name))):
        assert a.tobytes() == b.tobytes(), f"{name} of case {case} (body {case // 3}, arena {case % 3}) differs"


def test_the_cases_differ(pinned: dict) -> None:
    """The cases cover legged and wheeled bodies, tilted and level rests, sensors below and above obstacles."""
    n_l = unpack(pinned, "n_l")
    assert {int(v) for v in n_l} >= {0, 1, 2, 3, 4}
    heights = unpack(pinned, "ray_height")
    assert len({float(h[0]) for h in heights if h.size}) > 100
    below = [b for b in unpack(pinned, "ray_below") if b.size]
    assert any(b.all() for b in below) and any(not b.any() for b in below) and any(b.any() and not b.all() for b in below)
