"""Body-blind cost models: ``sim_time``, ``lognormal``, ``fixed`` and ``measured``.

- ``sim_time``: ``setup_s + sim_time * s_per_sim_s`` — the simulated seconds the evaluation really ran
  (a still robot is stopped after 10 s, so it is cheap) at a calibrated speed. The default calibration
  is the ``pybullet`` benchmark's median on this project's reference machine.
- ``lognormal``: an independent draw per evaluation with the given mean and sigma, from a stream keyed
  by the evaluation's id (so it does not depend on dispatch order).
- ``fixed``: the same duration for every evaluation.
- ``measured``: the real CPU seconds the evaluation took in its worker; the run is then marked
  non-deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from asyncevo.costs.registry import COST_MODELS
from asyncevo.protocols import EvalResult, TaskSettings
from asyncevo.seeding import SeedTree
from asyncevo.settings import MAX_EVAL_S, NoSettings, above, between, setting


@dataclass(frozen=True)
class SimTimeSettings:
    """The ``[cost.sim_time]`` table."""

    # defaults: `asyncevo bench pybullet` (calibrated_setup_s, calibrated_s_per_sim_s) on the reference 2-core machine
    setup_s: float = setting(0.04, between(0.0, MAX_EVAL_S), "seconds of set-up per evaluation (connect, build, settle)")
    s_per_sim_s: float = setting(0.0043, between(0.0, 100.0), "virtual seconds per simulated second (calibrated by the pybullet bench)")


@COST_MODELS.register("sim_time")
class SimTimeCost:
    Settings = SimTimeSettings
    deterministic = True

    @classmethod
    def from_settings(cls, settings: SimTimeSettings, tree: SeedTree) -> "SimTimeCost":
        return cls(settings.setup_s, settings.s_per_sim_s)

    def __init__(self, setup_s: float, s_per_sim_s: float) -> None:
        self.setup_s, self.s_per_sim_s = setup_s, s_per_sim_s

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return self.setup_s + result.sim_time * self.s_per_sim_s

    def expected(self, eval_id: int, body: Any, task: TaskSettings) -> float:
        """The duration of an evaluation that runs the whole task (a dropped one stops earlier)."""
        return self.setup_s + task.duration * self.s_per_sim_s


@dataclass(frozen=True)
class LognormalSettings:
    """The ``[cost.lognormal]`` table."""

    mean_s: float = setting(0.8, above(0.0, MAX_EVAL_S), "mean duration in seconds")
    sigma: float = setting(0.3, between(0.0, 5.0), "sigma of the underlying normal")


@COST_MODELS.register("lognormal")
class LognormalCost:
    """Durations drawn in blocks of ``BLOCK`` evaluation ids, each block from its own named stream, so
    an evaluation's duration depends only on its id."""

    Settings = LognormalSettings
    deterministic = True
    BLOCK = 1024

    @classmethod
    def from_settings(cls, settings: LognormalSettings, tree: SeedTree) -> "LognormalCost":
        return cls(settings.mean_s, settings.sigma, tree)

    def __init__(self, mean_s: float, sigma: float, tree: SeedTree) -> None:
        self.mean_s = mean_s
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

    def expected(self, eval_id: int, body: Any, task: TaskSettings) -> float:
        """The distribution's mean: the draw itself is noise no scheduler could foresee."""
        return self.mean_s


@dataclass(frozen=True)
class FixedSettings:
    """The ``[cost.fixed]`` table."""

    duration_s: float = setting(0.8, above(0.0, MAX_EVAL_S), "seconds per evaluation")


@COST_MODELS.register("fixed")
class FixedCost:
    Settings = FixedSettings
    deterministic = True

    @classmethod
    def from_settings(cls, settings: FixedSettings, tree: SeedTree) -> "FixedCost":
        return cls(settings.duration_s)

    def __init__(self, duration_s: float) -> None:
        self.duration_s = duration_s

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return self.duration_s

    def expected(self, eval_id: int, body: Any, task: TaskSettings) -> float:
        return self.duration_s


@COST_MODELS.register("measured")
class MeasuredCost:
    Settings = NoSettings
    deterministic = False

    @classmethod
    def from_settings(cls, settings: NoSettings, tree: SeedTree) -> "MeasuredCost":
        return cls()

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return max(cpu_s, 1e-6)

    def expected(self, eval_id: int, body: Any, task: TaskSettings) -> float:
        """Unknown before the evaluation ran: 0 for every one, so orders by expected cost fall back
        to their tie rule."""
        return 0.0
