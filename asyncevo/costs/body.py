"""The body-dependent cost model (the default): legs, wheels, casters and sensors set the price.

``duration = setup_s + sim_time * max(s_per_sim_s + per_organ . organ counts, 0)`` seconds, the
organs being the body's legs, wheels, casters and proximity sensors. The coefficients are a
least-squares fit of PyBullet CPU time (``asyncevo bench cost``): a 60 s PyBullet evaluation costs
0.06-0.32 CPU s on the reference machine depending on the body (legs are the most expensive part), and
that spread is what lets fast bodies out-breed slow ones in an asynchronous run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from asyncevo.body.geometry import ORGAN_KINDS
from asyncevo.body.plan import BodyPlan
from asyncevo.costs.registry import COST_MODELS
from asyncevo.protocols import EvalResult, TaskSettings
from asyncevo.seeding import SeedTree
from asyncevo.settings import MAX_EVAL_S, between, setting

BODY_ORGANS = ("leg", "wheel", "caster", "sensor")  # the organs whose counts the body model uses
BODY_FEATURES = tuple(f"n_{organ}s" for organ in BODY_ORGANS)  # their BodyPlan counts
RATES_KEPT = 4096  # plans whose rate a body cost model keeps
_FEATURE_INDEX = np.array([ORGAN_KINDS.index(organ) for organ in BODY_ORGANS])  # into BodyPlan.organ_counts


@dataclass(frozen=True)
class BodyCostSettings:
    # defaults: `asyncevo bench cost` on the reference 2-core machine, quiet, at commit f9e964d
    # (r2_holdout 0.91, median_rel_error_holdout 0.039; see asyncevo/benchmarks/cost.py)
    """The ``[cost.body]`` table."""

    setup_s: float = setting(0.027, between(0.0, MAX_EVAL_S), "seconds of set-up per evaluation (connect, build, settle)")
    s_per_sim_s: float = setting(0.00029, between(0.0, 100.0), "virtual seconds per simulated second, before the organs below")
    s_per_sim_s_per_leg: float = setting(0.00047, between(-100.0, 100.0), "added virtual seconds per simulated second per leg")
    s_per_sim_s_per_wheel: float = setting(0.00019, between(-100.0, 100.0), "added virtual seconds per simulated second per wheel")
    s_per_sim_s_per_caster: float = setting(0.000053, between(-100.0, 100.0), "added virtual seconds per simulated second per caster")
    s_per_sim_s_per_sensor: float = setting(0.000059, between(-100.0, 100.0), "added virtual seconds per simulated second per proximity sensor")

    def per_organ(self) -> tuple[float, ...]:
        """The per-organ rates in :data:`BODY_ORGANS` order (virtual s per simulated s per organ)."""
        return tuple(getattr(self, f"s_per_sim_s_per_{organ}") for organ in BODY_ORGANS)


def body_features(body: Any) -> np.ndarray:
    """The organ counts of ``body`` (a BodyPlan, or a genome decoded here) in :data:`BODY_FEATURES` order."""
    from asyncevo.task.robot_io import as_plan

    return as_plan(body).organ_counts[_FEATURE_INDEX].astype(np.float64)


@COST_MODELS.register("body")
class BodyCost:
    """``setup_s + sim_time * max(s_per_sim_s + per_organ . organ counts, 0)`` (seconds)."""

    Settings = BodyCostSettings
    deterministic = True

    @classmethod
    def from_settings(cls, settings: BodyCostSettings, tree: SeedTree) -> "BodyCost":
        return cls(settings.setup_s, settings.s_per_sim_s, settings.per_organ())

    def __init__(self, setup_s: float, s_per_sim_s: float, per_organ: tuple[float, ...]) -> None:
        if len(per_organ) != len(BODY_FEATURES):
            raise ValueError(f"the body cost model needs {len(BODY_FEATURES)} per-organ terms ({', '.join(BODY_FEATURES)})")
        self.setup_s, self.s_per_sim_s = float(setup_s), float(s_per_sim_s)
        self.per_organ = np.asarray(per_organ, dtype=np.float64)
        # the rate of each plan priced lately (a plan is priced at least twice, expected and duration;
        # plans hash by identity and are immutable; bounded, so old plans are let go)
        self.rates: dict[BodyPlan, float] = {}

    def rate(self, body: Any) -> float:
        """Virtual seconds per simulated second for ``body``."""
        known = self.rates.get(body) if isinstance(body, BodyPlan) else None
        if known is None:
            known = max(self.s_per_sim_s + float(self.per_organ @ body_features(body)), 0.0)
            if isinstance(body, BodyPlan):
                if len(self.rates) >= RATES_KEPT:
                    self.rates.clear()
                self.rates[body] = known
        return known

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        if body is None:
            raise ValueError(f"evaluation {eval_id}: the body cost model needs the evaluated body")
        known = self.rates.get(body) if type(body) is BodyPlan else None  # the usual case, without a call
        return self.setup_s + result.sim_time * (self.rate(body) if known is None else known)

    def expected(self, eval_id: int, body: Any, task: TaskSettings) -> float:
        """The duration of an evaluation that runs the whole task (a dropped one stops earlier)."""
        if body is None:
            raise ValueError(f"evaluation {eval_id}: the body cost model needs the evaluated body")
        return self.setup_s + task.duration * self.rate(body)
