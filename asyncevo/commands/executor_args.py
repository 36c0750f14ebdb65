"""Command-line options shared by the commands that evaluate: where and how evaluations really run."""

from __future__ import annotations

import argparse
import math

from asyncevo.executors import DEFAULT_RETRIES, DEFAULT_TIMEOUT_S, EXECUTORS
from asyncevo.errors import UserError
from asyncevo.executor_choice import DEFAULT_EXECUTOR, resolve_executor


def add_executor_arguments(p: argparse.ArgumentParser, default: str = DEFAULT_EXECUTOR) -> None:
    p.add_argument("--executor", choices=(DEFAULT_EXECUTOR, *EXECUTORS), default=default,
                   help=f"where evaluations run (default {default}: process for pybullet, inline for the kinematic model)")
    p.add_argument("--workers", type=int, default=None, metavar="K", help="worker processes or Ray actors (default: one per CPU of this machine)")
    p.add_argument("--retries", type=int, default=DEFAULT_RETRIES, metavar="R", help=f"retries of an evaluation whose worker raised, died or hung (default {DEFAULT_RETRIES})")
    p.add_argument("--eval-timeout", type=str, default=str(DEFAULT_TIMEOUT_S), metavar="S|none",
                   help=f"real-time limit of one evaluation chunk, seconds (default {DEFAULT_TIMEOUT_S:g}; none or 0 = no limit)")
    p.add_argument("--ray-address", default=None, metavar="auto|HOST:PORT", help="join this Ray cluster (default: start a local Ray)")


def executor_spec(args: argparse.Namespace, evaluator: str = "pybullet"):
    """The ExecutorSpec the options describe (validated; ``auto`` resolved for ``evaluator``)."""
    from asyncevo.runner import ExecutorSpec

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers {args.workers}: need at least one worker")
    if args.retries < 0:
        raise UserError(f"--retries {args.retries}: must be >= 0")
    timeout = eval_timeout(args.eval_timeout)
    if args.ray_address and args.executor != "ray":
        raise UserError("--ray-address needs --executor ray")
    if args.executor == "ray":
        from asyncevo.executors.ray_actors import import_ray

        import_ray()
    return ExecutorSpec(resolve_executor(args.executor, evaluator, args.workers), args.workers, args.retries, timeout, args.ray_address)


MAX_TIMEOUT_S = 7 * 86_400.0  # a week: past that a limit is no limit, and the pool's clock arithmetic stays finite


def eval_timeout(text: str) -> float | None:
    """``--eval-timeout``: seconds (a finite number, 0 < S <= a week), or ``none`` / ``0`` for no limit."""
    if text.strip().lower() == "none":
        return None
    try:
        value = float(text)
    except ValueError:
        raise UserError(f"--eval-timeout {text}: give seconds (a number) or none") from None
    if not math.isfinite(value) or value < 0 or value > MAX_TIMEOUT_S:
        raise UserError(f"--eval-timeout {text}: must be a finite number of seconds between 0 and {MAX_TIMEOUT_S:g} (0 or none = no limit)")
    return value or None
