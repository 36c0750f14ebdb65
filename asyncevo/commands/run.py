"""``asyncevo run CONFIG.toml [--out DIR] [--seed S] [--set key=value ...] [--executor ...] [--workers K]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from asyncevo.commands.executor_args import add_executor_arguments, executor_spec
from asyncevo.config import load_config
from asyncevo.errors import UserError
from asyncevo.record.store import FLUSH_ROWS, FLUSH_SECONDS
from asyncevo.seeding import seed_problem


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", type=Path, metavar="CONFIG.toml", help="scenario to run")
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="run directory to create (default runs/<config name>-s<seed>)")
    p.add_argument("--seed", type=int, default=None, help="override the config's seed")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE", help="override a config key, e.g. --set cluster.cores=32 (repeatable)")
    add_executor_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--no-report", action="store_true", help="do not write RUN/report.html at the end")
    p.add_argument("--flush-rows", type=int, default=None, metavar="N", help=f"write the records as segments (a checkpoint) every N evaluations (default: about {FLUSH_SECONDS:g} s of the evaluator's evaluations, at most {FLUSH_ROWS})")


def run(args: argparse.Namespace) -> int:
    from asyncevo.progress import run_progress, vtime
    from asyncevo.runner import run as run_study

    if args.seed is not None and (problem := seed_problem(args.seed)) is not None:
        raise UserError(f"--seed {args.seed}: {problem}")
    config = load_config(args.config, sets=args.sets, seed=args.seed)
    spec = executor_spec(args, config.task.evaluator)
    out = args.out or Path("runs") / f"{args.config.stem}-s{config.seed}"
    progress = None if args.quiet else run_progress(config, spec.parallelism())
    if args.flush_rows is not None and args.flush_rows < 1:
        raise UserError(f"--flush-rows {args.flush_rows}: must be at least 1")

    counts = run_study(config, out, executor=spec, progress=progress, flush_rows=args.flush_rows)
    if counts.get("already_complete"):
        for problem in counts.get("repaired", []):
            print(f"{out}: {problem}; rewritten from its segments")
        print(f"{out} already holds this run, complete; nothing to do")
        return 0
    print(
        f"run complete: {out}  ({counts['robots_finished']} robots, {counts['evaluations']} evaluations, "
        f"virtual makespan {vtime(counts['virtual_makespan_s'])} on {config.cluster.cores} cores, "
        f"mean core utilisation {counts['mean_core_utilisation']:.1%})"
    )
    from asyncevo.design import print_warnings

    print_warnings(config, "run")  # after the run (bad input stays a one-line error), beside its summary
    if not args.no_report:
        from asyncevo.report import write_run_report

        print(f"report: {write_run_report(out)}")
    return 0
