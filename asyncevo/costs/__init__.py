"""Cost models: the virtual duration (seconds) an evaluation occupies one virtual core.

Every model answers ``duration(eval_id, body, result, cpu_s)``: the evaluation's id, the body it
evaluated (the request's ``BodyPlan``; None where no body is known), its result and the real CPU
seconds its worker spent; and ``expected(eval_id, body, task)``: the duration expected before the
evaluation runs, which dispatch orders see (the :class:`~asyncevo.protocols.CostModel` protocol).

- ``body`` (the default, :mod:`.body`): set-up + simulated seconds x a linear function of the body's
  organ counts, fitted to PyBullet CPU time (``asyncevo bench cost``);
- ``sim_time``, ``lognormal``, ``fixed``, ``measured`` (:mod:`.simple`): body-blind models; ``measured``
  (real CPU seconds) makes a run non-deterministic;
- ``trace`` (:mod:`.trace`): the durations of a recorded
  ``times.csv``.

Each model owns its settings: a frozen dataclass ``Settings`` whose fields are its keys in its own
table ``[cost.<model>]`` (``[cost.body]``, ``[cost.trace]``, ...), so two models' keys never collide;
it may check them before a run starts (``Settings.check(task)``, :class:`~asyncevo.protocols.PluginSettings`).
``CostConfig`` (the ``[cost]`` section) is ``model`` plus the chosen model's settings
(``model_settings``). A new model is one module with a ``@COST_MODELS.register("name")`` class plus its
import line here.
"""

from __future__ import annotations

from typing import Any

from asyncevo.costs.registry import COST_MODELS
# each import registers its module's models, in this order (the order of their tables in docs/config.md)
from asyncevo.costs.body import BODY_FEATURES, BODY_ORGANS, BodyCost, body_features
from asyncevo.costs.simple import FixedCost, LognormalCost, MeasuredCost, SimTimeCost
from asyncevo.costs.trace import TraceCost, read_trace_durations
from asyncevo.errors import UserError
from asyncevo.protocols import CostModel
from asyncevo.seeding import SeedTree
from asyncevo.settings import Plugins, registered, section, setting


CostConfig = section(
    "CostConfig",
    [("model", "str", setting("body", registered("asyncevo.costs", "COST_MODELS"),
                              "virtual duration of an evaluation (body: set-up + simulated seconds x a linear function of the body, fitted to PyBullet)"))],
    (),
    module=__name__,
    doc="The [cost] section: model; [cost.<model>] the chosen model's settings (model_settings).",
    plugins=[Plugins("model", "asyncevo.costs", "COST_MODELS")],
)


def cost_model(config: Any, tree: SeedTree) -> CostModel:
    """The cost model a ``[cost]`` section names, built from its own settings (``config.model_settings``)."""
    try:
        cls = COST_MODELS.load(config.model)
    except ValueError as exc:
        raise UserError(f"cost.model: {exc}") from None
    return cls.from_settings(config.model_settings, tree)


def is_deterministic(model: str) -> bool:
    """Whether the named cost model's durations depend only on the run (not on real timing)."""
    return bool(COST_MODELS.load(model).deterministic)


__all__ = [
    "BODY_FEATURES",
    "BODY_ORGANS",
    "COST_MODELS",
    "BodyCost",
    "CostConfig",
    "CostModel",
    "FixedCost",
    "LognormalCost",
    "MeasuredCost",
    "SimTimeCost",
    "TraceCost",
    "body_features",
    "cost_model",
    "is_deterministic",
    "read_trace_durations",
]
