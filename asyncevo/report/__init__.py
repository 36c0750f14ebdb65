"""Reports: metrics over the run directory's records, plotly figures, self-contained HTML pages.

- :func:`write_run_report` writes the report of one run (default ``RUN/report.html``);
- :func:`write_report` decides from what it is given: one run directory, several run directories
  (grouped into variants by the config keys they differ in), or a sweep directory;
- :mod:`asyncevo.report.metrics` holds the study's metrics as pure functions over polars frames.
"""

from asyncevo.report.build import write_report, write_run_report

__all__ = ["write_report", "write_run_report"]
