"""``asyncevo sweep SWEEP.toml --out DIR [--jobs J]``: run a grid of scenarios over replicate seeds."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("sweep", type=Path, metavar="SWEEP.toml", help="sweep definition (base scenario, grid, seeds)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="sweep directory (one run directory per point)")
    p.add_argument("--jobs", type=int, default=1, metavar="J", help="runs in parallel, each in its own process (default 1)")
    p.add_argument("--executor", choices=("local", "ray"), default="local", help="local: J processes here; ray: every run a Ray task")
    p.add_argument("--ray-address", default=None, metavar="auto|HOST:PORT", help="with --executor ray: join this cluster (default: a local Ray)")
    p.add_argument("--list", action="store_true", help="list the points and exit")


def run(args: argparse.Namespace) -> int:
    from asyncevo.sweep import Sweep

    sweep = Sweep.from_toml(args.sweep)
    from asyncevo.design import points_warnings

    for warning in points_warnings(sweep.points()):
        print(f"asyncevo sweep: warning: {warning}", file=sys.stderr)
    if args.list:
        for point in sweep.points():
            print(point.name)
        return 0
    if args.ray_address and args.executor != "ray":
        from asyncevo.errors import UserError

        raise UserError("--ray-address needs --executor ray")
    sweep.run(args.out, jobs=args.jobs, executor=args.executor, ray_address=args.ray_address)
    from asyncevo.report.answer_section import answer_of
    from asyncevo.report.build import write_answer
    from asyncevo.report.collect import collect
    from asyncevo.report.inputs import load_sweep

    loaded = load_sweep(args.out)
    written = write_answer(answer_of(collect(loaded.runs, loaded), loaded.targets), args.out)
    if written:
        print(f"answer table (which N reaches each target soonest, per M) written to {written[1]}; asyncevo report {args.out} draws it")
    return 0
