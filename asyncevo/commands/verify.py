"""``asyncevo verify RUN [--recompute N|all]``: re-run a run from its config with results from its
records and check every record (:mod:`asyncevo.verify`). ``asyncevo verify RUN`` is its old name."""

from __future__ import annotations

import argparse
from pathlib import Path

from asyncevo.errors import UserError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", type=Path, metavar="RUN", help="a complete run directory")
    p.add_argument("--recompute", default="32", metavar="N|all",
                   help="evaluate this many recorded results again (dropped ones first), or all (default 32)")


def _recompute(text: str) -> int | None:
    if text.strip().lower() == "all":
        return None
    if not text.strip().isdigit():
        raise UserError(f"--recompute {text}: give a number of evaluations (0 or more) or all")
    return int(text)


def run(args: argparse.Namespace) -> int:
    from asyncevo.verify import verify

    report = verify(args.run_dir, recompute=_recompute(args.recompute))
    rows = ", ".join(f"{n} {t}" for t, n in report.checked.items())
    if report.ok:
        print(f"verified: {args.run_dir} replays to identical records ({rows}); its segments ({report.segments} rows) "
              f"consolidate to its tables; every record is self-consistent")
        print(f"  {report.recomputed} results evaluated again and identical ({report.recomputed_dropped} of them dropped evaluations); "
              f"{report.not_recomputed} results checked for consistency only, not recomputed"
              + (" (--recompute all evaluates every one)" if report.not_recomputed else ""))
        return 0
    print(f"NOT verified: {args.run_dir} does not replay to its records:")
    for problem in report.problems:
        print(f"  - {problem}")
    return 1
