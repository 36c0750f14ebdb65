"""The inline executor: evaluations computed in this process, lazily, when a virtual core takes one.

A batching evaluator (``batch_size > 1``) computes the needed group together with other pending groups,
up to ``batch_size`` requests, so its numpy batches span many learners.
"""

from __future__ import annotations

from typing import Any

from asyncevo.evaluators.protocol import EvalRequest, EvalResult
from asyncevo.executors.common import ClosingContext, ExecutorOptions, evaluate_group
from asyncevo.protocols import EvaluatorFactory, Handle


class _LazyGroup:
    """Requests computed together the first time one of their handles is asked for its result."""

    __slots__ = ("_owner", "requests", "_results")

    def __init__(self, owner: "InlineExecutor", requests: list[EvalRequest]) -> None:
        self._owner, self.requests = owner, requests
        self._results: list[tuple[EvalResult, float]] | None = None

    def results(self) -> list[tuple[EvalResult, float]]:
        if self._results is None:
            self._owner.compute(self)
        assert self._results is not None
        return self._results

    def set(self, results: list[tuple[EvalResult, float]]) -> None:
        self._results, self.requests = results, []


class LazyHandle:
    """The handle of request ``index`` of a lazy group."""

    __slots__ = ("_group", "_index")

    def __init__(self, group: _LazyGroup, index: int) -> None:
        self._group, self._index = group, index

    def result(self) -> tuple[EvalResult, float]:
        return self._group.results()[self._index]


class InlineExecutor(ClosingContext):
    """Evaluates in this process when a virtual core takes the evaluation (see the module docstring)."""

    name = "inline"

    @classmethod
    def from_options(cls, make_evaluator: EvaluatorFactory, options: ExecutorOptions) -> "InlineExecutor":
        return cls(make_evaluator)

    def __init__(self, make_evaluator: EvaluatorFactory) -> None:
        self.evaluator = make_evaluator()
        self.batch_size = int(self.evaluator.batch_size)
        self.workers = 1
        self.failures: list[dict[str, Any]] = []
        self._waiting: dict[int, _LazyGroup] = {}  # insertion-ordered: oldest first

    def submit(self, requests: list[EvalRequest]) -> list[Handle]:
        handles: list[Handle] = []
        step = self.batch_size if self.batch_size > 1 else 1
        for start in range(0, len(requests), step):
            group = _LazyGroup(self, requests[start : start + step])
            self._waiting[id(group)] = group
            handles.extend(LazyHandle(group, i) for i in range(len(group.requests)))
        return handles

    def compute(self, needed: _LazyGroup) -> None:
        """Compute ``needed`` now, with the oldest other waiting groups that fit in one batch."""
        groups = [self._waiting.pop(id(needed))]
        size = len(needed.requests)
        if self.batch_size > 1:
            taken = []
            for key, group in self._waiting.items():  # oldest first; stop at the first that overflows
                if size + len(group.requests) > self.batch_size:
                    break
                taken.append(key)
                size += len(group.requests)
            groups.extend(self._waiting.pop(key) for key in taken)
        results = evaluate_group(self.evaluator, [r for g in groups for r in g.requests])
        start = 0
        for group in groups:
            size = len(group.requests)
            group.set(results[start : start + size])
            start += size

    def close(self) -> None:
        self._waiting.clear()
