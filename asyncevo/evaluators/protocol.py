"""What every evaluator takes and returns.

A result depends only on its request (body, controller parameters, seed, task settings), never on the
process it ran in or on what that process evaluated before.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

N_TRAJECTORY_POINTS = 180


@dataclass(frozen=True)
class TaskSettings:
    """The exploration task: arena name, simulated duration (s), control period (s), and the not-moved
    rule (the reference's ``M_NIPES::finish_eval``): a control step "moved" when it moved the body more
    than ``move_threshold`` metres in x, y or z; an evaluation whose first ``stop_if_still_after``
    seconds hold at most ``still_moves`` moving control steps is stopped there and dropped."""

    arena: str = "side_obstacles"
    duration: float = 60.0
    control_period: float = 0.1
    stop_if_still_after: float = 10.0
    move_threshold: float = 0.001  # metres: a control step that moves the body more than this in x, y or z "moved"
    still_moves: int = 10  # at most this many moving control steps in the first stop_if_still_after s: dropped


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

