"""The ``trace`` cost model: the durations of a recorded ``times.csv`` (``eval,id,start_us,end_us``),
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
class TraceSettings:
    """The ``[cost.trace]`` table."""

    path: str = setting("", None, "path to a times.csv (eval,id,start_us,end_us) whose durations are replayed (a relative path: next to the scenario file, else from the current directory)")

    def check(self, task: TaskSettings) -> None:
        """A UserError unless ``path`` names a readable trace holding at least one evaluation."""
        if not self.path:
            raise UserError("config cost.model = 'trace' needs cost.trace.path = 'path/to/times.csv'")
        if Path(self.path).is_dir():
            raise UserError(f"cost.trace.path = {self.path!r} is a directory; give the trace's times.csv file")
        if not Path(self.path).is_file():
            raise UserError(f"cost.trace.path = {self.path!r}: no such file")
        if read_trace_durations(Path(self.path)).size == 0:
            raise UserError(f"cost.trace.path = {self.path!r}: the trace holds no evaluation")


@COST_MODELS.register("trace")
class TraceCost:
    Settings = TraceSettings
    deterministic = True

    @classmethod
    def from_settings(cls, settings: TraceSettings, tree: SeedTree) -> "TraceCost":
        return cls(read_trace_durations(Path(settings.path)))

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



def read_trace_durations(path: Path) -> np.ndarray:
    """Durations in seconds, in file order, from a ``eval,id,start_us,end_us`` trace."""
    from asyncevo.schedule_trace import read_times_csv

    return read_times_csv(Path(path))["duration_s"].to_numpy()
