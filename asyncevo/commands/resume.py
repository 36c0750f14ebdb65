"""``asyncevo resume RUN [--executor ...] [--workers K]``: finish an interrupted run."""

from __future__ import annotations

import argparse
from pathlib import Path

from asyncevo.commands.executor_args import add_executor_arguments, executor_spec


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", type=Path, metavar="RUN", help="run directory to finish")
    add_executor_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no progress display")


def run(args: argparse.Namespace) -> int:
    from asyncevo.progress import run_progress
    from asyncevo.runner import resume

    from asyncevo.record.rundir import RunDir

    config = RunDir(args.run_dir).config
    spec = executor_spec(args, config.task.evaluator)
    counts = resume(args.run_dir, executor=spec, progress=None if args.quiet else run_progress(config, spec.parallelism(), "resume: "))
    if counts.get("already_complete"):
        for problem in counts.get("repaired", []):
            print(f"{args.run_dir}: {problem}; rewritten from its segments")
        print(f"{args.run_dir} is already complete; nothing to do")
        return 0
    dropped = counts.get("dropped_segments") or []
    note = f", dropped torn segment(s) {', '.join(dropped)}" if dropped else ""
    print(f"run complete: {args.run_dir}  ({counts['replayed']} evaluations replayed from records, {counts['evaluations']} in all{note})")
    return 0
