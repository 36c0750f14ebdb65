"""The fast arithmetic (kinematic_jit_fast): each approximation within its stated error over its whole
input range, exact where it must be, and the kernel with it close to the numpy arithmetic in aggregate."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from asyncevo.body.geometry import LEG_MAX_ANGLE
from asyncevo.evaluators import kinematic_jit_fast as kf
from asyncevo.evaluators.kinematic_jit import simulate_jit
from asyncevo.evaluators.protocol import TaskSettings
from test_evaluators_kinematic_jit import random_requests


@njit
def _tanh_all(x: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = kf.tanh(x[i])
    return out


@njit
def _sincos_all(x: np.ndarray, leg: bool) -> tuple[np.ndarray, np.ndarray]:
    s, c = np.empty_like(x), np.empty_like(x)
    for i in range(x.size):
        s[i], c[i] = kf.sincos_leg(x[i]) if leg else kf.sincos(x[i])
    return s, c


@njit
def _sin_all(x: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = kf.sin(x[i])
    return out


def _dense(lo: float, hi: float, n: int = 2_000_001) -> np.ndarray:
    rng = np.random.default_rng(11)
    return np.concatenate([np.linspace(lo, hi, n), rng.uniform(lo, hi, n // 2)])


def test_tanh_is_within_its_error_everywhere() -> None:
    tiny = np.geomspace(1e-300, kf.TANH_SATURATES, 200_001)
    x = np.concatenate([_dense(-25.0, 25.0), tiny, -tiny, [1e300, -1e300, np.inf, -np.inf]])
    err = np.abs(_tanh_all(x) - np.tanh(x))
    assert err.max() <= kf.TANH_MAX_ERROR and err.max() > kf.TANH_MAX_ERROR / 100  # the bound is tight, not loose
    assert np.abs(_tanh_all(x)).max() <= 1.0
    special = _tanh_all(np.array([0.0, -0.0, np.nan, 30.0, -30.0]))
    assert special[0] == 0.0 and math.copysign(1, special[1]) == -1 and np.isnan(special[2])
    assert special[3] == 1.0 and special[4] == -1.0
    y = np.linspace(-6, 6, 100_001)
    assert np.array_equal(_tanh_all(-y), -_tanh_all(y))  # odd exactly


def test_leg_sin_and_cos_are_within_their_error_on_every_joint_angle() -> None:
    x = _dense(-math.pi / 2, math.pi / 2)
    s, c = _sincos_all(x, True)
    err = max(np.abs(s - np.sin(x)).max(), np.abs(c - np.cos(x)).max())
    assert err <= kf.SINCOS_LEG_MAX_ERROR and err > kf.SINCOS_LEG_MAX_ERROR / 100
    assert LEG_MAX_ANGLE < math.pi / 2  # the commands never leave the polynomials' range
    s0, c0 = _sincos_all(np.array([0.0]), True)
    assert s0[0] == 0.0 and c0[0] == 1.0


@pytest.mark.parametrize("span", [2 * math.pi, 100.0, kf.SINCOS_MAX_ARG])
def test_reduced_sin_and_cos_are_within_their_error_over_the_whole_range(span: float) -> None:
    x = _dense(-span, span)
    s, c = _sincos_all(x, False)
    assert np.abs(s - np.sin(x)).max() <= kf.SINCOS_MAX_ERROR and np.abs(c - np.cos(x)).max() <= kf.SINCOS_MAX_ERROR
    assert np.abs(_sin_all(x) - np.sin(x)).max() <= kf.SINCOS_MAX_ERROR
    assert np.array_equal(_sin_all(x), s)  # sin alone is sincos's sine


def test_the_fast_kernel_is_close_to_the_numpy_one_in_aggregate() -> None:
    # the same model in two arithmetics ~1e-10 apart: trajectories part only where a contact, a tile or
    # the not-moved rule's threshold amplifies the difference, so most results are equal and the rest near
    reqs = random_requests(30, 2, seed=17)
    run = {a: [simulate_jit([r.body], [r.params], [r.seed], r.task, arithmetic=a)[0] for r in reqs] for a in ("fast", "numpy")}
    fit = {a: np.array([r.fitness for r in v]) for a, v in run.items()}
    assert not all(np.array_equal(a.trajectory, b.trajectory) for a, b in zip(run["fast"], run["numpy"]))
    assert (fit["fast"] == fit["numpy"]).mean() >= 0.7
    assert np.abs(fit["fast"] - fit["numpy"]).mean() <= 2 / 64
    assert np.mean([a.moved == b.moved for a, b in zip(run["fast"], run["numpy"])]) >= 0.9
    assert np.mean([(a.descriptor == b.descriptor).mean() for a, b in zip(run["fast"], run["numpy"])]) >= 0.97
    first = [np.abs(a.trajectory[:10] - b.trajectory[:10]).max() for a, b in zip(run["fast"], run["numpy"])]
    assert np.median(first) < 1e-6  # the first ~3 s: the same motion


def test_a_bad_arithmetic_is_a_clear_error() -> None:
    (req,) = random_requests(1, 1, seed=2)
    with pytest.raises(ValueError, match="arithmetic must be one of fast, numpy"):
        simulate_jit([req.body], [req.params], [req.seed], TaskSettings(), arithmetic="exact")
