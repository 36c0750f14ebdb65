"""Paper-ready files of every figure and table of a run or a sweep (``asyncevo figures``).

Figures are exported by kaleido (v1), which drives a headless Chromium over the DevTools protocol: it
finds the browser through choreographer, which takes ``$BROWSER_PATH`` or else looks for ``chromium``,
``google-chrome``... on PATH; :func:`browser_path` sets ``BROWSER_PATH`` to the same browser the
report's own tests use (``$ASYNCEVO_CHROMIUM`` or the first usual name on PATH, e.g. Debian's
``/usr/bin/chromium``). choreographer starts it headless and, unless asked for a sandbox, with
``--no-sandbox`` (needed as root). MathJax is switched off and plotly.js comes from the installed
plotly package, so nothing is fetched.

Every figure is written at a set size (:data:`WIDTH` CSS pixels wide, its report height; PDF and SVG
are vector, 1 px = 1/96 in; PNG at :data:`PNG_SCALE` x) in a plain font, without the interactive
toolbar; WebGL traces become SVG ones so that PDF and SVG stay vector (3D scenes are drawn as images).
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import plotly.graph_objects as go
import polars as pl

from asyncevo.errors import UserError
from asyncevo.report.browser import find_chromium
from asyncevo.report.figures import ReportFigure

FORMATS = ("pdf", "svg", "png")
WIDTH = 1000  # CSS pixels
PNG_SCALE = 2
FONT = dict(family="Arial, Helvetica, Liberation Sans, sans-serif", size=14, color="#111")
EXPORT_TIMEOUT_S = 600.0  # per figure, for a slow software-rendered browser


def parse_formats(text: str | Sequence[str]) -> list[str]:
    """``"pdf,png"`` as a list of known formats (a one-line UserError otherwise)."""
    items = text.split(",") if isinstance(text, str) else text
    if not isinstance(items, (list, tuple)) or not all(isinstance(p, str) for p in items):
        raise UserError(f"--format {text!r}: give format names, e.g. formats=['pdf', 'png'] (or --format pdf,png)")
    parts = [p.strip().lower().lstrip(".") for p in items if p.strip()]
    bad = [p for p in parts if p not in FORMATS]
    if bad or not parts:
        raise UserError(f"--format {text!r}: choose from {', '.join(FORMATS)} (comma-separated, e.g. --format pdf,png)")
    return list(dict.fromkeys(parts))


def browser_path() -> str:
    """The Chromium kaleido should drive (``$BROWSER_PATH`` is set to it); a UserError when none."""
    found = os.environ.get("BROWSER_PATH") or find_chromium()
    if not found:
        raise UserError("no Chromium found to draw the figures: install it (Debian: apt-get install chromium) or set ASYNCEVO_CHROMIUM=/path/to/chromium")
    os.environ["BROWSER_PATH"] = found
    return found


def paper_figure(item: ReportFigure, width: int = WIDTH) -> go.Figure:
    """A copy of the figure for print: set size, plain font, WebGL traces as SVG ones."""
    spec = copy.deepcopy(item.fig.to_dict())
    for trace in spec["data"]:
        if trace.get("type") == "scattergl":
            trace["type"] = "scatter"
    fig = go.Figure(spec)
    fig.update_layout(width=width, height=item.height, font=FONT, dragmode=False)
    return fig


def export_figures(items: Sequence[ReportFigure], folder: Path, formats: Sequence[str]) -> list[Path]:
    """Write every figure in every format as ``folder/<key>.<format>``; returns the files written."""
    try:
        import kaleido
    except ImportError:
        raise UserError("figure export needs kaleido: pip install kaleido") from None
    browser_path()
    folder.mkdir(parents=True, exist_ok=True)
    jobs, written = [], []
    for item in items:
        fig = paper_figure(item)
        for fmt in formats:
            path = folder / f"{item.key}.{fmt}"
            opts = {"format": fmt, "width": fig.layout.width, "height": fig.layout.height, "scale": PNG_SCALE if fmt == "png" else 1}
            jobs.append({"fig": fig.to_dict(), "path": str(path), "opts": opts})
            written.append(path)
    try:
        kaleido.write_fig_from_object_sync(jobs, kopts={"mathjax": False, "timeout": EXPORT_TIMEOUT_S})
    except Exception as exc:  # kaleido raises its own error types (browser failed, figure failed)
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"figure export failed ({type(exc).__name__}: {first}); is Chromium working? try BROWSER_PATH=/usr/bin/chromium") from None
    missing = [p for p in written if not p.is_file() or p.stat().st_size == 0]
    if missing:
        raise UserError(f"figure export wrote no {missing[0].name}; is Chromium working? try BROWSER_PATH=/usr/bin/chromium")
    return written


def markdown_table(frame: pl.DataFrame, digits: int = 4) -> str:
    """A GitHub-flavoured markdown table of ``frame`` (floats to ``digits`` significant digits)."""

    def cell(v: Any) -> str:
        if isinstance(v, float):
            return ("not reached" if v > 0 else "-inf") if math.isinf(v) else "" if math.isnan(v) else f"{v:.{digits}g}"
        return "" if v is None else str(v)

    lines = ["| " + " | ".join(frame.columns) + " |", "|" + "---|" * frame.width]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.iter_rows()]
    return "\n".join(lines) + "\n"


def write_tables(tables: dict[str, pl.DataFrame], folder: Path) -> list[Path]:
    """Each table as ``folder/<name>.csv`` and ``.md`` (markdown); returns the files written."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, frame in tables.items():
        flat = frame.select([c for c in frame.columns if not isinstance(frame.schema[c], (pl.List, pl.Struct, pl.Binary))])
        flat.write_csv(folder / f"{name}.csv")
        (folder / f"{name}.md").write_text(markdown_table(flat), encoding="utf-8")
        out += [folder / f"{name}.csv", folder / f"{name}.md"]
    return out


