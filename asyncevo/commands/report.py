"""``asyncevo report DIR [DIR ...] [--out report.html]``: one self-contained interactive HTML report."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Write one self-contained HTML report (plotly.js embedded, works offline). Given one run directory: its "
        "evolution curves, Gantt chart of the virtual cores, learner growth, top robots' trajectories and bodies, "
        "config and manifest. Given several run directories: the runs grouped into variants by the config keys they "
        "differ in, with replicate bands, box plots and Mann-Whitney tests. Given a sweep directory (with "
        "summary.parquet): the same per variant, plus N x M heatmaps when the sweep varies both."
    )
    p.add_argument("dirs", nargs="+", type=Path, metavar="DIR", help="a run directory, several run directories, or one sweep directory")
    p.add_argument("--out", type=Path, default=None, metavar="FILE.html",
                   help="report to write (default: RUN/report.html or SWEEP/report.html; ./report.html for several runs)")
    p.add_argument("--targets", default=None, metavar="F1,F2",
                   help="fitness targets of the time-to-target answer, e.g. 0.2,0.3 (default: the sweep file's targets, else derived from the data: "
                        "halfway from the start-up pool to L, and L, L the lowest group median of the final pool mean fitness; docs/reading-a-study.md)")


def run(args: argparse.Namespace) -> int:
    from asyncevo.report import write_report
    from asyncevo.report.study import parse_targets

    targets = parse_targets(args.targets)
    out, kind = write_report(list(args.dirs), args.out, targets)
    from asyncevo.design import print_warnings
    from asyncevo.report.answer_section import study_warnings
    from asyncevo.report.inputs import classify

    print_warnings(study_warnings(classify(list(args.dirs))[1]), "report")
    size = out.stat().st_size / 1e6
    what = {"run": "run", "runs": f"{len(args.dirs)} runs", "sweep": "sweep"}[kind]
    print(f"report of the {what} written: {out} ({size:.1f} MB); open it in a browser (works offline)")
    return 0
