"""Tests of asyncevo.evaluators.kinematic_model: every array of a body's model is, byte for byte, what
main's code computed before ``build_body`` was reworked (``tests/data/kinematic_models.npz``, see
``tests/kinematic_model_cases.py``), for 300 bodies in three arenas; and the level-rest shortcut of the support plane gives Qhull's plane."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull, QhullError

from asyncevo.evaluators.kinematic_model import _support_plane
from asyncevo.evaluators.kinematic_stance import level_rest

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


def _qhull_plane(points: np.ndarray, com: np.ndarray) -> tuple[float, float, float]:
    """main b83e320's ``_support_plane``: always Qhull."""
    try:
        hull = ConvexHull(points)
    except QhullError:
        return 0.0, 0.0, float(points[:, 2].min())
    eq = hull.equations[hull.equations[:, 2] < -1e-9]
    if not len(eq):
        return 0.0, 0.0, float(points[:, 2].min())
    a, b, c = -eq[:, 0] / eq[:, 2], -eq[:, 1] / eq[:, 2], -eq[:, 3] / eq[:, 2]
    k = int(np.argmax(a * com[0] + b * com[1] + c))
    return float(a[k]), float(b[k]), float(c[k])


def test_level_rests_are_qhulls_planes() -> None:
    """Where the level shortcut answers, Qhull's plane is level at the same height (for random bodies and
    for point sets made to be nearly level); elsewhere it leaves the answer to Qhull."""
    rng = np.random.default_rng(5)
    sets = []
    for _ in range(400):
        n = int(rng.integers(4, 40))
        pts = rng.uniform(-0.1, 0.1, (n, 3))
        low = rng.random(n) < 0.6
        pts[low, 2] = -0.1  # a level bottom
        pts[~low, 2] += rng.choice([0.0, 1e-3, 1e-9, 1e-13], size=(~low).sum()) - 0.1 * (rng.random((~low).sum()) < 0.3)
        sets.append((pts, rng.uniform(-0.05, 0.05, 2)))
    taken = left = 0
    for pts, com in sets:
        level = level_rest(pts, float(com[0]), float(com[1]))
        want = _qhull_plane(pts, com)
        if level == level:
            taken += 1
            assert (abs(want[0]), abs(want[1]), want[2]) == (0.0, 0.0, level)
        else:
            left += 1
        assert _support_plane(pts, com)[2] == want[2]
    assert taken > 30 and left > 30
