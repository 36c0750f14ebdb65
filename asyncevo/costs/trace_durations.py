"""The ``trace_durations`` cost model (``trace`` before: old configs still say so): the durations of a recorded ``times.csv`` (``eval,id,start_us,end_us``),
the i-th evaluation of the run taking the i-th recorded duration (cycling when the run is longer)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from asyncevo.costs.registry import COST_MODELS
from asyncevo.errors import UserError
from asyncevo.protocols import EvalResult, TaskSettings
from asyncevo.seeding import SeedTree
from asyncevo.settings import setting


@dataclass(frozen=True)
class TraceDurationsSettings:
    trace: str = setting("", None, "trace: path to a schedule trace, a times.csv (eval,id,start_us,end_us), whose durations the trace_durations model uses")


@COST_MODELS.register("trace_durations")
class TraceDurationsCost:
    Settings = TraceDurationsSettings
    deterministic = True

    @classmethod
    def from_settings(cls, settings: TraceDurationsSettings, tree: SeedTree) -> "TraceDurationsCost":
        return cls(read_trace_durations(Path(settings.trace)))

    def __init__(self, durations_s: np.ndarray) -> None:
        if durations_s.size == 0:
            raise UserError("the cost trace holds no evaluation")
        self.durations_s = durations_s
        self.mean_s = float(durations_s.mean())

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return float(self.durations_s[eval_id % self.durations_s.size])

    def expected(self, eval_id: int, body: Any, task: TaskSettings) -> float:
        """The trace's mean duration: which recorded duration an evaluation gets is no property of it."""
        return self.mean_s


COST_MODELS.alias("trace", "trace_durations")  # its name before the rename: old configs and run directories


def read_trace_durations(path: Path) -> np.ndarray:
    """Durations in seconds, in file order, from a ``eval,id,start_us,end_us`` trace."""
    from asyncevo.schedule_trace import read_times_csv

    return read_times_csv(Path(path))["duration_s"].to_numpy()
