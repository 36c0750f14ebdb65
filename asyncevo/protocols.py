"""The plug-in interfaces, as ``typing.Protocol``s: what the engine and the executors rely on.

- :class:`Evaluator` computes one :class:`~asyncevo.evaluators.protocol.EvalResult` per request
  (registry: ``asyncevo.evaluators.EVALUATORS``);
- :class:`Executor` is where evaluators run; ``submit`` returns one :class:`Handle` per request
  (registry: ``asyncevo.executors.EXECUTORS``);
- :class:`Learner` is a controller learner with the ask/tell surface (NIP-ES, or a test double);
- :class:`CostModel` gives an evaluation's virtual duration (registry: ``asyncevo.costs.COST_MODELS``);
- :class:`DispatchOrder` is the virtual ready queue (registry: ``asyncevo.engine.queue.DISPATCH_ORDERS``).

A plug-in satisfies its protocol structurally: it needs no base class, only these attributes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:
    import numpy as np

    from asyncevo.evaluators.protocol import EvalRequest, EvalResult


@runtime_checkable
class Evaluator(Protocol):
    """``evaluate(request)``: one result; ``evaluate_many(requests)``: the same results, batched when
    ``batch_size > 1`` (executors then send up to ``batch_size`` requests at a time)."""

    name: str
    batch_size: int

    def evaluate(self, request: EvalRequest) -> EvalResult: ...

    def evaluate_many(self, requests: Sequence[EvalRequest]) -> list[EvalResult]: ...


EvaluatorFactory = Callable[[], Evaluator]  # picklable, zero-argument: workers build their own


@runtime_checkable
class Handle(Protocol):
    """The future result of one submitted request: ``(result, cpu seconds)``, blocking until ready."""

    def result(self) -> tuple[EvalResult, float]: ...


@runtime_checkable
class Executor(Protocol):
    """Where requests really run. ``submit`` is called the moment a learner asks (a whole generation at
    once) and must not block; ``failures`` lists every failed attempt (the manifest records them)."""

    name: str
    workers: int
    failures: list[dict[str, Any]]

    def submit(self, requests: list[EvalRequest]) -> list[Handle]: ...

    def close(self) -> None: ...

    def __enter__(self) -> Executor: ...

    def __exit__(self, *exc: object) -> None: ...


class Candidate(Protocol):
    """One controller a learner asked for: its id and flat parameter vector."""

    id: int
    params: np.ndarray


class Score(Protocol):
    """How a learner scored one told candidate."""

    id: int
    novelty: float
    objective: float


@runtime_checkable
class Learner(Protocol):
    """A controller learner: ``ask()`` a generation (every candidate is then told once), ``tell`` each
    result; ``best_*`` describe the best evaluation so far (``best_id``: its candidate id, None before
    any), ``last_scores`` the latest generation's scores, ``stop_reason`` why it is ``done``."""

    n_evals: int
    best_fitness: float
    best_params: np.ndarray | None
    best_descriptor: np.ndarray | None
    best_trajectory: np.ndarray | None
    best_id: int | None
    stop_reason: str
    last_scores: tuple[Score, ...]

    @property
    def done(self) -> bool: ...

    def ask(self) -> list[Candidate]: ...

    def tell(self, candidate_id: int, result: EvalResult) -> None: ...


@runtime_checkable
class CostModel(Protocol):
    """``duration(eval_id, body, result, cpu_s)``: virtual seconds one evaluation holds a core.
    ``Settings``: the dataclass of its ``[cost]`` keys, ``from_settings`` builds the model from them;
    ``deterministic`` is False when durations depend on real timing."""

    deterministic: bool

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float: ...


@runtime_checkable
class DispatchOrder(Protocol):
    """The ready queue: waiting jobs (with ``t_ready`` and ``eval_id``) popped in this order's sequence.
    Built as ``cls(rng)`` on the run's dispatch stream."""

    def __len__(self) -> int: ...

    def push_many(self, jobs: list[Any]) -> None: ...

    def pop(self) -> Any: ...


__all__ = ["Candidate", "CostModel", "DispatchOrder", "Evaluator", "EvaluatorFactory", "Executor", "Handle", "Learner", "Score"]
