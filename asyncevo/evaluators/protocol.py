"""What every evaluator takes and returns.

A result depends only on its request (body, controller parameters, seed, task settings), never on the
process it ran in or on what that process evaluated before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from asyncevo.body.geometry import SENSOR_NOISE_SD
from asyncevo.settings import MAX_SIM_S, above, between, choice, setting

N_TRAJECTORY_POINTS = 180


@dataclass(frozen=True)
class TaskSettings:
    """The exploration task: arena name, simulated duration (s), control period (s), and the not-moved
    rule (the reference's ``M_NIPES::finish_eval``): a control step "moved" when it moved the body more
    than ``move_threshold`` metres in x, y or z; an evaluation whose first ``stop_if_still_after``
    seconds hold at most ``still_moves`` moving control steps is stopped there and dropped. These are
    also the ``[task]`` config keys (with ``evaluator``): each is declared here only."""

    arena: str = setting("side_obstacles", None, "arena name or path to an arena TOML")
    duration: float = setting(60.0, above(0.0, MAX_SIM_S), "simulated seconds per evaluation")
    control_period: float = setting(0.1, above(0.0, 60.0), "seconds between controller updates (at most the duration)")
    stop_if_still_after: float = setting(10.0, between(0.0, MAX_SIM_S), "seconds after which a still robot is stopped")
    move_threshold: float = setting(0.001, between(0.0, 1.0), "metres a control step must move the body (in x, y or z) to count as moving")
    leg_rule: str = setting("oscillator", choice("oscillator", "reference"), "leg joints: oscillator = target 80 deg * sin(2 pi f t), f = 1.5 (out + 1) Hz; reference = misc::get_next_joint_position (target + 80 deg * f * 0.1 * cos(f t) per control step, f in [0, 3] rad/s, clamped to +-80 deg)")
    sensor_noise: float = setting(SENSOR_NOISE_SD, between(0.0, 1.0), "standard deviation (metres) of the Gaussian noise added to every proximity reading (the reference's #inputNoiseLevel is 0)")
    still_moves: int = setting(10, between(0, 10**9), "an evaluation with at most this many moving control steps in its first stop_if_still_after seconds is stopped there and dropped (0: one moving step is enough)")
    still_step: float = setting(0.0, between(0.0, 60.0), "seconds: the steps the not-moved rule counts (0 = control steps); the reference counts its 0.02 s simulation steps, modelled at constant velocity over each control step (still_rule)")

    def still_rule(self) -> tuple[float, int]:
        """The not-moved rule as the evaluators apply it per control step: (metres a control step must
        move in x, y or z, most moving control steps of a dropped evaluation).

        ``still_step = 0``: ``(move_threshold, still_moves)``. Else the rule counts steps of
        ``still_step`` seconds (the reference's ``M_NIPES::finish_eval`` runs at every 0.02 s simulation
        step): with the body's velocity taken constant over a control step, a control step holds
        ``r = control_period / still_step`` such steps, each moving more than ``move_threshold`` when
        the control step moves more than ``r * move_threshold``; "at most ``still_moves`` moving steps"
        is then at most ``floor(still_moves / r)`` moving control steps (reference: 5 mm and 2)."""
        if self.still_step == 0.0:
            return self.move_threshold, self.still_moves
        r = self.control_period / self.still_step
        return self.move_threshold * r, int(math.floor(self.still_moves / r + 1e-9))


@dataclass(frozen=True, eq=False)
class EvalRequest:
    """One evaluation: a body (genome, a ``networkx.DiGraph``, or a decoded ``BodyPlan``), controller
    parameters (flat vector: bounded [-1, 1], or a raw CMA-ES genotype with ``learning.weights_from =
    "genotype"``; the controller takes tanh of each), its own integer seed, the task settings."""

    body: Any
    params: np.ndarray
    seed: int
    task: TaskSettings = field(default_factory=TaskSettings)
    eval_id: int = -1  # bookkeeping only: never used to compute the result


@dataclass(frozen=True, eq=False)
class EvalResult:
    """Outcome of one evaluation.

    ``fitness``: distinct tiles visited / 64; ``descriptor``: bool (8, 8) visited-tile matrix indexed
    ``[ix, iy]``; ``trajectory``: float (180, 2) x, y in metres; ``moved``: False when the robot had not
    moved in more than ``still_moves`` control steps of the first ``stop_if_still_after`` seconds
    (evaluation stopped there: "dropped");
    ``sim_time``: simulated seconds actually run; ``steps``: physics (or model) steps taken.
    """

    fitness: float
    descriptor: np.ndarray
    trajectory: np.ndarray
    moved: bool
    sim_time: float
    steps: int

