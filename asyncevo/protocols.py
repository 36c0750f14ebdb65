"""The ground floor of the plug-in contract: the request and result types every evaluator takes and
gives, the task settings, the trajectory size, and the plug-in interfaces as ``typing.Protocol``s.

- :class:`Evaluator` computes one :class:`EvalResult` per :class:`EvalRequest`
  (registry: ``asyncevo.evaluators.EVALUATORS``, built as ``cls(settings)`` from its ``Settings``, the
  ``[task.<name>]`` table, or as ``cls()`` when it declares none);
- :class:`Executor` is where evaluators run; ``submit`` returns one :class:`Handle` per request
  (registry: ``asyncevo.executors.EXECUTORS``, built by ``from_options``); :class:`RunningExecutor` is
  the part the engine uses (the recorded-results executor of resume has only that part);
- :class:`Learner` is a controller learner with the ask/tell surface (NIP-ES, or a test double); its
  :class:`Candidate` and :class:`Score` are what the records read;
- :class:`CostModel` gives an evaluation's virtual duration, and its expected duration before it ran
  (registry: ``asyncevo.costs.COST_MODELS``, built by ``from_settings``); :class:`Durations` is the
  part the virtual cluster uses;
- :class:`DispatchOrder` is the virtual ready queue over :class:`QueuedJob`\\ s (registry:
  ``asyncevo.engine.queue.DISPATCH_ORDERS``, built as ``cls(rng)``);
- the evolution rules see robots of the parents' pool as :class:`PoolMember`\\ s: a
  :class:`RemovalRule` says which leave an over-full pool (``asyncevo.evolution.removal.REMOVAL_RULES``),
  an :class:`Objective` ranks a tournament (``asyncevo.evolution.objective.OBJECTIVES``), a
  :class:`NonviableRule` says what becomes of a mating whose child cannot move
  (``asyncevo.evolution.nonviable.NONVIABLE_RULES``); each is built as ``cls(config, tree)`` on the
  ``[evolution]`` settings and the run's seed tree.
- :class:`PluginSettings` is a plug-in's own settings, its config table (``[cost.body]``,
  ``[task.pybullet]``); :class:`CheckedSettings` adds the ``check(task)`` hook through which a plug-in
  validates its settings and inputs before a run starts.

A plug-in satisfies its protocol structurally: it needs no base class, only these attributes. This
module imports nothing of asyncevo but :mod:`asyncevo.settings` (a leaf), so every layer may import it;
``asyncevo.evaluators.protocol`` re-exports the request and result types from here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, TypeVar, runtime_checkable

import numpy as np

from asyncevo.settings import MAX_SIM_S, above, between, choice, registered, setting

if TYPE_CHECKING:
    from asyncevo.executors.common import ExecutorOptions
    from asyncevo.seeding import SeedTree

N_TRAJECTORY_POINTS = 180  # points (x, y) of an evaluation's recorded trajectory
SENSOR_NOISE_SD = 0.005  # metres, default Gaussian noise on an in-range reading (seeded per evaluation; task.sensor_noise)


@dataclass(frozen=True)
class TaskSettings:
    """The exploration task: arena name, simulated duration (s), control period (s), and the not-moved
    rule (the reference's ``M_NIPES::finish_eval``): a control step "moved" when it moved the body more
    than ``move_threshold`` metres in x, y or z; an evaluation whose first ``stop_if_still_after``
    seconds hold at most ``still_moves`` moving control steps is stopped there and dropped. These are
    also the ``[task]`` config keys (with ``evaluator``): each is declared here only."""

    arena: str = setting("side_obstacles", None, "arena name or path to an arena TOML (a relative path: next to the scenario file, else from the current directory)")
    duration: float = setting(60.0, above(0.0, MAX_SIM_S), "simulated seconds per evaluation")
    control_period: float = setting(0.1, above(0.0, 60.0), "seconds between controller updates (at most the duration)")
    stop_if_still_after: float = setting(10.0, between(0.0, MAX_SIM_S), "seconds after which a still robot is stopped")
    move_threshold: float = setting(0.001, between(0.0, 1.0), "metres a control step must move the body (in x, y or z) to count as moving")
    leg_rule: str = setting("oscillator", choice("oscillator", "reference"), "leg joints: oscillator = target 80 deg * sin(2 pi f t), f = 1.5 (out + 1) Hz; reference = misc::get_next_joint_position (target + 80 deg * f * 0.1 * cos(f t) per control step, f in [0, 3] rad/s, clamped to +-80 deg)")
    sensor_noise: float = setting(SENSOR_NOISE_SD, between(0.0, 1.0), "standard deviation (metres) of the Gaussian noise added to every proximity reading (the reference's #inputNoiseLevel is 0)")
    still_moves: int = setting(10, between(0, 10**9), "an evaluation with at most this many moving control steps in its first stop_if_still_after seconds is stopped there and dropped (0: one moving step is enough)")
    noise_stream: str = setting("counter", registered("asyncevo.task.noise_stream", "NOISE_STREAMS"), "where the sensor noise comes from: counter (a pure function of the request's seed, control step and sensor; drawn in the compiled kernel) or seed_sequence (a numpy Generator per request: the stream before issue 23, for redoing older runs)")
    still_step: float = setting(0.0, between(0.0, 60.0), "seconds: the steps the not-moved rule counts (0 = control steps); the reference counts its 0.02 s simulation steps, modelled at constant velocity over each control step (still_rule)")

    def still_rule(self) -> tuple[float, int]:
        """The not-moved rule as the evaluators apply it per control step: (metres a control step must
        move in x, y or z, most moving control steps of a dropped evaluation).

        ``still_step = 0``: ``(move_threshold, still_moves)``. Else the rule counts steps of
        ``still_step`` seconds (the reference's ``M_NIPES::finish_eval`` runs at every 0.02 s simulation
        step): with the body's velocity taken constant over a control step, a control step holds
        ``r = control_period / still_step`` such steps, each moving more than ``move_threshold`` when
        the control step moves more than ``r * move_threshold``; "at most ``still_moves`` moving steps"
        is then at most ``floor(still_moves / r)`` moving control steps (reference: 5 mm and 2)."""
        if self.still_step == 0.0:
            return self.move_threshold, self.still_moves
        r = self.control_period / self.still_step
        return self.move_threshold * r, int(math.floor(self.still_moves / r + 1e-9))


# EvalRequest and EvalResult are made once per evaluation: their __init__ fills the instance dict at
# once instead of the frozen dataclass's one object.__setattr__ per field (about 40 % less time).
# Still frozen (assignment raises), with the same signature (tests/test_protocols.py checks it).


@dataclass(frozen=True, eq=False, init=False)
class EvalRequest:
    """One evaluation: a body (genome, a ``networkx.DiGraph``, or a decoded ``BodyPlan``), controller
    parameters (flat vector: bounded [-1, 1], or a raw CMA-ES genotype with ``learning.weights_from =
    "genotype"``; the controller takes tanh of each), its own integer seed, the task settings. A result
    depends only on its request, never on the process it ran in or on what that process did before."""

    body: Any
    params: np.ndarray
    seed: int
    task: TaskSettings = field(default_factory=TaskSettings)
    eval_id: int = -1  # bookkeeping only: never used to compute the result

    def __init__(self, body: Any, params: np.ndarray, seed: int, task: TaskSettings | None = None, eval_id: int = -1) -> None:
        self.__dict__.update(body=body, params=params, seed=seed, task=TaskSettings() if task is None else task, eval_id=eval_id)


@dataclass(frozen=True, eq=False, init=False)
class EvalResult:
    """Outcome of one evaluation.

    ``fitness``: distinct tiles visited / 64; ``descriptor``: bool (8, 8) visited-tile matrix indexed
    ``[ix, iy]``; ``trajectory``: float (180, 2) x, y in metres; ``moved``: False when the robot had not
    moved in more than ``still_moves`` control steps of the first ``stop_if_still_after`` seconds
    (evaluation stopped there: "dropped");
    ``sim_time``: simulated seconds actually run; ``steps``: physics (or model) steps taken.
    """

    fitness: float
    descriptor: np.ndarray
    trajectory: np.ndarray
    moved: bool
    sim_time: float
    steps: int

    def __init__(self, fitness: float, descriptor: np.ndarray, trajectory: np.ndarray, moved: bool, sim_time: float, steps: int) -> None:
        self.__dict__.update(fitness=fitness, descriptor=descriptor, trajectory=trajectory, moved=moved, sim_time=sim_time, steps=steps)


# -- plug-in settings -----------------------------------------------------------------------------
@runtime_checkable
class PluginSettings(Protocol):
    """The settings of one plug-in: a frozen dataclass whose fields (made with
    :func:`asyncevo.settings.setting`: a default, a per-key check, a one-line doc with units) are the
    keys of its own config table, ``[<section>.<plug-in name>]``. Read only when the plug-in is chosen
    (:mod:`asyncevo.config_tables`); a plug-in without keys has :class:`asyncevo.settings.NoSettings`."""

    __dataclass_fields__: ClassVar[dict[str, Any]]


@runtime_checkable
class CheckedSettings(PluginSettings, Protocol):
    """Settings with the ``check`` hook: ``check(task)`` raises :class:`asyncevo.errors.UserError` (one
    line naming the key and the fix) for what the per-key checks cannot see: a rule across keys or with
    the task (the physics step must divide the control period), an input file (a cost trace). Called
    for every chosen plug-in before a run starts (``asyncevo.config_tables.check_plugins``), never on a
    recorded run (its input files are checked by their hashes instead)."""

    def check(self, task: TaskSettings) -> None: ...


# -- evaluators and executors ---------------------------------------------------------------------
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
class RunningExecutor(Protocol):
    """What the engine uses of an executor. ``submit`` is called the moment a learner asks (a whole
    generation at once) and must not block; ``failures`` lists every failed attempt (the manifest
    records them)."""

    name: str
    workers: int
    failures: list[dict[str, Any]]

    def submit(self, requests: list[EvalRequest]) -> list[Handle]: ...

    def close(self) -> None: ...

    def __enter__(self) -> RunningExecutor: ...

    def __exit__(self, *exc: object) -> None: ...


@runtime_checkable
class Executor(RunningExecutor, Protocol):
    """A registered executor: a running one, built by ``from_options(make_evaluator, options)``."""

    @classmethod
    def from_options(cls, make_evaluator: EvaluatorFactory, options: ExecutorOptions) -> Executor: ...


# -- learners -------------------------------------------------------------------------------------
@runtime_checkable
class Candidate(Protocol):
    """One controller a learner asked for: its ``id`` (unique in the learner), flat parameter vector,
    and where it was sampled: ``generation`` (0-based, across restarts) and ``restart`` (0 = first
    run); the evaluations table records all four."""

    @property
    def id(self) -> int: ...

    @property
    def params(self) -> np.ndarray: ...

    @property
    def generation(self) -> int: ...

    @property
    def restart(self) -> int: ...


@runtime_checkable
class Score(Protocol):
    """How a learner scored one told candidate (the scores table records novelty and objective)."""

    @property
    def id(self) -> int: ...

    @property
    def novelty(self) -> float: ...

    @property
    def objective(self) -> float: ...


@runtime_checkable
class Learner(Protocol):
    """A controller learner: ``ask()`` a generation (every candidate is then told once), ``tell`` each
    result: the tell that closes the generation returns one :class:`Score` per candidate, the others
    return an empty sequence. ``best_*`` describe the best evaluation so far (``best_id``: its
    candidate id, None before any); ``stop_reason`` says why it is ``done`` (None before)."""

    @property
    def n_evals(self) -> int: ...

    @property
    def best_fitness(self) -> float: ...

    @property
    def best_params(self) -> np.ndarray | None: ...

    @property
    def best_descriptor(self) -> np.ndarray | None: ...

    @property
    def best_trajectory(self) -> np.ndarray | None: ...

    @property
    def best_id(self) -> int | None: ...

    @property
    def stop_reason(self) -> str | None: ...

    @property
    def done(self) -> bool: ...

    def ask(self) -> Sequence[Candidate]: ...

    def tell(self, candidate_id: int, result: EvalResult) -> Sequence[Score]: ...


# -- cost models ----------------------------------------------------------------------------------
@runtime_checkable
class Durations(Protocol):
    """What the virtual cluster uses: ``duration(eval_id, body, result, cpu_s)``, the virtual seconds
    one evaluation holds a core (``body``: the request's body, None where none is known)."""

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float: ...


@runtime_checkable
class CostModel(Durations, Protocol):
    """A registered cost model. ``Settings``: its :class:`PluginSettings`, the ``[cost.<name>]`` table
    (a :class:`CheckedSettings` to check them before a run); ``from_settings(settings, tree)`` builds it; ``deterministic``
    is False when durations depend on real timing. ``expected(eval_id, body, task)``: the virtual
    seconds the evaluation is expected to take, known before it runs (no result, no real timing): what
    dispatch orders see as :attr:`QueuedJob.expected_s`."""

    Settings: ClassVar[type]
    deterministic: ClassVar[bool]

    @classmethod
    def from_settings(cls, settings: Any, tree: SeedTree) -> CostModel: ...

    def expected(self, eval_id: int, body: Any, task: TaskSettings) -> float: ...


# -- dispatch orders ------------------------------------------------------------------------------
@runtime_checkable
class QueuedJob(Protocol):
    """What a dispatch order sees of a waiting evaluation: its id, its robot (one learner per robot),
    the virtual time it became ready (s) and its expected virtual duration (s, the cost model's
    :meth:`CostModel.expected`). Re-timing a recorded run gives orders the same four values."""

    @property
    def eval_id(self) -> int: ...

    @property
    def robot_id(self) -> int: ...

    @property
    def t_ready(self) -> float: ...

    @property
    def expected_s(self) -> float: ...


J = TypeVar("J", bound=QueuedJob)


@runtime_checkable
class DispatchOrder(Protocol[J]):
    """The ready queue: waiting jobs popped in this order's sequence. Built as ``cls(rng)`` on the
    run's dispatch stream; it may read only the :class:`QueuedJob` attributes of its jobs."""

    def __len__(self) -> int: ...

    def push_many(self, jobs: Sequence[J]) -> None: ...

    def pop(self) -> J: ...


# -- evolution rules ------------------------------------------------------------------------------
@runtime_checkable
class PoolMember(Protocol):
    """What the evolution rules see of a robot: its id, ``age`` (pool updates it lived through in the
    parents' pool), ``fitness`` (the best its learner found) and decoded body ``plan``."""

    @property
    def robot_id(self) -> int: ...

    @property
    def age(self) -> int: ...

    @property
    def fitness(self) -> float: ...

    @property
    def plan(self) -> Any: ...


M = TypeVar("M", bound=PoolMember)


@runtime_checkable
class RemovalRule(Protocol):
    """Which parents leave a pool holding more than P. ``order(pool, ties)``: indices into ``pool``
    (pool order: earliest entry first), first removed first; the first ``len(pool) - P`` go.
    ``ties``: one uniform number in [0, 1) per member, drawn from the evolution stream at every
    removal whichever rule runs (so the rule does not shift the stream's later draws)."""

    def order(self, pool: Sequence[PoolMember], ties: np.ndarray) -> Sequence[int]: ...


@runtime_checkable
class Objective(Protocol):
    """How tournaments rank their contestants. ``update(pool, removed)`` runs at every pool update,
    after removal and ageing and before that update's tournaments (``removed``: who just left);
    ``rank(contestants)``: the same members, best first (a deterministic order)."""

    def update(self, pool: Sequence[PoolMember], removed: Sequence[PoolMember]) -> None: ...

    def rank(self, contestants: Sequence[M]) -> list[M]: ...


Mating = Callable[[], "tuple[Any, Any, tuple[int, int]]"]  # () -> (genome, plan, (parent a, parent b))


@runtime_checkable
class NonviableRule(Protocol):
    """What becomes of a mating whose child is not viable. ``child(mate, random)``: ``mate()`` runs one
    tournament, crossover and mutation and gives ``(genome, plan, parents)``; ``random()`` gives a
    random viable genome's ``(genome, plan, (-1, -1))``; returns a child whose ``plan.viable``."""

    def child(self, mate: Mating, random: Mating) -> tuple[Any, Any, tuple[int, int]]: ...


__all__ = [
    "N_TRAJECTORY_POINTS", "Candidate", "CheckedSettings", "CostModel", "DispatchOrder", "Durations",
    "EvalRequest", "EvalResult", "Evaluator", "EvaluatorFactory", "Executor", "Handle", "Learner", "Mating",
    "NonviableRule", "Objective", "PoolMember", "PluginSettings", "QueuedJob", "RemovalRule",
    "RunningExecutor", "Score", "TaskSettings",
]
