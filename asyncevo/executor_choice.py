"""The default executor, one rule for the Python API (:func:`asyncevo.run`) and ``asyncevo run``.

``auto`` picks by the evaluator's cost per evaluation: ``process`` (one worker process per CPU) for
PyBullet, whose evaluations cost 0.06-0.32 CPU s each, so real parallelism pays; ``inline`` for the
compiled kinematic model and the synthetic evaluator, whose evaluations cost about 0.5 ms, less than
sending a chunk to a worker process and back, and which sweeps parallelise by whole runs (``--jobs``).
Asking for workers (``--workers K``, ``workers=K``) asks for worker processes: ``process`` then.
Only worker processes survive an evaluation that kills or hangs its process (``--eval-timeout``).
The executor never changes results, only real time.
"""

from __future__ import annotations

DEFAULT_EXECUTOR = "auto"
HEAVY_EVALUATORS = frozenset({"pybullet"})  # evaluators worth worker processes (the rule above)


def resolve_executor(kind: str, evaluator: str, workers: int | None = None) -> str:
    """The executor to use: ``kind`` itself, or for ``auto`` the rule above applied to ``evaluator``;
    asking for ``workers`` asks for worker processes (``process``), whatever the evaluator."""
    if kind != DEFAULT_EXECUTOR:
        return kind
    return "process" if evaluator in HEAVY_EVALUATORS or workers is not None else "inline"
