"""An executor that answers from a run's records and sends only what is not recorded to a live one.

Used by resume (records first, then live) and by ``replay --verify`` (records only: a request that
is not in the records, or whose seed differs, is a mismatch). Not in the registry of executors: it is
built from a run's records, not from a name.
"""

from __future__ import annotations

from typing import Any

from asyncevo.evaluators.protocol import EvalRequest, EvalResult
from asyncevo.executors.common import ClosingContext
from asyncevo.protocols import Executor, Handle
from asyncevo.record.checkpoint import RecordedEvaluation


class RecordMismatch(Exception):
    """The run asked for an evaluation its records do not hold (or hold with another seed)."""


class _Ready:
    __slots__ = ("_value",)

    def __init__(self, value: tuple[EvalResult, float]) -> None:
        self._value = value

    def result(self) -> tuple[EvalResult, float]:
        return self._value


class _Missing:
    """A request the records lack: an error only if a virtual core ever takes it."""

    __slots__ = ("_eval_id",)

    def __init__(self, eval_id: int) -> None:
        self._eval_id = eval_id

    def result(self) -> tuple[EvalResult, float]:
        raise RecordMismatch(f"evaluation {self._eval_id} is not in the records")


class RecordedExecutor(ClosingContext):
    """Recorded results by eval id; ``live`` (or None) computes the rest."""

    name = "recorded"

    def __init__(self, recorded: dict[int, RecordedEvaluation], live: Executor | None = None) -> None:
        self.recorded = recorded
        self.live = live
        self.replayed = 0
        self.computed = 0
        self.workers = live.workers if live is not None else 1

    @property
    def failures(self) -> list[dict[str, Any]]:
        """The live executor's failed attempts (replayed evaluations never fail)."""
        return self.live.failures if self.live is not None else []

    def submit(self, requests: list[EvalRequest]) -> list[Handle]:
        handles: list[Any] = [None] * len(requests)
        missing: list[int] = []
        for i, request in enumerate(requests):
            rec = self.recorded.get(request.eval_id)
            if rec is None:
                missing.append(i)
                continue
            if rec.seed != request.seed:
                raise RecordMismatch(
                    f"evaluation {request.eval_id}: the records hold seed {rec.seed}, the run asks for {request.seed}"
                )
            handles[i] = _Ready((rec.result, rec.duration_s))
            self.replayed += 1
        if missing:
            if self.live is None:
                for i in missing:
                    handles[i] = _Missing(requests[i].eval_id)
                return handles
            for i, handle in zip(missing, self.live.submit([requests[i] for i in missing])):
                handles[i] = handle
            self.computed += len(missing)
        return handles

    def close(self) -> None:
        """Nothing to release: the live executor belongs to the caller."""
