"""The inline executor: evaluations computed in this process, lazily, when a virtual core takes one.

A batching evaluator (``batch_size > 1``) computes the needed group together with other pending groups,
up to ``batch_size`` requests, so its numpy batches span many learners. An evaluation that raises is
retried as in the process pool (a failed batch is retried group by group, each at most ``1 + retries``
times); one that fails every attempt makes its handles raise
:class:`~asyncevo.executors.common.EvaluationFailed`, and every attempt is logged in ``failures``. (A
crash or a hang of the evaluator itself takes this process with it: use ``process`` for those.)
"""

from __future__ import annotations

from typing import Any

from asyncevo.evaluators.protocol import EvalRequest, EvalResult
from asyncevo.executors.common import DEFAULT_RETRIES, ClosingContext, EvaluationFailed, ExecutorOptions, evaluate_group, gave_up
from asyncevo.protocols import EvaluatorFactory, Handle


class _LazyGroup:
    """Requests computed together the first time one of their handles is asked for its result."""

    __slots__ = ("_owner", "requests", "_results", "_error")

    def __init__(self, owner: "InlineExecutor", requests: list[EvalRequest]) -> None:
        self._owner, self.requests = owner, requests
        self._results: list[tuple[EvalResult, float]] | None = None
        self._error: EvaluationFailed | None = None

    def results(self) -> list[tuple[EvalResult, float]]:
        if self._results is None and self._error is None:
            self._owner.compute(self)
        if self._error is not None:
            raise self._error
        assert self._results is not None
        return self._results

    def set(self, results: "list[tuple[EvalResult, float]] | EvaluationFailed") -> None:
        if isinstance(results, EvaluationFailed):
            self._error = results
        else:
            self._results, self.requests = results, []


class LazyHandle:
    """The handle of request ``index`` of a lazy group."""

    __slots__ = ("_group", "_index")

    def __init__(self, group: _LazyGroup, index: int) -> None:
        self._group, self._index = group, index

    def result(self) -> tuple[EvalResult, float]:
        results = self._group._results  # computed already (the group's other handles): no call
        return (results if results is not None else self._group.results())[self._index]


class InlineExecutor(ClosingContext):
    """Evaluates in this process when a virtual core takes the evaluation (see the module docstring)."""

    name = "inline"

    @classmethod
    def from_options(cls, make_evaluator: EvaluatorFactory, options: ExecutorOptions) -> "InlineExecutor":
        return cls(make_evaluator, retries=options.retries)

    def __init__(self, make_evaluator: EvaluatorFactory, retries: int = DEFAULT_RETRIES) -> None:
        self.evaluator = make_evaluator()
        self.retries = retries
        self.batch_size = int(self.evaluator.batch_size)
        self.workers = 1
        self.failures: list[dict[str, Any]] = []
        self._waiting: dict[int, _LazyGroup] = {}  # insertion-ordered: oldest first

    def submit(self, requests: list[EvalRequest]) -> list[Handle]:
        step = self.batch_size if self.batch_size > 1 else 1
        if 0 < len(requests) <= step:  # one group (a generation that fits a batch: the usual case)
            group = _LazyGroup(self, list(requests))
            self._waiting[id(group)] = group
            return [LazyHandle(group, i) for i in range(len(requests))]
        handles: list[Handle] = []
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
        if len(groups) == 1:
            needed.set(self._attempts(needed.requests, self.retries + 1))
            return
        results = self._attempts([r for g in groups for r in g.requests], 1)
        if isinstance(results, EvaluationFailed):  # a failed batch: each group on its own, with retries
            for group in groups:
                group.set(self._attempts(group.requests, self.retries + 1))
            return
        start = 0
        for group in groups:
            size = len(group.requests)
            group.set(results[start : start + size])
            start += size

    def _attempts(self, requests: list[EvalRequest], attempts: int) -> "list[tuple[EvalResult, float]] | EvaluationFailed":
        """The requests' results, trying at most ``attempts`` times; every failure is logged."""
        reasons: list[str] = []
        for attempt in range(1, attempts + 1):
            try:
                return evaluate_group(self.evaluator, requests)
            except Exception as exc:  # logged and retried; the last failure reaches the run as one line
                reasons.append(f"{type(exc).__name__}: {exc}")
                self.failures.append({"eval_ids": [r.eval_id for r in requests], "attempt": attempt, "reason": reasons[-1]})
        return gave_up([r.eval_id for r in requests], reasons)

    def close(self) -> None:
        self._waiting.clear()
