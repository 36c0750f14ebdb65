"""A self-contained HTML page: plotly.js embedded once, figures as JSON, tables, no network at all.

The page carries plotly.js inline (no CDN, no MathJax), one ``<script type="application/json">`` per
figure and a small loader that draws them in order, then sets ``window.asyncevoReport`` to
``{"ready": true, "figures": n}`` (``"errors"`` lists figures that failed), which the browser tests
wait for.
"""

from __future__ import annotations

import datetime as _dt
import html
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import plotly.io as pio
from plotly.offline import get_plotlyjs

from asyncevo import __version__
from asyncevo.report.figures import ReportFigure

PLOT_CONFIG = {"responsive": True, "displaylogo": False, "scrollZoom": False, "showLink": False, "toImageButtonOptions": {"format": "png", "scale": 2}}

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0; color: #222; background: #f6f7f9; }
header { background: #20324a; color: #fff; padding: 18px 32px; }
header h1 { margin: 0 0 4px 0; font-size: 22px; }
header p { margin: 2px 0; color: #cfd8e3; font-size: 14px; }
nav { padding: 10px 32px; background: #fff; border-bottom: 1px solid #ddd; font-size: 14px; position: sticky; top: 0; z-index: 10; }
nav a { margin-right: 16px; color: #20324a; text-decoration: none; }
nav a:hover { text-decoration: underline; }
main { max-width: 1280px; margin: 0 auto; padding: 8px 24px 48px 24px; }
section { margin-top: 26px; scroll-margin-top: 48px; }
figure { scroll-margin-top: 48px; }
section > h2 { font-size: 19px; border-bottom: 2px solid #20324a; padding-bottom: 4px; }
section > p.intro { color: #444; font-size: 14px; max-width: 960px; }
figure { background: #fff; border: 1px solid #ddd; border-radius: 6px; margin: 14px 0; padding: 6px 6px 2px 6px; }
figure .plot { width: 100%; }
figcaption { font-size: 13.5px; color: #444; padding: 6px 10px 8px 10px; }
table.data { border-collapse: collapse; font-size: 13px; background: #fff; margin: 10px 0; }
table.data th, table.data td { border: 1px solid #ddd; padding: 4px 8px; text-align: right; }
table.data th { background: #eef1f5; }
table.data td.text, table.data th.text { text-align: left; }
table.data tr.significant td { background: #fff6d6; }
.scroll { overflow-x: auto; max-width: 100%; }
details { background: #fff; border: 1px solid #ddd; border-radius: 6px; padding: 6px 12px; margin: 10px 0; }
details summary { cursor: pointer; font-weight: 600; }
pre { font-size: 12.5px; overflow-x: auto; }
.note { font-size: 13px; color: #555; }
"""

LOADER = """
(function () {
  var specs = Array.prototype.slice.call(document.querySelectorAll('script[type="application/json"][data-figure]'));
  var config = JSON.parse(document.getElementById('plot-config').textContent);
  // WebGL at the screen's own resolution (plotly's default of 2 quadruples the pixels on ordinary screens)
  config.plotGlPixelRatio = Math.max(1, Math.min(2, window.devicePixelRatio || 1));
  var state = { ready: false, figures: specs.length, errors: [], ms: {} };
  window.asyncevoReport = state;
  var i = 0;
  function next() {
    if (i >= specs.length) { state.ready = true; return; }
    var el = specs[i++];
    var id = el.getAttribute('data-figure');
    var spec;
    try { spec = JSON.parse(el.textContent); } catch (e) { state.errors.push(id); console.error('figure ' + id + ': ' + e); next(); return; }
    var t0 = performance.now();
    Plotly.newPlot(id, spec.data, spec.layout, config).then(function () { state.ms[id] = Math.round(performance.now() - t0); window.setTimeout(next, 0); }, function (e) {
      state.errors.push(id); console.error('figure ' + id + ': ' + e); window.setTimeout(next, 0);
    });
  }
  if (document.readyState === 'loading') { document.addEventListener('DOMContentLoaded', next); } else { next(); }
})();
"""


@dataclass
class Html:
    """A piece of raw HTML in a section (a table, a note)."""

    content: str


@dataclass
class Section:
    """A titled part of the page: figures and HTML pieces in order."""

    key: str
    title: str
    items: list[ReportFigure | Html] = field(default_factory=list)
    intro: str = ""


def _json_for_script(obj: Any) -> str:
    """JSON safe inside a ``<script>`` element (``<`` escaped, so no ``</script>`` can appear)."""
    return obj.replace("<", "\\u003c") if isinstance(obj, str) else json.dumps(obj).replace("<", "\\u003c")


def table_html(columns: list[str], rows: list[list[Any]], text_columns: int = 1, row_classes: list[str] | None = None) -> str:
    """A plain HTML table; the first ``text_columns`` are left-aligned, numbers are formatted."""

    def cell(v: Any) -> str:
        if isinstance(v, float):
            if v != v:
                return "&ndash;"
            if v in (float("inf"), float("-inf")):
                return "never" if v > 0 else "-inf"
            return f"{v:.3g}" if abs(v) < 1e-3 or abs(v) >= 1e5 else f"{v:.4g}"
        return html.escape("" if v is None else str(v))

    head = "".join(f'<th class="{"text" if i < text_columns else ""}">{html.escape(c)}</th>' for i, c in enumerate(columns))
    body = []
    for r, row in enumerate(rows):
        cls = f' class="{row_classes[r]}"' if row_classes and row_classes[r] else ""
        body.append(f"<tr{cls}>" + "".join(f'<td class="{"text" if i < text_columns else ""}">{cell(v)}</td>' for i, v in enumerate(row)) + "</tr>")
    return f'<div class="scroll"><table class="data"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table></div>'


def pre_block(summary: str, text: str, open_: bool = False) -> str:
    return f'<details{" open" if open_ else ""}><summary>{html.escape(summary)}</summary><pre>{html.escape(text)}</pre></details>'


def render(title: str, subtitle_lines: list[str], sections: list[Section]) -> str:
    """The whole page as a string."""
    parts: list[str] = []
    nav = " ".join(f'<a href="#{s.key}">{html.escape(s.title)}</a>' for s in sections)
    n_fig = 0
    for s in sections:
        parts.append(f'<section id="{s.key}"><h2>{html.escape(s.title)}</h2>')
        if s.intro:
            parts.append(f'<p class="intro">{s.intro}</p>')
        for item in s.items:
            if isinstance(item, Html):
                parts.append(item.content)
                continue
            n_fig += 1
            div_id = f"fig-{item.key}"
            spec = pio.to_json(item.fig, validate=False, pretty=False)
            parts.append(
                f'<figure id="figure-{item.key}"><div class="plot" id="{div_id}" style="height:{item.height}px"></div>'
                f"<figcaption><b>Figure {n_fig}.</b> {html.escape(item.caption)}</figcaption></figure>"
                f'<script type="application/json" data-figure="{div_id}">{_json_for_script(spec)}</script>'
            )
        parts.append("</section>")
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    subtitle = "".join(f"<p>{html.escape(line)}</p>" for line in subtitle_lines)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{html.escape(title)}</title>"
        f"<style>{CSS}</style>"
        f"<script>{get_plotlyjs()}</script>"
        "</head><body>"
        f"<header><h1>{html.escape(title)}</h1>{subtitle}<p>asyncevo {__version__}, written {stamp}; works offline.</p></header>"
        f"<nav>{nav}</nav><main>{''.join(parts)}</main>"
        f'<script type="application/json" id="plot-config">{_json_for_script(PLOT_CONFIG)}</script>'
        f"<script>{LOADER}</script></body></html>\n"
    )


def write_page(out: Path, title: str, subtitle_lines: list[str], sections: list[Section]) -> Path:
    """Write the page to ``out`` (through a temporary file, so a reader never sees half a page)."""
    out = Path(out)
    text = render(title, subtitle_lines, sections)
    tmp = out.with_name(out.name + ".tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(out)
    except OSError:
        tmp.unlink(missing_ok=True)  # (a folder where the page goes: no half-written page left beside it)
        raise
    return out
