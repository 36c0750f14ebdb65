"""The executors' failure limits, defined once: retries of an evaluation whose worker raised, died or
hung, and the real-time limit of one evaluation chunk (seconds; None: no limit)."""

DEFAULT_RETRIES = 2
DEFAULT_TIMEOUT_S = 600.0