_FIGURES_OF = "<!-- asyncevo figures of: "  # index.md's last line: the inputs a figures folder holds the figures of


def figures_marker(paths: Sequence[Path]) -> str:
    """The last line of the ``index.md`` of the figures of ``paths`` (naming them, resolved)."""
    return f"{_FIGURES_OF}{', '.join(str(Path(p).resolve()) for p in paths)} -->"


def check_figures_folder(out: Path, marker: str) -> None:
    """``out`` must be new, empty, or the figures folder of these very inputs (its ``index.md`` ends with
    ``marker``, naming them): figures written into someone's folder would replace its ``index.md`` and
    ``report.html``, and into another input's figures folder would leave its figures among the new ones."""
    if not out.is_dir() or not any(out.iterdir()):
        return
    index = out / "index.md"
    lines = index.read_text(encoding="utf-8", errors="replace").splitlines() if index.is_file() else []
    if lines and lines[-1] == marker:
        return
    what = (f"the figures of {lines[-1].removeprefix(_FIGURES_OF).removesuffix(' -->')}"
            if lines and lines[-1].startswith(_FIGURES_OF) else "files that are not these inputs' figures")
    raise UserError(f"--out {out} is not empty: it holds {what}; choose a new or empty folder (or remove it first)")


def figure_items(sections: Sequence[Any]) -> list[ReportFigure]:
    """The figures of a report's sections, in page order."""
    return [item for section in sections for item in section.items if isinstance(item, ReportFigure)]


def write_figures(paths: Path | Sequence[Path], out: Path, formats: Sequence[str] = ("pdf", "png"), targets: Sequence[float] | None = None) -> dict[str, Any]:
    """Every figure and table of a run directory, several run directories or a sweep directory into
    ``out``: ``out/figures/<key>.<format>``, ``out/tables/<name>.csv`` and ``.md``, ``out/report.html``
    (the interactive page) and ``out/index.md`` (each figure with its caption). Returns
    ``{"kind", "figures", "tables", "page", "warnings"}``."""
    from asyncevo.report.answer_section import answer_of, study_warnings
    from asyncevo.report.build import study_page
    from asyncevo.report.collect import collect
    from asyncevo.report.compare_report import test_pairs, variant_table
    from asyncevo.report.compare_figures import END_METRICS
    from asyncevo.report.html import write_page
    from asyncevo.report.inputs import classify, variant_order
    from asyncevo.report.run_report import run_sections, run_tables, run_title
    from asyncevo.report import statistics, study

    paths = [Path(paths)] if isinstance(paths, (str, Path)) else [Path(p) for p in paths]
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} exists and is not a directory; give a folder")
    formats = parse_formats(formats)
    kind, runs, sweep = classify(paths)
    warnings: list[str] = []
    if kind == "run":
        title, lines = run_title(runs[0])
        sections = run_sections(runs[0])
        tables = run_tables(runs[0])
        warnings = study_warnings(runs)
    else:
        data = collect(runs, sweep)
        chosen = list(targets) if targets is not None else (sweep.targets if sweep is not None else None)
        title, lines, sections = study_page(runs, sweep, paths, chosen, data=data)
        answer = answer_of(data, chosen)
        variants = variant_order(runs, sweep)
        pairs, _ = test_pairs(data, variants)
        tables = {"answer": answer.table, "time_to_target": answer.ttt, "time_to_target_groups": answer.groups,
                  "time_tests": study.time_tests(answer.ttt), "runs": data.per_run, "variants": variant_table(data.per_run, variants, data.levels),
                  "tests": statistics.pairwise_tests(data.per_run, list(END_METRICS), order=variants, pairs=pairs), "curves": data.curves}
        tables = {k: v for k, v in tables.items() if v.height}
        warnings = study_warnings(runs)
    items = figure_items(sections)
    marker = figures_marker(paths)
    check_figures_folder(out, marker)
    from asyncevo.record.disk import check_planned_files

    check_planned_files(out, [out / "figures" / f"{item.key}.{f}" for item in items for f in formats]
                        + [out / "tables" / f"{name}.{ext}" for name in tables for ext in ("csv", "md")]
                        + [out / "report.html", out / "index.md"])
    out.mkdir(parents=True, exist_ok=True)
    files = export_figures(items, out / "figures", formats)
    table_files = write_tables(tables, out / "tables")
    page = write_page(out / "report.html", title, lines, sections)
    index = [f"# {title}", "", *lines, "", *[f"- warning: {w}" for w in warnings], ""]
    index += [f"## Figure {i}: `{item.key}`\n\n{item.title.split('<br>')[0]}. {item.caption}\n\nFiles: " + ", ".join(f"figures/{item.key}.{f}" for f in formats) + "\n"
              for i, item in enumerate(items, start=1)]
    index += ["## Tables", "", *[f"- tables/{name}.csv (and .md)" for name in tables], "", marker]
    (out / "index.md").write_text("\n".join(index) + "\n", encoding="utf-8")
    return {"kind": kind, "figures": files, "tables": table_files, "page": page, "warnings": warnings}
