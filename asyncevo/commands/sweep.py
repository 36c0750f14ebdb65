"""``asyncevo sweep SWEEP.toml --out DIR [--jobs J] [--set k=v] [--grid k=a,b] [--seeds 1-5] [--dry-run]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from asyncevo.errors import UserError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("sweep", type=Path, metavar="SWEEP.toml", help="sweep definition (base scenario, grid, seeds); its relative base is resolved against it")
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="sweep directory (one run directory per point); needed to run")
    p.add_argument("--jobs", type=int, default=1, metavar="J", help="runs in parallel, each in its own process (default 1)")
    p.add_argument("--executor", choices=("local", "ray"), default="local", help="local: J processes here; ray: every run a Ray task")
    p.add_argument("--ray-address", default=None, metavar="auto|HOST:PORT", help="with --executor ray: join this cluster (default: a local Ray)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="fix a config key for every run, e.g. --set stop.robots=50 (repeatable; added to the file's [set])")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=A,B,C",
                   help="a grid axis, e.g. --grid evolution.n_sync=1,5,25 (repeatable; replaces the file's axis of that key)")
    p.add_argument("--seeds", default=None, metavar="1-5|1,3,7", help="replicate seeds, replacing the file's")
    p.add_argument("--replicates", type=int, default=None, metavar="K", help="replicate seeds 1..K, replacing the file's")
    p.add_argument("--list", action="store_true", help="list the points and exit")
    p.add_argument("--dry-run", action="store_true", help="print the grid, the number of runs and the estimated CPU and real time for --jobs J; run nothing")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors (no progress lines, no summary lines; the files are written as usual)")
    p.add_argument("--progress-every", type=float, default=None, metavar="S",
                   help="real seconds between live progress lines at most (default 15; a line only when something changed)")


def load(args: argparse.Namespace):
    """The sweep the file and the options describe."""
    from asyncevo.sweep import Sweep
    from asyncevo.sweep_overrides import override_sweep

    return override_sweep(Sweep.from_toml(args.sweep), sets=args.sets, grid=args.grid, seeds=args.seeds, replicates=args.replicates)


def run(args: argparse.Namespace) -> int:
    if args.jobs < 1:
        raise UserError(f"--jobs {args.jobs}: need at least one job")
    sweep = load(args)
    points = sweep.points()  # every point validated before anything runs
    if args.list or args.dry_run:  # the design warnings belong to planning too (a run prints them once it may start)
        from asyncevo.design import print_warnings

        print_warnings(points, "sweep")
    if args.list:
        for point in points:
            print(point.name)
        return 0
    if args.dry_run:
        from asyncevo.sweep_plan import dry_run_text

        print(dry_run_text(args.sweep, sweep, args.jobs, args.out))
        return 0
    if args.out is None:
        raise UserError("--out DIR is needed to run a sweep (or give --dry-run or --list)")
    if args.ray_address and args.executor != "ray":
        raise UserError("--ray-address needs --executor ray")
    if args.progress_every is not None and not args.progress_every >= 0:
        raise UserError(f"--progress-every {args.progress_every:g}: give a number of seconds, 0 or more")
    sweep.run(args.out, jobs=args.jobs, executor=args.executor, ray_address=args.ray_address, progress=not args.quiet,
              progress_every_s=args.progress_every)  # writes the summary and the answer table
    return 0
