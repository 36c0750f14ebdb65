"""The run's learner factory: a NIP-ES learner per robot, sized for its body.

A learner factory is ``make(robot, start, tree) -> Learner`` (``start``: the controller archive's
entry for the body, or None; ``tree``: the robot's ``learner`` seed node); the runner builds this one
from the config's ``[learning]`` settings and hands it to the engine (tests and benchmarks hand it
others, e.g. :func:`asyncevo.learning.trivial.trivial_factory`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from asyncevo.control import n_params
from asyncevo.learning.config import NIPESConfig
from asyncevo.learning.dead_inputs import DeadInputs, full_params, reference_inputs
from asyncevo.learning.k_rule import SharedK
from asyncevo.learning.nipes import NIPESLearner
from asyncevo.protocols import Learner
from asyncevo.seeding import SeedTree

LearnerFactory = Callable[[Any, "np.ndarray | None", SeedTree], Learner]  # (robot, start point, seed node)


def nipes_factory(nipes: NIPESConfig) -> LearnerFactory:
    """Learners of the NIP-ES settings ``nipes`` for each robot's body (``learning.inputs =
    "reference"``: the reference's dead IR and camera inputs as extra search dimensions)."""
    shared_k = SharedK()  # the run's learners share it (novelty_k_rule = "reference")

    def make(robot: Any, start: np.ndarray | None, tree: SeedTree) -> Learner:
        n_in, n_out = robot.plan.controller_shape
        if nipes.inputs == "tof":
            return NIPESLearner(n_params(n_in, n_out), tree, config=nipes, start=start, shared_k=shared_k)
        n_total = reference_inputs(n_in)
        full = None if start is None else full_params(start, n_in, n_total, n_out)
        inner = NIPESLearner(n_params(n_total, n_out), tree, config=nipes, start=full, shared_k=shared_k)
        return DeadInputs(inner, n_in, n_total, n_out)  # type: ignore[return-value]

    return make
