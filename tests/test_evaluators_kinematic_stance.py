"""The stance patterns' compiled parts of build_body: the support test gives Qhull's answers, the
normal equations numpy's bits."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.evaluators.kinematic_stance import (
    ELL, EPS, MARGIN, W_LAT, W_LEG, W_ROLL, inside, stance_systems, supported,
)


def _patterns(n_legs: int) -> np.ndarray:
    return (np.arange(2 ** n_legs)[:, None] >> np.arange(n_legs)[None, :]) & 1 == 1


def _qhull_answers(static: np.ndarray, tips: np.ndarray, stance: np.ndarray, com: np.ndarray) -> list[bool]:
    return [inside([*static, *tips[row]], com) for row in stance]


@pytest.mark.parametrize("seed", range(40))
def test_supported_gives_qhulls_answer_for_every_pattern_of_random_supports(seed):
    rng = np.random.default_rng(seed)
    n_s, n_l = int(rng.integers(0, 4)), int(rng.integers(0, 5))
    static = rng.uniform(-0.1, 0.1, (n_s, 2))
    tips = rng.uniform(-0.12, 0.12, (n_l, 2))
    com = rng.uniform(-0.03, 0.03, 2)
    stance = _patterns(n_l)
    assert supported(static, tips, stance, com).tolist() == _qhull_answers(static, tips, stance, com)


def test_supported_leaves_the_boundary_cases_to_qhull_and_agrees_with_it():
    """A centre on an edge, on a vertex, a hair inside and outside, collinear and repeated points:
    the voxel grid makes these common (symmetric bodies)."""
    square = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])
    cases = [
        (square, np.array([0.05, 0.0])),  # on an edge
        (square, np.array([0.05, 0.05])),  # on a vertex
        (square, np.array([0.05 - MARGIN / 10, 0.0])),  # a hair inside
        (square, np.array([0.05 + MARGIN / 10, 0.0])),  # a hair outside
        (square, np.array([0.05 + 1e-11, 0.0])),  # outside, within Qhull's 1e-12 plus rounding
        (np.array([[-0.05, 0.0], [0.0, 0.0], [0.05, 0.0]]), np.array([0.0, 0.0])),  # collinear: no area
        (np.array([[0.01, 0.01]] * 3), np.array([0.01, 0.01])),  # coincident
        (np.array([[-0.05, 0.0], [0.05, 0.0]]), np.array([0.0, 0.0])),  # two points
    ]
    for points, com in cases:
        static, tips = points[:2], points[2:]
        stance = _patterns(len(tips))
        assert supported(static, tips, stance, com).tolist() == _qhull_answers(static, tips, stance, com), (points, com)
    assert supported(square[:2], square[2:], _patterns(2), np.array([-0.02, 0.0])).tolist() == [False, False, True, True]


def _numpy_systems(wheel_c, wheel_n, contact, tips, drag, chassis_normal):
    """The normal equations as numpy's outer products and sums built them (the formulation before)."""
    def row(p, d):
        return np.array([d[0], d[1], (p[0] * d[1] - p[1] * d[0]) / ELL])

    n_w, n_l = len(wheel_c), len(tips)
    base = EPS * np.eye(3)
    rhs = np.zeros((3, n_w + 2 * n_l))
    for k in range(n_w):
        if contact[k]:
            n = wheel_n[k]
            roll, lat = row(wheel_c[k], np.array([n[1], -n[0]])), row(wheel_c[k], n)
            base = base + W_ROLL * np.outer(roll, roll) + W_LAT * np.outer(lat, lat)
            rhs[:, k] = W_ROLL * roll
    a_out, c_out = [], []
    for p in range(2 ** n_l):
        a, c = base.copy(), rhs.copy()
        for j in range(n_l):
            if p >> j & 1:
                rx, ry = row(tips[j], np.array([1.0, 0.0])), row(tips[j], np.array([0.0, 1.0]))
                a += W_LEG * (np.outer(rx, rx) + np.outer(ry, ry))
                c[:, n_w + 2 * j], c[:, n_w + 2 * j + 1] = W_LEG * rx, W_LEG * ry
        if drag[p]:
            a += chassis_normal
        a_out.append(a)
        c_out.append(c)
    return np.array(a_out), np.array(c_out)


@pytest.mark.parametrize("seed", range(20))
def test_stance_systems_are_numpys_outer_products_bit_for_bit(seed):
    rng = np.random.default_rng(100 + seed)
    n_w, n_l = int(rng.integers(0, 5)), int(rng.integers(0, 5))
    wheel_c = rng.uniform(-0.15, 0.15, (n_w, 2))
    wheel_n = rng.choice([-1.0, 0.0, 1.0], (n_w, 2))
    contact = rng.random(n_w) < 0.7
    tips = rng.uniform(-0.15, 0.15, (n_l, 2))
    drag = rng.random(2 ** n_l) < 0.5
    chassis_normal = rng.normal(size=(3, 3))
    a_mat, cols = stance_systems(wheel_c, wheel_n, contact, tips, drag, chassis_normal)
    a_ref, c_ref = _numpy_systems(wheel_c, wheel_n, contact, tips, drag, chassis_normal)
    assert a_mat.tobytes() == a_ref.tobytes() and cols.tobytes() == c_ref.tobytes()
    assert cols.shape == (2 ** n_l, 3, n_w + 2 * n_l)
