"""The learner registry: ``learning.learner`` name -> a learner factory maker.

An entry is a function ``(config) -> make`` of the run's :class:`~asyncevo.config.RunConfig`, where
``make(robot, start, tree) -> Learner`` builds one robot's learner (:class:`asyncevo.protocols.Learner`):
``robot.plan.controller_shape`` gives its controller's (inputs, outputs), ``start`` the controller
archive's start point (flat parameters, or None) and ``tree`` the robot's own seed tree. ``nipes``
(the default) is NIP-ES with the ``[learning]`` settings. A new learner is a module with such a
function registered in one line: ``LEARNERS.add("name", function)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from asyncevo.protocols import Learner
from asyncevo.registry import Registry
from asyncevo.seeding import SeedTree

LearnerFactory = Callable[[Any, "np.ndarray | None", SeedTree], Learner]  # (robot, start, tree) -> its learner


def nipes_factory(config: Any) -> LearnerFactory:
    """Learners of the config's NIP-ES settings (start point from the controller archive if on)."""
    from asyncevo.control import n_params
    from asyncevo.learning.dead_inputs import DeadInputs, full_params, reference_inputs
    from asyncevo.learning.k_rule import SharedK
    from asyncevo.learning.nipes import NIPESLearner

    nipes = config.nipes()
    shared_k = SharedK()  # the run's learners share it (novelty_k_rule = "reference")

    def make(robot: Any, start: np.ndarray | None, tree: SeedTree) -> Learner:
        n_in, n_out = robot.plan.controller_shape
        if nipes.inputs == "tof":
            return NIPESLearner(n_params(n_in, n_out), tree, config=nipes, start=start, shared_k=shared_k)
        n_total = reference_inputs(n_in)  # learning.inputs = "reference": dead IR and camera inputs
        full = None if start is None else full_params(start, n_in, n_total, n_out)
        inner = NIPESLearner(n_params(n_total, n_out), tree, config=nipes, start=full, shared_k=shared_k)
        return DeadInputs(inner, n_in, n_total, n_out)  # type: ignore[return-value]

    return make


LEARNERS = Registry("learner", {"nipes": nipes_factory})


def learner_factory(config: Any) -> LearnerFactory:
    """The per-robot learner factory of the config's ``learning.learner``."""
    return LEARNERS.load(config.learner)(config)
