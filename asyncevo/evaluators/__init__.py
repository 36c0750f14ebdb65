"""Evaluators: PyBullet (real physics), kinematic (fast planar model, compiled), trivial (synthetic,
for engine tests).

``evaluator_for(name)`` gives an object with ``evaluate(request) -> EvalResult`` and
``evaluate_many(requests) -> list[EvalResult]``. The real ones follow :mod:`asyncevo.task.robot_io`
for the controller's inputs and outputs and :mod:`asyncevo.task.scoring` for the result.

``EVALUATORS`` is the registry: name -> ``"module:class"``, imported only when asked for (PyBullet and
numba load in the processes that use them). A new evaluator is one module plus one line here; config
validation and the error messages read their names from it.
"""

from __future__ import annotations

import importlib
from typing import Any

from asyncevo.evaluators.protocol import (
    N_TRAJECTORY_POINTS,
    EvalRequest,
    EvalResult,
    Evaluator,
    TaskSettings,
)

EVALUATORS: dict[str, str] = {
    "pybullet": "asyncevo.evaluators.pybullet.evaluator:PyBulletEvaluator",
    "kinematic": "asyncevo.evaluators.kinematic:KinematicEvaluator",
    "trivial": "asyncevo.engine.trivial:TrivialEvaluator",
}


def evaluator_for(name: str, **options: Any) -> Evaluator:
    """A new evaluator by name (a key of ``EVALUATORS``); ``options`` go to its constructor
    (``physics=PhysicsSettings(...)`` for PyBullet). Unknown names raise ``ValueError``."""
    target = EVALUATORS.get(name)
    if target is None:
        raise ValueError(f"unknown evaluator {name!r}: choose from {', '.join(EVALUATORS)}")
    module, cls = target.split(":")
    return getattr(importlib.import_module(module), cls)(**options)


__all__ = [
    "EVALUATORS",
    "N_TRAJECTORY_POINTS",
    "EvalRequest",
    "EvalResult",
    "Evaluator",
    "TaskSettings",
    "evaluator_for",
]
