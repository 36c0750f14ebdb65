"""Executors: where evaluation requests are really computed (the :class:`~asyncevo.protocols.Executor`
protocol).

``submit(requests)`` is called the moment a learner asks (all of a generation at once) and returns one
handle per request; ``handle.result()`` gives ``(EvalResult, cpu_seconds)`` and blocks only if the
result is not there yet. Results depend only on the requests, so the executor and its number of
workers change speed, never results.

- ``inline`` (:mod:`.inline`): computes in this process, lazily, when a result is first needed;
- ``process`` (:mod:`.process`, :mod:`.worker_pool`): a pool of local worker processes with retries;
- ``ray`` (:mod:`.ray_actors`, optional extra): the same over a Ray cluster;
- :mod:`.recorded`: answers from a run's records (resume, ``verify``); built from records, so
  not registered.

``EXECUTORS`` is the registry (name -> ``"module:Class"``, imported when used): a new executor is one
module whose class has ``from_options(make_evaluator, ExecutorOptions)`` plus one line here; the CLI's
``--executor`` choices read it. :mod:`.common` is the shared leaf (work function, future handle,
chunks, failure accounting); no executor module imports another.
"""

from __future__ import annotations

from asyncevo.errors import UserError
from asyncevo.executors.common import DEFAULT_RETRIES, DEFAULT_TIMEOUT_S, EvaluationFailed, ExecutorOptions
from asyncevo.protocols import EvaluatorFactory, Executor
from asyncevo.registry import Registry

EXECUTORS = Registry("executor", {
    "inline": "asyncevo.executors.inline:InlineExecutor",
    "process": "asyncevo.executors.process:ProcessExecutor",
    "ray": "asyncevo.executors.ray_actors:RayExecutor",
})


def make_executor(kind: str, make_evaluator: EvaluatorFactory, options: ExecutorOptions | None = None) -> Executor:
    """The executor registered as ``kind``, set up with ``options``."""
    try:
        cls = EXECUTORS.load(kind)
    except ValueError as exc:
        raise UserError(f"--executor: {exc}") from None
    return cls.from_options(make_evaluator, options or ExecutorOptions())


__all__ = ["DEFAULT_RETRIES", "DEFAULT_TIMEOUT_S", "EXECUTORS", "EvaluationFailed", "ExecutorOptions", "make_executor"]
