"""Evaluators: PyBullet (real physics), kinematic (fast planar model), recorded (from a trace).

``evaluator_for("pybullet")`` / ``evaluator_for("kinematic")`` give an object with
``evaluate(request) -> EvalResult`` and ``evaluate_many(requests) -> list[EvalResult]`` (the kinematic
one batches requests that share a body). Both follow :mod:`asyncevo.task.robot_io` for the
controller's inputs and outputs and :mod:`asyncevo.task.scoring` for the result.
"""

from __future__ import annotations

from typing import Any

from asyncevo.evaluators.protocol import (
    N_TRAJECTORY_POINTS,
    EvalRequest,
    EvalResult,
    Evaluator,
    TaskSettings,
)

EVALUATORS = ("pybullet", "kinematic")


def evaluator_for(name: str, **options: Any) -> Evaluator:
    """A new evaluator by name (``pybullet`` or ``kinematic``); ``options`` go to its constructor
    (``physics=PhysicsSettings(...)`` for PyBullet). Unknown names raise ``ValueError``."""
    if name == "pybullet":
        from asyncevo.evaluators.pybullet.evaluator import PyBulletEvaluator

        return PyBulletEvaluator(**options)
    if name == "kinematic":
        from asyncevo.evaluators.kinematic import KinematicEvaluator

        return KinematicEvaluator(**options)
    raise ValueError(f"unknown evaluator {name!r}: choose from {', '.join(EVALUATORS)}")


__all__ = [
    "EVALUATORS",
    "N_TRAJECTORY_POINTS",
    "EvalRequest",
    "EvalResult",
    "Evaluator",
    "TaskSettings",
    "evaluator_for",
]
