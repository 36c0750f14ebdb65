"""``asyncevo figures RUN_OR_SWEEP --out DIR [--format pdf,svg,png] [--targets F1,F2]``: paper-ready files."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Write every figure and table of a run directory, several run directories or a sweep directory as "
        "paper-ready files: figures/<name>.pdf|svg|png (drawn by kaleido in a headless Chromium: set size and fonts, "
        "no toolbar, PDF and SVG vector), tables/<name>.csv and .md, the interactive report.html and index.md (every "
        "figure with its caption). For a sweep also the answer table (which N reaches each target soonest on each M)."
    )
    p.add_argument("dirs", nargs="+", type=Path, metavar="DIR", help="a run directory, several run directories, or one sweep directory")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder to write into (created)")
    p.add_argument("--format", default="pdf,png", metavar="pdf,svg,png", help="figure formats, comma-separated (default pdf,png)")
    p.add_argument("--targets", default=None, metavar="F1,F2",
                   help="fitness targets of the time-to-target answer, e.g. 0.2,0.3 (default: the sweep file's, else derived from the data)")


def run(args: argparse.Namespace) -> int:
    from asyncevo.report.export import parse_formats, write_figures
    from asyncevo.report.study import parse_targets
    from asyncevo.runner import check_output_outside_runs

    check_output_outside_runs(args.out)
    formats = parse_formats(args.format)
    targets = parse_targets(args.targets)
    done = write_figures(list(args.dirs), args.out, formats, targets)
    from asyncevo.design import print_warnings

    print_warnings(done["warnings"], "figures")
    print(f"{len(done['figures'])} figure files and {len(done['tables'])} table files written to {args.out} "
          f"(index: {args.out / 'index.md'}, page: {done['page']})")
    return 0
