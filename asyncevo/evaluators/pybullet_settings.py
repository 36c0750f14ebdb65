"""The PyBullet evaluator's own settings, the ``[task.pybullet]`` table: the physics step and solver
iterations (the choice and its measurements: :mod:`asyncevo.evaluators.pybullet.evaluator`).

A module of its own, without PyBullet, so that the config reads and checks these settings in a
process that never runs PyBullet (the registry names it next to the evaluator's class).
"""

from __future__ import annotations

from dataclasses import dataclass

from asyncevo.errors import UserError
from asyncevo.protocols import TaskSettings
from asyncevo.settings import above, between, setting

STEP_TOLERANCE_S = 1e-9  # seconds: how far a control period may be from a whole number of physics steps


@dataclass(frozen=True)
class PhysicsSettings:
    """Physics step (seconds) and solver iterations of every PyBullet evaluation."""

    time_step: float = setting(1.0 / 40.0, above(0.0, 0.1), "seconds per physics step (fixedTimeStep); the control period must be a whole number of steps")
    solver_iterations: int = setting(10, between(1, 1000), "constraint solver iterations per physics step (numSolverIterations)")

    def substeps(self, control_period: float) -> int:
        """Physics steps per control period (seconds); ValueError unless the period is a whole number
        of steps."""
        sub = int(round(control_period / self.time_step))
        if sub < 1 or abs(sub * self.time_step - control_period) > STEP_TOLERANCE_S:
            raise ValueError(f"the control period {control_period} s must be a multiple of the physics step {self.time_step} s")
        return sub

    def check(self, task: TaskSettings) -> None:
        """A UserError unless the task's control period is a whole number of physics steps."""
        try:
            self.substeps(task.control_period)
        except ValueError:
            raise UserError(f"task.pybullet.time_step = {self.time_step!r}: task.control_period = {task.control_period} s "
                            "must be a whole number of physics steps; choose a time_step that divides it") from None
