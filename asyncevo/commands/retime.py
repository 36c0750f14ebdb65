"""``asyncevo retime``: re-time a run on other clusters, or analyse an external schedule trace.

    asyncevo retime RUN --cores M [M ...] [--dispatch fifo|lifo|random|shortest_first] --out DIR
    asyncevo retime --import-times FILE.csv [--out DIR]

``asyncevo replay`` (the old name of ``retime`` and ``verify``) is this command with ``--verify`` too:
``asyncevo verify RUN`` is ``asyncevo verify RUN`` (:mod:`asyncevo.commands.verify`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from asyncevo.engine.queue import DISPATCH_ORDERS
from asyncevo.errors import UserError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", type=Path, nargs="?", metavar="RUN", help="a complete run directory")
    p.add_argument("--verify", action="store_true", help="the same as asyncevo verify RUN (kept for the old asyncevo replay)")
    p.add_argument("--recompute", default="32", metavar="N|all", help="with --verify: as asyncevo verify --recompute")
    p.add_argument("--cores", type=int, nargs="+", metavar="M", help="re-time the run's work on these core counts")
    p.add_argument("--dispatch", choices=tuple(DISPATCH_ORDERS), default=None, help="dispatch order for re-timing (default: the run's)")
    p.add_argument("--import-times", type=Path, metavar="FILE.csv", help="analyse a trace eval,id,start_us,end_us (id = worker)")
    p.add_argument("--out", type=Path, metavar="DIR", help="where schedules and the summary are written")


def run(args: argparse.Namespace) -> int:
    modes = sum(bool(x) for x in (args.verify, args.cores, args.import_times))
    if modes != 1:
        raise UserError("give exactly one of --verify, --cores M [M ...] or --import-times FILE.csv")
    if args.import_times:
        return _import(args)
    if args.run_dir is None:
        raise UserError("name the run directory: asyncevo retime RUN --cores M ... (or asyncevo verify RUN)")
    if args.verify:
        from asyncevo.commands.verify import run as verify_run

        return verify_run(args)
    return _retime(args)


def _out_dir(path: Path | None) -> Path | None:
    if path is None:
        return None
    from asyncevo.runner import check_output_outside_runs

    check_output_outside_runs(path)
    if path.exists() and not path.is_dir():
        raise UserError(f"--out {path} exists and is not a directory")
    if path.exists() and (path / "summary.json").exists():
        raise UserError(f"--out {path} already holds a re-timing summary; choose another directory")
    return path


def _check_cores(cores: list[int]) -> None:
    """A UserError for a core count a run could not have: each is checked as ``cluster.cores`` is."""
    from asyncevo.config import ClusterConfig
    from asyncevo.settings import keys

    check = keys(ClusterConfig)["cores"].metadata["check"]
    for m in cores:
        problem = check(m)
        if problem:
            raise UserError(f"--cores {m}: {problem} (as cluster.cores)")


def _retime(args: argparse.Namespace) -> int:
    from asyncevo.retime import retime_run, schedule_outputs

    if any(m < 1 for m in args.cores):
        raise UserError(f"--cores {' '.join(map(str, args.cores))}: every core count must be >= 1")
    _check_cores(args.cores)
    if args.out is None:
        raise UserError("re-timing writes schedules: give --out DIR")
    out = _out_dir(args.out)
    schedules, info = retime_run(args.run_dir, args.cores, args.dispatch)
    config = info["config"]
    if info["synchronous"]:
        kind = "synchronous"
    elif config.n_sync == config.evolution.pool_size:
        kind = f"timing-dependent (N = P = {config.n_sync} under the reference's update sequence)"
    else:
        kind = f"asynchronous (N = {config.n_sync} < P = {config.evolution.pool_size})"
    print(f"re-timing {args.run_dir}: {kind} run recorded on {config.cluster.cores} cores ({config.cluster.dispatch}), "
          f"recorded makespan {info['recorded_makespan_s']:.1f} s")
    if info["synchronous"]:
        print("note: the run is synchronous, so its outcome does not depend on timing: these schedules are exact.")
    else:
        print("note: the run's outcome depends on timing: re-timing keeps the recorded work fixed; on another cluster the real run would differ.")
    print(f"{'cores':>7} {'dispatch':>8} {'makespan_s':>12} {'utilisation':>11} {'mean_wait_s':>11} {'max_wait_s':>10}")
    summary = []
    for s in schedules:
        print(f"{s.cores:>7} {s.dispatch:>8} {s.makespan_s:>12.1f} {s.utilisation:>11.1%} {s.mean_wait_s:>11.2f} {s.max_wait_s:>10.2f}")
        summary.append(s.summary())
        schedule_outputs(out, f"{s.cores}_{s.dispatch}", s.jobs, s.cores)
    (out / "summary.json").write_text(json.dumps({"run": str(args.run_dir), "synchronous": info["synchronous"], "recorded_makespan_s": info["recorded_makespan_s"], "schedules": summary}, indent=2) + "\n")
    print(f"schedules written to {out}")
    return 0


def _import(args: argparse.Namespace) -> int:
    from asyncevo.retime import import_times, schedule_outputs

    if args.run_dir is not None:
        raise UserError("--import-times analyses a trace file; do not also name a run directory")
    out = _out_dir(args.out)
    a = import_times(args.import_times)
    print(f"trace {args.import_times}: {a.jobs.height} evaluations on {a.cores} workers")
    print(f"  makespan {a.makespan_s:.2f} s, mean utilisation {a.utilisation:.1%}, mean idle gap between evaluations {a.idle_gap_mean_s:.3f} s")
    print(f"  durations: median {float(sorted(a.durations_s)[len(a.durations_s) // 2]):.3f} s; lognormal fit mean {a.lognormal_mean_s:.3f} s, sigma {a.lognormal_sigma:.3f} (KS {a.ks_statistic:.3f})")
    print(f"  as a cost model: --set cost.model=lognormal --set cost.lognormal.mean_s={a.lognormal_mean_s:.6g} --set cost.lognormal.sigma={a.lognormal_sigma:.6g}")
    print(f"  or use the durations themselves: --set cost.model=trace --set cost.trace.path={args.import_times}")
    if out is not None:
        schedule_outputs(out, "trace", a.jobs, a.cores)
        (out / "summary.json").write_text(json.dumps({
            "trace": str(args.import_times), "evaluations": a.jobs.height, "workers": a.cores, "makespan_s": a.makespan_s,
            "mean_utilisation": a.utilisation, "lognormal_mean_s": a.lognormal_mean_s, "lognormal_sigma": a.lognormal_sigma,
            "ks_statistic": a.ks_statistic,
        }, indent=2) + "\n")
        print(f"schedule written to {out}")
    return 0
