"""Cost models: the virtual duration (seconds) an evaluation occupies one virtual core.

Every model answers ``duration(eval_id, body, result, cpu_s)``: the evaluation's id, the body it
evaluated (the request's ``BodyPlan``; None where no body is known), its result and the real CPU
seconds its worker spent.

- ``body`` (the default): ``body_setup_s + sim_time * (body_s_per_sim_s + sum of per-organ terms)``,
  the organs being the body's legs, wheels, casters and proximity sensors. The coefficients are a
  least-squares fit of PyBullet CPU time (``asyncevo bench cost``): a 60 s PyBullet evaluation costs
  0.06-0.32 CPU s on the reference machine depending on the body (legs are the most expensive part), and that
  spread is what lets fast bodies out-breed slow ones in an asynchronous run. The time per simulated
  second is never taken below 0.
- ``sim_time``: ``setup_s + sim_time * s_per_sim_s`` — the simulated seconds the evaluation really ran
  (a still robot is stopped after 10 s, so it is cheap) at a calibrated speed. The default calibration
  is the ``pybullet`` benchmark's median on this project's reference machine.
- ``lognormal``: an independent draw per evaluation with the given mean and sigma, from a stream keyed
  by the evaluation's id (so it does not depend on dispatch order).
- ``fixed``: the same duration for every evaluation.
- ``measured``: the real CPU seconds the evaluation took in its worker; the run is then marked
  non-deterministic.
- ``trace``: the durations of a recorded ``times.csv`` (``eval,id,start_us,end_us``), the i-th
  evaluation of the run taking the i-th recorded duration (cycling when the run is longer).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from asyncevo.config import CostConfig
from asyncevo.errors import UserError
from asyncevo.evaluators.protocol import EvalResult
from asyncevo.seeding import SeedTree


class CostModel:
    """``duration(eval_id, body, result, cpu_s) -> virtual seconds``; ``from_config`` builds one from
    its settings in ``[cost]``; ``deterministic`` is False when durations depend on real timing."""

    deterministic = True

    @classmethod
    def from_config(cls, config: CostConfig, tree: SeedTree) -> "CostModel":
        raise NotImplementedError

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        raise NotImplementedError


COST_MODELS: dict[str, type[CostModel]] = {}  # the registry: cost.model name -> class


def register(name: str):
    """Class decorator: ``@register("name")`` makes a cost model available as ``cost.model = "name"``."""

    def add(cls: type[CostModel]) -> type[CostModel]:
        COST_MODELS[name] = cls
        return cls

    return add


BODY_ORGANS = ("leg", "wheel", "caster", "sensor")  # the organs whose counts the body model uses
BODY_FEATURES = tuple(f"n_{organ}s" for organ in BODY_ORGANS)  # their BodyPlan counts


def body_features(body: Any) -> np.ndarray:
    """The organ counts of ``body`` (a BodyPlan, or a genome decoded here) in :data:`BODY_FEATURES` order."""
    from asyncevo.task.robot_io import as_plan

    plan = as_plan(body)
    cached = plan._cache.get("cost_features")
    if cached is None:
        cached = plan._cache["cost_features"] = np.array([getattr(plan, f) for f in BODY_FEATURES], dtype=np.float64)
    return cached


@register("body")
class BodyCost(CostModel):
    """``setup_s + sim_time * max(s_per_sim_s + per_organ . organ counts, 0)`` (seconds)."""

    @classmethod
    def from_config(cls, config: CostConfig, tree: SeedTree) -> "BodyCost":
        return cls(config.body_setup_s, config.body_s_per_sim_s,
                   tuple(getattr(config, f"body_s_per_sim_s_per_{organ}") for organ in BODY_ORGANS))

    def __init__(self, setup_s: float, s_per_sim_s: float, per_organ: tuple[float, ...]) -> None:
        if len(per_organ) != len(BODY_FEATURES):
            raise ValueError(f"the body cost model needs {len(BODY_FEATURES)} per-organ terms ({', '.join(BODY_FEATURES)})")
        self.setup_s, self.s_per_sim_s = float(setup_s), float(s_per_sim_s)
        self.per_organ = np.asarray(per_organ, dtype=np.float64)

    def rate(self, body: Any) -> float:
        """Virtual seconds per simulated second for ``body``."""
        return max(self.s_per_sim_s + float(self.per_organ @ body_features(body)), 0.0)

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        if body is None:
            raise ValueError(f"evaluation {eval_id}: the body cost model needs the evaluated body")
        return self.setup_s + result.sim_time * self.rate(body)


@register("sim_time")
class SimTimeCost(CostModel):
    @classmethod
    def from_config(cls, config: CostConfig, tree: SeedTree) -> "SimTimeCost":
        return cls(config.setup_s, config.s_per_sim_s)

    def __init__(self, setup_s: float, s_per_sim_s: float) -> None:
        self.setup_s, self.s_per_sim_s = setup_s, s_per_sim_s

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return self.setup_s + result.sim_time * self.s_per_sim_s


@register("lognormal")
class LognormalCost(CostModel):
    """Durations drawn in blocks of ``BLOCK`` evaluation ids, each block from its own named stream, so
    an evaluation's duration depends only on its id."""

    BLOCK = 1024

    @classmethod
    def from_config(cls, config: CostConfig, tree: SeedTree) -> "LognormalCost":
        return cls(config.mean_s, config.sigma, tree)

    def __init__(self, mean_s: float, sigma: float, tree: SeedTree) -> None:
        self.mu = math.log(mean_s) - 0.5 * sigma * sigma  # so that the mean is mean_s
        self.sigma = sigma
        self.tree = tree.child("cost", "lognormal")
        self._blocks: dict[int, np.ndarray] = {}

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        block, offset = divmod(eval_id, self.BLOCK)
        values = self._blocks.get(block)
        if values is None:
            values = self.tree.rng(block).lognormal(self.mu, self.sigma, self.BLOCK)
            self._blocks = {block: values}  # ids arrive roughly in order: keep only the current block
        return float(values[offset])


