"""``asyncevo bench [NAME ...] [--json FILE] [--quick]``: print a table of figures, write them as JSON
(one object per benchmark, plus ``machine``: CPU, cores, load, Python, version and commit)."""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

from asyncevo import benchmarks
from asyncevo.errors import UserError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("names", nargs="*", metavar="NAME", help=f"benchmarks to run (default: all of {', '.join(benchmarks.names())})")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the figures to FILE as JSON")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (for smoke tests; figures are noisier)")
    p.add_argument("--list", action="store_true", help="list the benchmarks and exit")


def machine() -> dict[str, Any]:
    """Where the figures come from: CPU model, cores, load, Python, asyncevo version and git commit."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=Path(__file__).resolve().parent,
                                capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    from asyncevo import __version__

    return {"cpu": cpu, "cores": os.cpu_count(), "load_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
            "python": platform.python_version(), "asyncevo": __version__, "commit": commit or "unknown"}


def run(args: argparse.Namespace) -> int:
    if args.list:
        for name, (_, text) in benchmarks.REGISTRY.items():
            print(f"{name:12s} {text}")
        return 0
    names = args.names or benchmarks.names()
    unknown = [n for n in names if n not in benchmarks.REGISTRY]
    if unknown:
        raise UserError(f"unknown benchmark {', '.join(unknown)}; choose from {', '.join(benchmarks.names())}")
    if args.json is not None and args.json.parent and not args.json.parent.exists():
        raise UserError(f"cannot write {args.json}: directory {args.json.parent} does not exist")
    results: dict[str, Any] = {}
    where = machine()
    for name in names:
        t0 = time.perf_counter()
        try:
            figures = benchmarks.get(name)(args.quick)
        except UserError as exc:
            if args.names:
                raise
            print(f"{name}: skipped ({exc})", flush=True)  # e.g. an optional extra is not installed
            continue
        results[name] = {k: float(v) for k, v in figures.items()}
        spent = time.perf_counter() - t0
        for fig, value in results[name].items():
            print(f"{name + '.' + fig:40s} {value:14.6g}")
        print(f"{'(' + name + ' took':40s} {spent:13.1f}s)", flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps({**results, "machine": where}, indent=2, sort_keys=True) + "\n")
        print(f"figures written to {args.json}")
    return 0
