"""What every evaluator takes and returns.

A result depends only on its request (body, controller parameters, seed, task settings), never on the
process it ran in or on what that process evaluated before.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from asyncevo.settings import MAX_SIM_S, above, between, registered, setting

N_TRAJECTORY_POINTS = 180


@dataclass(frozen=True)
class TaskSettings:
    """The exploration task: arena name, simulated duration (s), control period (s), and the not-moved
    rule (the reference's ``M_NIPES::finish_eval``): a control step "moved" when it moved the body more
    than ``move_threshold`` metres in x, y or z; an evaluation whose first ``stop_if_still_after``
    seconds hold at most ``still_moves`` moving control steps is stopped there and dropped. These are
    also the ``[task]`` config keys (with ``evaluator``): each is declared here only."""

    arena: str = setting("side_obstacles", None, "arena name or path to an arena TOML")
    duration: float = setting(60.0, above(0.0, MAX_SIM_S), "simulated seconds per evaluation")
    control_period: float = setting(0.1, above(0.0, 60.0), "seconds between controller updates (at most the duration)")
    stop_if_still_after: float = setting(10.0, between(0.0, MAX_SIM_S), "seconds after which a still robot is stopped")
    move_threshold: float = setting(0.001, between(0.0, 1.0), "metres a control step must move the body (in x, y or z) to count as moving")
    still_moves: int = setting(10, between(0, 10**9), "an evaluation with at most this many moving control steps in its first stop_if_still_after seconds is stopped there and dropped (0: one moving step is enough)")
    noise_stream: str = setting("counter", registered("asyncevo.task.noise_stream", "NOISE_STREAMS"), "where the sensor noise comes from: counter (a pure function of the request's seed, control step and sensor; drawn in the compiled kernel) or seed_sequence (a numpy Generator per request: the stream before issue 23, for redoing older runs)")


@dataclass(frozen=True, eq=False)
class EvalRequest:
    """One evaluation: a body (genome, a ``networkx.DiGraph``, or a decoded ``BodyPlan``), controller
    parameters (flat vector, bounded [-1, 1]), its own integer seed, the task settings."""

    body: Any
    params: np.ndarray
    seed: int
    task: TaskSettings = field(default_factory=TaskSettings)
    eval_id: int = -1  # bookkeeping only: never used to compute the result


@dataclass(frozen=True, eq=False)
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

