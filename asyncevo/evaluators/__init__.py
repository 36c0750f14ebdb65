"""Evaluators: PyBullet (real physics), kinematic (fast planar model, compiled), trivial (synthetic,
for engine tests), and a fault injector that wraps any of them (:mod:`.faults`).

``evaluator_for(name)`` gives an :class:`~asyncevo.protocols.Evaluator`: ``evaluate(request) ->
EvalResult`` and ``evaluate_many(requests)``. The real ones follow :mod:`asyncevo.task.robot_io` for the
controller's inputs and outputs and :mod:`asyncevo.task.scoring` for the result.

``EVALUATORS`` is the registry: name -> ``"module:class"``, imported only when asked for (PyBullet and
numba load in the processes that use them). A new evaluator is one module plus one line here; config
validation and the error messages read their names from it.
"""

from __future__ import annotations

from typing import Any

from asyncevo.evaluators.protocol import N_TRAJECTORY_POINTS, EvalRequest, EvalResult, TaskSettings
from asyncevo.protocols import Evaluator
from asyncevo.registry import Registry

EVALUATORS = Registry("evaluator", {
    "pybullet": "asyncevo.evaluators.pybullet.evaluator:PyBulletEvaluator",
    "kinematic": "asyncevo.evaluators.kinematic:KinematicEvaluator",
    "trivial": "asyncevo.evaluators.trivial:TrivialEvaluator",
})


def evaluator_for(name: str, **options: Any) -> Evaluator:
    """A new evaluator by name (a key of ``EVALUATORS``); ``options`` go to its constructor
    (``physics=PhysicsSettings(...)`` for PyBullet). Unknown names raise ``ValueError``."""
    return EVALUATORS.load(name)(**options)


__all__ = [
    "EVALUATORS",
    "N_TRAJECTORY_POINTS",
    "EvalRequest",
    "EvalResult",
    "Evaluator",
    "TaskSettings",
    "evaluator_for",
]
