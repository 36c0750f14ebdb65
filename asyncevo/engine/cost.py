"""Cost models: the virtual duration (seconds) an evaluation occupies one virtual core.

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

import numpy as np

from asyncevo.config import CostConfig
from asyncevo.errors import UserError
from asyncevo.evaluators.protocol import EvalResult
from asyncevo.seeding import SeedTree


class CostModel:
    """``duration(eval_id, result, cpu_s) -> virtual seconds``."""

    deterministic = True

    def duration(self, eval_id: int, result: EvalResult, cpu_s: float) -> float:
        raise NotImplementedError


class SimTimeCost(CostModel):
    def __init__(self, setup_s: float, s_per_sim_s: float) -> None:
        self.setup_s, self.s_per_sim_s = setup_s, s_per_sim_s

    def duration(self, eval_id: int, result: EvalResult, cpu_s: float) -> float:
        return self.setup_s + result.sim_time * self.s_per_sim_s


class LognormalCost(CostModel):
    """Durations drawn in blocks of ``BLOCK`` evaluation ids, each block from its own named stream, so
    an evaluation's duration depends only on its id."""

    BLOCK = 1024

    def __init__(self, mean_s: float, sigma: float, tree: SeedTree) -> None:
        self.mu = math.log(mean_s) - 0.5 * sigma * sigma  # so that the mean is mean_s
        self.sigma = sigma
        self.tree = tree.child("cost", "lognormal")
        self._blocks: dict[int, np.ndarray] = {}

    def duration(self, eval_id: int, result: EvalResult, cpu_s: float) -> float:
        block, offset = divmod(eval_id, self.BLOCK)
        values = self._blocks.get(block)
        if values is None:
            values = self.tree.rng(block).lognormal(self.mu, self.sigma, self.BLOCK)
            self._blocks = {block: values}  # ids arrive roughly in order: keep only the current block
        return float(values[offset])


class FixedCost(CostModel):
    def __init__(self, duration_s: float) -> None:
        self.duration_s = duration_s

    def duration(self, eval_id: int, result: EvalResult, cpu_s: float) -> float:
        return self.duration_s


class MeasuredCost(CostModel):
    deterministic = False

    def duration(self, eval_id: int, result: EvalResult, cpu_s: float) -> float:
        return max(cpu_s, 1e-6)


class TraceCost(CostModel):
    def __init__(self, durations_s: np.ndarray) -> None:
        if durations_s.size == 0:
            raise UserError("the cost trace holds no evaluation")
        self.durations_s = durations_s

    def duration(self, eval_id: int, result: EvalResult, cpu_s: float) -> float:
        return float(self.durations_s[eval_id % self.durations_s.size])


def read_trace_durations(path: Path) -> np.ndarray:
    """Durations in seconds, in file order, from a ``eval,id,start_us,end_us`` trace."""
    from asyncevo.trace import read_times_csv

    return read_times_csv(Path(path))["duration_s"].to_numpy()


def cost_model(config: CostConfig, tree: SeedTree) -> CostModel:
    """The cost model a config names."""
    if config.model == "sim_time":
        return SimTimeCost(config.setup_s, config.s_per_sim_s)
    if config.model == "lognormal":
        return LognormalCost(config.mean_s, config.sigma, tree)
    if config.model == "fixed":
        return FixedCost(config.duration_s)
    if config.model == "measured":
        return MeasuredCost()
    if config.model == "trace":
        return TraceCost(read_trace_durations(Path(config.trace)))
    raise UserError(f"unknown cost model {config.model!r}")
