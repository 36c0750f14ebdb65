"""robot_io's leg rules: the oscillator and the reference's misc::get_next_joint_position."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asyncevo.body.geometry import LEG_MAX_ANGLE
from asyncevo.task.robot_io import leg_commands, reference_leg_target, sensor_noise

A = 4 * math.pi / 9  # 80 degrees: the reference's amplitude (pi/2 * 8/9) and its clamp


def test_the_reference_amplitude_and_clamp_are_80_degrees() -> None:
    assert LEG_MAX_ANGLE == pytest.approx(A, abs=1e-15)


def test_reference_targets_over_a_few_control_steps() -> None:
    # out = 1: f = 3 rad/s; target_k+1 = target_k + A * 3 * 0.1 * cos(3 t_k), t_k = 0.1 k, clamped to A
    # out = -1: f = 0, the target never moves; out = 0: f = 1.5
    out = np.array([1.0, -1.0, 0.0])
    target = np.zeros(3)
    expected = np.zeros(3)
    clamped = []
    for k in range(8):
        t = 0.1 * k
        target = reference_leg_target(target, out, t)
        for j, f in enumerate((3.0, 0.0, 1.5)):
            expected[j] = min(max(expected[j] + A * f * 0.1 * math.cos(f * t), -A), A)
        np.testing.assert_allclose(target, expected, atol=1e-7)  # the cosine is float32
        clamped.append(target[0] == LEG_MAX_ANGLE)
    # 0.3 A (1 + cos .3 + cos .6 + cos .9) passes A at the 4th step; clamped until cos(1.8) < 0
    assert clamped == [False] * 3 + [True] * 3 + [False] * 2
    assert target[1] == 0.0
    assert 0 < target[2] < A


def test_reference_commands_hold_the_target_and_the_servo_reaches_it() -> None:
    phase, command = np.zeros(2), np.zeros(2)
    cmds, target, last = leg_commands(phase, command, np.array([1.0, 0.0]), 4, 0.025, "reference", 0.0)
    np.testing.assert_allclose(target, [0.3 * A, 0.15 * A], atol=1e-7)
    assert cmds.shape == (4, 2) and np.all(np.diff(cmds, axis=0) >= 0)
    np.testing.assert_array_equal(last, target)  # 0.42 rad in 0.1 s: within the 7 rad/s servo
    assert np.all(np.abs(np.diff(np.vstack([command, cmds]), axis=0)) <= 7.0 * 0.025 + 1e-12)


def test_oscillator_phase_advances_2_pi_f_t() -> None:
    cmds, phase, _ = leg_commands(np.zeros(1), np.zeros(1), np.array([0.0]), 10, 0.01)
    assert phase[0] == pytest.approx(2 * math.pi * 1.5 * 0.1)


@pytest.mark.parametrize("stream", ["counter", "seed_sequence"])
def test_zero_noise_level_gives_zero_noise(stream: str) -> None:
    assert not sensor_noise(3, 5, 2, stream, 0.0).any()
    assert sensor_noise(3, 5, 2, stream).std() > 0
    np.testing.assert_allclose(sensor_noise(3, 5, 2, stream, 0.01), 2.0 * sensor_noise(3, 5, 2, stream))  # sd scales it
