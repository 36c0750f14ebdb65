"""The sensor-noise streams: the counter stream is a pure function of (seed, step, sensor), normal with
the configured deviation, drawn bit for bit the same by the compiled kernel; the old stream is kept."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from asyncevo.body.geometry import MAX_ORGANS
from asyncevo.protocols import SENSOR_NOISE_SD
from asyncevo.evaluators import kinematic_jit_math as km
from asyncevo.seeding import SeedTree
from asyncevo.task import noise_stream as ns
from asyncevo.task.robot_io import sensor_noise


@pytest.mark.parametrize("seed", [0, 1, 77, 2**32 - 1, 2**40 + 3, 2**64 - 1])
def test_the_kernel_draws_the_counter_streams_bits(seed: int) -> None:
    ref = ns.counter_noise(seed, 300, MAX_ORGANS)
    state = np.uint64(ns.stream_state(seed))
    got = np.array([[km.counter_noise(state, k * MAX_ORGANS + s, ns.QUANTILES, SENSOR_NOISE_SD) for s in range(MAX_ORGANS)]
                    for k in range(300)])
    assert np.array_equal(ref, got)


def test_a_value_depends_on_its_seed_step_and_sensor_only() -> None:
    full = ns.counter_noise(5, 600, 8)
    assert np.array_equal(ns.counter_noise(5, 10, 3), full[:10, :3])  # not on the number of steps or sensors
    assert not np.array_equal(ns.counter_noise(6, 10, 3), full[:10, :3])
    assert len(np.unique(full)) == full.size


def test_the_counter_stream_is_normal_with_the_sensor_deviation() -> None:
    z = np.concatenate([ns.counter_noise(s, 2500, 8).ravel() for s in range(20)]) / SENSOR_NOISE_SD
    assert abs(z.mean()) < 0.01 and abs(z.std() - 1.0) < 0.01
    assert stats.kstest(z, "norm").pvalue > 1e-3
    assert np.abs(z).max() <= ns.QUANTILES[-1] and ns.QUANTILES[-1] > 3.9
    a, b = ns.QUANTILES[:-1], ns.QUANTILES[1:]
    assert np.mean((a * a + a * b + b * b) / 3) == pytest.approx(1.0, abs=1e-12)  # variance 1 exactly


def test_the_streams_by_name() -> None:
    assert np.array_equal(sensor_noise(3, 20, 4, "counter"), ns.counter_noise(3, 20, 4))
    old = SeedTree(3).rng("sensor_noise").normal(0.0, SENSOR_NOISE_SD, size=(20, 4))
    assert np.array_equal(sensor_noise(3, 20, 4, "seed_sequence"), old)
    with pytest.raises(ValueError, match="counter, seed_sequence"):
        sensor_noise(3, 20, 4, "philox")


def test_the_stream_state_in_python_integers_is_the_uint64_finaliser() -> None:
    seeds = [0, 1, 2**31 - 1, 2**63, 2**64 - 1, 123456789]
    ref = ns._mix(np.array([(s + ns.SALT) % 2**64 for s in seeds], dtype=np.uint64))
    assert [ns.stream_state(s) for s in seeds] == [int(v) for v in ref]
