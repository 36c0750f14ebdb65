"""The report's figures as files: one interactive HTML file per figure, sharing one ``plotly.min.js``.

This is the figure export :meth:`asyncevo.results.Run.figures` and :meth:`asyncevo.results.Study.figures`
call (one line each); a paper-figure exporter (``asyncevo figures``) can take its place there.
"""

from __future__ import annotations

from pathlib import Path

from asyncevo.errors import UserError
from asyncevo.report.figures import ReportFigure
from asyncevo.report.html import Section
from asyncevo.report.inputs import Run


def write_figure_files(sections: list[Section], out_dir: Path) -> list[Path]:
    """Write every figure of ``sections`` as ``out_dir/<key>.html`` (plotly.js once, as a file beside
    them; the pages work offline); returns the paths in report order."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"{out_dir} exists and is not a directory; give a directory for the figures")
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for section in sections:
        for item in section.items:
            if isinstance(item, ReportFigure):
                path = out_dir / f"{item.key}.html"
                item.fig.write_html(path, include_plotlyjs="directory", full_html=True)
                paths.append(path)
    return paths


def run_figure_files(run: Run, out_dir: Path) -> list[Path]:
    """Every figure of ``run``'s report, one HTML file each, in ``out_dir``."""
    from asyncevo.report.run_report import run_sections

    return write_figure_files(run_sections(run), out_dir)


def study_figure_files(sweep_dir: Path, out_dir: Path) -> list[Path]:
    """Every figure of the sweep report of ``sweep_dir``, one HTML file each, in ``out_dir``."""
    from asyncevo.report.compare_report import compare_sections
    from asyncevo.report.inputs import load_sweep, variant_order

    sweep = load_sweep(sweep_dir)
    return write_figure_files(compare_sections(sweep.runs, variant_order(sweep.runs, sweep), sweep), out_dir)
