"""Rebuild the study's figures and tables from a sweep directory (or several run directories).

    python analysis/study_figures.py SWEEP_DIR --out DIR [--png] [--baseline sgo]

Written on top of :mod:`asyncevo.report` (the same metrics and figure builders as ``asyncevo report``),
for the published design of five variants (sgo, ago, sgw, agw, anw) x replicates
(``scenarios/sweeps/paper_variants.toml``) and for the N x M grid (``scenarios/sweeps/n_by_cores.toml``).
It writes into DIR:

- ``study.html``: every figure and table in one self-contained page (works offline);
- ``figures/<name>.json``: each figure as plotly JSON (``plotly.io.read_json`` reads it back), and with
  ``--png`` also ``figures/<name>.png``, drawn by headless chromium (no other dependency);
- ``tables/runs.csv``: one row per run (end-point metrics, utilisation, waiting, bias, time to levels);
- ``tables/variants.csv`` and ``tables/variants.md``: per variant, median and inter-quartile range;
- ``tables/tests.csv`` and ``tables/tests.md``: Mann-Whitney U tests between variants with A12 and
  rank-biserial effect sizes (Holm-adjusted p within each metric); all pairs, or each variant against
  ``--baseline``;
- ``tables/curves.csv``: the parents' pool after every update of every run (fitness, morphological
  variance), for replotting elsewhere.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import plotly.io as pio
import polars as pl

from asyncevo.errors import UserError
from asyncevo.report import statistics
from asyncevo.report.compare_figures import END_METRICS
from asyncevo.report.compare_report import collect, compare_sections, variant_table
from asyncevo.report.figures import ReportFigure
from asyncevo.report.html import write_page
from asyncevo.report.inputs import classify, variant_order


def markdown_table(frame: pl.DataFrame, digits: int = 4) -> str:
    """A GitHub-flavoured markdown table of ``frame`` (floats to ``digits`` significant digits)."""

    def cell(v: object) -> str:
        if isinstance(v, float):
            return "inf" if math.isinf(v) else "" if math.isnan(v) else f"{v:.{digits}g}"
        return "" if v is None else str(v)

    lines = ["| " + " | ".join(frame.columns) + " |", "|" + "---|" * frame.width]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.iter_rows()]
    return "\n".join(lines) + "\n"


def write_pngs(page: Path, keys: list[str], folder: Path) -> None:
    """Screenshots of each figure of ``page`` (headless chromium) as ``folder/<key>.png``."""
    from asyncevo.report.browser import Browser

    with Browser(extra_flags=("--enable-unsafe-swiftshader",)) as browser:
        tab = browser.open(page.resolve().as_uri(), width=1280, height=900)
        tab.wait_for("window.asyncevoReport && window.asyncevoReport.ready", timeout=600)
        browser.pump(0.5)
        for key in keys:
            rect = tab.evaluate(f"(() => {{ const r = document.getElementById('figure-{key}').getBoundingClientRect();"
                                " return {x: r.left + window.scrollX, y: r.top + window.scrollY, width: r.width, height: r.height}; })()")
            tab.screenshot(folder / f"{key}.png", clip=rect)


def study(paths: list[Path], out: Path, png: bool = False, baseline: str | None = None) -> dict[str, object]:
    """Build everything into ``out``; returns what was written (for the caller to print)."""
    kind, runs, sweep = classify(paths)
    if kind == "run":
        raise UserError("give a sweep directory or several run directories: one run has no variants to compare")
    variants = variant_order(runs, sweep)
    if baseline is not None and baseline not in variants:
        raise UserError(f"--baseline {baseline}: not a variant; the variants are {', '.join(variants)}")
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "tables").mkdir(parents=True, exist_ok=True)
    data = collect(runs, sweep)
    data.per_run.write_csv(out / "tables" / "runs.csv")
    data.curves.write_csv(out / "tables" / "curves.csv")
    table = variant_table(data.per_run, variants, data.levels)
    table.write_csv(out / "tables" / "variants.csv")
    (out / "tables" / "variants.md").write_text(markdown_table(table), encoding="utf-8")
    tests = statistics.pairwise_tests(data.per_run, list(END_METRICS), baseline=baseline, order=variants)
    tests.write_csv(out / "tables" / "tests.csv")
    (out / "tables" / "tests.md").write_text(markdown_table(tests), encoding="utf-8")
    sections = compare_sections(runs, variants, sweep, data=data)
    keys = []
    for section in sections:
        for item in section.items:
            if isinstance(item, ReportFigure):
                (out / "figures" / f"{item.key}.json").write_text(pio.to_json(item.fig, validate=False), encoding="utf-8")
                keys.append(item.key)
    source = sweep.path.resolve() if sweep is not None else f"{len(runs)} run directories"
    page = write_page(out / "study.html", f"Study figures: {len(variants)} variants x replicates", [str(source)], sections)
    if png:
        write_pngs(page, keys, out / "figures")
    return {"variants": variants, "runs": len(runs), "figures": keys, "page": page}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dirs", nargs="+", type=Path, metavar="DIR", help="a sweep directory, or several run directories")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder to write the figures and tables into")
    parser.add_argument("--png", action="store_true", help="also save every figure as PNG (needs chromium)")
    parser.add_argument("--baseline", default=None, metavar="VARIANT", help="test every variant against this one only (default: all pairs)")
    args = parser.parse_args(argv)
    try:
        done = study(args.dirs, args.out, png=args.png, baseline=args.baseline)
    except UserError as exc:
        print(f"study_figures: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({"variants": done["variants"], "runs": done["runs"], "figures": len(done["figures"]), "page": str(done["page"])}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
