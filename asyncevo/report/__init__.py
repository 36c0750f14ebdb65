"""Reports: metrics over the run directory's records, plotly figures, self-contained HTML pages.

- :func:`write_run_report` writes the report of one run (default ``RUN/report.html``);
- :func:`write_report` decides from what it is given: one run directory, several run directories
  (grouped into variants by the config keys they differ in), or a sweep directory;
- :func:`answer` gives the study's answer table of several runs or a sweep (which N reaches each
  target soonest on each M; :mod:`asyncevo.report.study`);
- :func:`write_figures` writes every figure and table as paper-ready files (``asyncevo figures``);
- :mod:`asyncevo.report.metrics` holds the study's metrics as pure functions over polars frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import polars as pl

from asyncevo.report.build import write_report, write_run_report
from asyncevo.report.export import write_figures


def answer(paths: str | Path | Sequence[str | Path], targets: Sequence[float] | None = None) -> pl.DataFrame:
    """The answer table (:func:`asyncevo.report.study.answer_table`, both signals) of a sweep
    directory or several run directories; ``targets`` None: the sweep's, else the default rule."""
    from asyncevo.errors import UserError
    from asyncevo.report.answer_section import answer_of
    from asyncevo.report.collect import collect
    from asyncevo.report.inputs import classify

    kind, runs, sweep = classify([paths] if isinstance(paths, (str, Path)) else list(paths))
    if kind == "run":
        raise UserError("one run has no N to compare: give a sweep directory or several run directories")
    from asyncevo.report.study import parse_targets

    chosen = parse_targets(targets) if targets is not None else (sweep.targets if sweep is not None else None)
    table = answer_of(collect(runs, sweep), chosen).table
    if table.height == 0:  # an empty frame is no answer: say why instead of returning one
        raise UserError("no answer table: no target given, and no run's pool rose above the best start-up pool "
                        "(the default targets' rule); give targets, e.g. answer_table([0.2, 0.3])")
    return table


__all__ = ["answer", "write_figures", "write_report", "write_run_report"]
