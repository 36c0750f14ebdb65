"""TaskSettings.still_rule: the not-moved rule counted in control steps or in the reference's 0.02 s steps."""

from __future__ import annotations

import pytest

from asyncevo.evaluators.protocol import TaskSettings


def test_control_steps_are_the_settings_themselves() -> None:
    assert TaskSettings().still_rule() == (0.001, 10)
    assert TaskSettings(move_threshold=0.002, still_moves=3).still_rule() == (0.002, 3)


def test_reference_simulation_steps_scale_to_control_steps() -> None:
    # 0.02 s steps, 0.1 s control: 5 steps per control step; > 1 mm per step is > 5 mm per control
    # step at constant velocity; at most 10 moving steps of ~500 is at most 2 moving control steps
    threshold, most = TaskSettings(still_step=0.02).still_rule()
    assert threshold == pytest.approx(0.005) and most == 2
    assert TaskSettings(still_step=0.05, still_moves=3).still_rule()[1] == 1  # floor(3 / 2)
    assert TaskSettings(still_step=0.1).still_rule() == pytest.approx((0.001, 10))
