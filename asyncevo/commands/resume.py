"""``asyncevo resume RUN [--executor ...] [--workers K]``: finish an interrupted run."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", type=Path, metavar="RUN", help="run directory to finish")
    p.add_argument("--executor", choices=("inline", "process", "ray"), default="process", help="where new evaluations run (default process)")
    p.add_argument("--workers", type=int, default=None, metavar="K", help="worker processes (default: one per core)")
    p.add_argument("--quiet", action="store_true", help="no progress display")


def run(args: argparse.Namespace) -> int:
    from asyncevo.errors import UserError
    from asyncevo.progress import ProgressLine
    from asyncevo.runner import resume

    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers {args.workers}: need at least one worker")
    counts = resume(args.run_dir, executor=args.executor, workers=args.workers, progress=None if args.quiet else ProgressLine("resume: "))
    if counts.get("already_complete"):
        print(f"{args.run_dir} is already complete; nothing to do")
        return 0
    dropped = counts.get("dropped_segments") or []
    note = f", dropped torn segment(s) {', '.join(dropped)}" if dropped else ""
    print(f"run complete: {args.run_dir}  ({counts['replayed']} evaluations replayed from records, {counts['evaluations']} in all{note})")
    return 0