@register("fixed")
class FixedCost(CostModel):
    @classmethod
    def from_config(cls, config: CostConfig, tree: SeedTree) -> "FixedCost":
        return cls(config.duration_s)

    def __init__(self, duration_s: float) -> None:
        self.duration_s = duration_s

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return self.duration_s


@register("measured")
class MeasuredCost(CostModel):
    deterministic = False

    @classmethod
    def from_config(cls, config: CostConfig, tree: SeedTree) -> "MeasuredCost":
        return cls()

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return max(cpu_s, 1e-6)


@register("trace")
class TraceCost(CostModel):
    @classmethod
    def from_config(cls, config: CostConfig, tree: SeedTree) -> "TraceCost":
        return cls(read_trace_durations(Path(config.trace)))

    def __init__(self, durations_s: np.ndarray) -> None:
        if durations_s.size == 0:
            raise UserError("the cost trace holds no evaluation")
        self.durations_s = durations_s

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return float(self.durations_s[eval_id % self.durations_s.size])


def read_trace_durations(path: Path) -> np.ndarray:
    """Durations in seconds, in file order, from a ``eval,id,start_us,end_us`` trace."""
    from asyncevo.trace import read_times_csv

    return read_times_csv(Path(path))["duration_s"].to_numpy()


def cost_model(config: CostConfig, tree: SeedTree) -> CostModel:
    """The cost model a config names."""
    cls = COST_MODELS.get(config.model)
    if cls is None:
        raise UserError(f"unknown cost model {config.model!r}; choose from {', '.join(COST_MODELS)}")
    return cls.from_config(config, tree)


def is_deterministic(model: str) -> bool:
    """Whether the named cost model's durations depend only on the run (not on real timing)."""
    return COST_MODELS[model].deterministic
