"""Evaluators: PyBullet (real physics), kinematic (fast planar model, compiled), trivial (synthetic,
for engine tests), and a fault injector that wraps any of them (:mod:`.faults`).

``evaluator_for(name)`` gives an :class:`~asyncevo.protocols.Evaluator`: ``evaluate(request) ->
EvalResult`` and ``evaluate_many(requests)``. The real ones follow :mod:`asyncevo.task.robot_io` for the
controller's inputs and outputs and :mod:`asyncevo.task.scoring` for the result.

``EVALUATORS`` is the registry: name -> ``"module:class"``, imported only when asked for (PyBullet and
numba load in the processes that use them). An evaluator with settings of its own declares them as
its class's ``Settings`` (the ``[task.<name>]`` table) and is built as ``cls(settings)``; one whose
module is heavy names them apart, ``("module:Class", "light_module:Settings")``, so that the config
reads them without importing it. A new evaluator is one module plus one line here; config validation
and the error messages read their names from it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from asyncevo.evaluators.protocol import N_TRAJECTORY_POINTS, EvalRequest, EvalResult, TaskSettings
from asyncevo.protocols import Evaluator
from asyncevo.registry import Registry

EVALUATORS = Registry("evaluator", {
    "pybullet": ("asyncevo.evaluators.pybullet.evaluator:PyBulletEvaluator", "asyncevo.evaluators.pybullet_settings:PhysicsSettings"),
    "kinematic": ("asyncevo.evaluators.kinematic:KinematicEvaluator", "asyncevo.evaluators.kinematic_settings:KinematicSettings"),
    "trivial": "asyncevo.evaluators.trivial:TrivialEvaluator",
})


def evaluator_for(name: str, settings: Any = None, **options: Any) -> Evaluator:
    """A new evaluator by name (a key of ``EVALUATORS``), built with its ``settings`` (the
    ``[task.<name>]`` table, ``config.task.evaluator_settings``; None: its defaults) or, for a test,
    with constructor ``options``. Unknown names raise ``ValueError``."""
    cls = EVALUATORS.load(name)
    if settings is None and not options:
        settings = EVALUATORS.settings(name)()
    if settings is None or not dataclasses.fields(settings):
        return cls(**options)
    return cls(settings, **options)


__all__ = [
    "EVALUATORS",
    "N_TRAJECTORY_POINTS",
    "EvalRequest",
    "EvalResult",
    "Evaluator",
    "TaskSettings",
    "evaluator_for",
]
