"""Evaluators: PyBullet (real physics), kinematic (fast planar model), recorded (from a trace)."""

from asyncevo.evaluators.protocol import (
    N_TRAJECTORY_POINTS,
    EvalRequest,
    EvalResult,
    Evaluator,
    TaskSettings,
)

__all__ = ["N_TRAJECTORY_POINTS", "EvalRequest", "EvalResult", "Evaluator", "TaskSettings"]
