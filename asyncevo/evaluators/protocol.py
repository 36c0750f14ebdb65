"""What every evaluator takes and returns, re-exported from their ground-floor home
:mod:`asyncevo.protocols` (kept so that existing imports keep working; new code imports from there).

A result depends only on its request (body, controller parameters, seed, task settings), never on the
process it ran in or on what that process evaluated before.
"""

from __future__ import annotations

from asyncevo.protocols import N_TRAJECTORY_POINTS, EvalRequest, EvalResult, TaskSettings

__all__ = ["N_TRAJECTORY_POINTS", "EvalRequest", "EvalResult", "TaskSettings"]
