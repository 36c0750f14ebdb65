"""Reports in a real headless chromium (DevTools protocol over a pipe, no extra dependency): they load
with no console error and no network request, every figure draws marks, and zoom, hover and 3D
rotation respond to synthetic mouse input."""

from __future__ import annotations

import base64
import json
import os
from pathlib import Path

import pytest
from test_report_data import report_data

from asyncevo.report import write_report, write_run_report
from asyncevo.report.browser import Browser, Page, find_chromium

pytestmark = pytest.mark.browser

# Browser-level notices of software WebGL (SwiftShader in a headless browser without a GPU): not the report's.
BENIGN = ("GPU stall due to ReadPixels", "willReadFrequently", "Automatic fallback to software WebGL")
LOCAL = ("file://", "data:", "blob:", "about:")

MARKS_JS = r"""
(() => Array.from(document.querySelectorAll('figure .plot')).map(gd => {
  let marks = 0;
  gd.querySelectorAll('.cartesianlayer .trace path, .cartesianlayer .trace image, .cartesianlayer .trace text, .heatmaplayer image, .heatmaplayer text').forEach(el => {
    const tag = el.tagName.toLowerCase(), d = el.getAttribute('d');
    if (tag === 'image' || (tag === 'text' && el.textContent) || (d && d.length > 4)) marks++;
  });
  let glPixels = 0;
  gd.querySelectorAll('canvas.gl-canvas-context').forEach(c => {
    const copy = document.createElement('canvas'); copy.width = c.width; copy.height = c.height;
    const ctx = copy.getContext('2d', {willReadFrequently: true}); ctx.drawImage(c, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    for (let i = 3; i < px.length; i += 4) if (px[i] > 0) glPixels++;
  });
  const scenes = Array.from(gd.querySelectorAll('canvas')).filter(c => !c.classList.contains('gl-canvas')).map(c => {
    const r = c.getBoundingClientRect(); return {x: r.left + window.scrollX, y: r.top + window.scrollY, width: r.width, height: r.height};
  });
  return {id: gd.id, marks: marks, glPixels: glPixels, scenes: scenes, traces: gd.data ? gd.data.length : 0};
}))()
"""

PIXELS_JS = r"""
(async (src) => {
  const img = new Image(); img.src = src; await img.decode();
  const c = document.createElement('canvas'); c.width = img.width; c.height = img.height;
  const ctx = c.getContext('2d', {willReadFrequently: true}); ctx.drawImage(img, 0, 0);
  const px = ctx.getImageData(0, 0, c.width, c.height).data;
  const colours = new Set(); let painted = 0;
  for (let i = 0; i < px.length; i += 4) {
    const white = px[i] > 244 && px[i + 1] > 244 && px[i + 2] > 244;
    if (!white) painted++;
    colours.add((px[i] >> 3) * 1024 + (px[i + 1] >> 3) * 32 + (px[i + 2] >> 3));
  }
  return {painted: painted / (px.length / 4), colours: colours.size};
})
"""


@pytest.fixture(scope="module")
def browser():
    if find_chromium() is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (.ci/apt-packages lists it)")
        pytest.skip("no chromium on this machine")
    with Browser(extra_flags=("--enable-unsafe-swiftshader",)) as b:
        yield b


@pytest.fixture(scope="module")
def reports(tmp_path_factory) -> dict[str, Path]:
    data = report_data()
    out = tmp_path_factory.mktemp("reports")
    return {
        "run": write_run_report(data.run_async, out / "run.html"),
        "runs": write_report([data.run_async, data.run_sync, data.run_async_2], out / "runs.html")[0],
        "sweep": write_report([data.sweep], out / "sweep.html", targets=[0.6, 0.61])[0],  # its runs end near their start-up (no default target): targets every group reaches, so every cell is drawn
    }


def open_report(browser: Browser, path: Path) -> Page:
    page = browser.open(path.resolve().as_uri(), width=1280, height=900)
    state = page.wait_for("window.asyncevoReport && window.asyncevoReport.ready && window.asyncevoReport", timeout=90)
    assert state["errors"] == [], state
    browser.pump(0.3)
    return page


def check_page(browser: Browser, page: Page, path: Path) -> dict[str, dict]:
    expected_figures = path.read_text(encoding="utf-8").count('<script type="application/json" data-figure=')
    problems = [e for e in page.console_errors() if not any(b in e for b in BENIGN)]
    assert problems == [], problems
    outside = [u for u in page.requests if not u.startswith(LOCAL)]
    assert outside == [], f"the report fetched {outside}"
    assert page.requests and page.requests[0].startswith("file://")
    figures = {f["id"]: f for f in page.evaluate(MARKS_JS)}
    assert len(figures) == expected_figures == page.evaluate("window.asyncevoReport.figures")
    for fid, f in figures.items():
        assert f["traces"] > 0, fid
        if f["scenes"]:
            for rect in f["scenes"]:
                png = page.screenshot(clip=rect)
                src = "data:image/png;base64," + base64.b64encode(png).decode()
                stats = page.evaluate(f"({PIXELS_JS})({json.dumps(src)})", await_promise=True)
                assert stats["painted"] > 0.05 and stats["colours"] > 40, (fid, stats)
        else:
            assert f["marks"] + f["glPixels"] > 0, f"{fid} drew nothing: {f}"
    return figures


def plot_area(page: Page, fid: str, subplot: str = "xy") -> dict:
    """CSS-pixel box of a subplot's drag area in the viewport, after scrolling the figure into view."""
    page.evaluate(f"document.getElementById('{fid}').scrollIntoView({{block: 'center'}})")
    return page.evaluate(f"(() => {{ const r = document.querySelector('#{fid} .draglayer .{subplot} > .nsewdrag').getBoundingClientRect();"
                         " return {x: r.left, y: r.top, width: r.width, height: r.height}; })()")


def drag_zoom_changes_range(browser: Browser, page: Page, fid: str, axis: str = "xaxis") -> None:
    before = page.evaluate(f"document.getElementById('{fid}')._fullLayout.{axis}.range.slice()")
    box = plot_area(page, fid)
    y = box["y"] + box["height"] * 0.5
    page.drag(box["x"] + box["width"] * 0.3, y, box["x"] + box["width"] * 0.6, y)
    browser.pump(0.3)
    after = page.evaluate(f"document.getElementById('{fid}')._fullLayout.{axis}.range.slice()")
    assert after != before and after[1] - after[0] < (before[1] - before[0]) * 0.5, (fid, before, after)


def hover_shows_label(browser: Browser, page: Page, fid: str, trace: int, point: int) -> None:
    plot_area(page, fid)
    xy = page.evaluate(
        f"(() => {{ const gd = document.getElementById('{fid}'); const t = gd._fullData[{trace}]; const xa = gd._fullLayout[t.xaxis.replace('x', 'xaxis')];"
        f" const ya = gd._fullLayout[t.yaxis.replace('y', 'yaxis')]; const r = gd.getBoundingClientRect();"
        f" return [r.left + xa._offset + xa.l2p(xa.d2l(t.x[{point}])), r.top + ya._offset + ya.l2p(ya.d2l(t.y[{point}]))]; }})()")
    page.mouse("mouseMoved", xy[0] - 3, xy[1] - 3)
    page.mouse("mouseMoved", xy[0], xy[1])
    text = page.wait_for(f"(() => {{ const h = document.querySelector('#{fid} .hoverlayer .hovertext'); return h && h.textContent; }})()", timeout=10)
    assert text


def test_run_report_in_a_browser(browser, reports):
    page = open_report(browser, reports["run"])
    figures = check_page(browser, page, reports["run"])
    assert figures["fig-gantt"]["glPixels"] > 1000  # the WebGL Gantt bars are painted
    hover_shows_label(browser, page, "fig-pool-fitness", trace=1, point=3)
    drag_zoom_changes_range(browser, page, "fig-pool-fitness")
    drag_zoom_changes_range(browser, page, "fig-gantt")
    # 3D gallery: dragging rotates the camera
    page.evaluate("(() => { const gd = document.getElementById('fig-gallery'); window.__relayout = null;"
                  " gd.on('plotly_relayout', e => { window.__relayout = e; }); gd.scrollIntoView({block: 'center'}); })()")
    scene = page.evaluate("(() => { const r = document.querySelector('#fig-gallery canvas:not(.gl-canvas)').getBoundingClientRect();"
                          " return [r.left + r.width / 2, r.top + r.height / 2]; })()")
    page.drag(scene[0], scene[1], scene[0] + 120, scene[1] + 30, steps=2)  # each move redraws the scene (slow in software GL)
    moved = page.wait_for("window.__relayout && Object.keys(window.__relayout).join(',')", timeout=10)
    assert "scene.camera" in moved
    page.close()


def test_several_runs_report_in_a_browser(browser, reports):
    page = open_report(browser, reports["runs"])
    check_page(browser, page, reports["runs"])
    hover_shows_label(browser, page, "fig-variant-fitness", trace=1, point=2)
    drag_zoom_changes_range(browser, page, "fig-variant-fitness")
    assert page.evaluate("document.querySelectorAll('#tests table.data tbody tr').length") == 4  # 2 variants x 4 metrics
    page.close()


def test_sweep_report_in_a_browser(browser, reports):
    page = open_report(browser, reports["sweep"])
    figures = check_page(browser, page, reports["sweep"])
    for key in ("fig-heat-fitness", "fig-heat-util", "fig-ttt-mean-time", "fig-ttt-best-time", "fig-top-boxes", "fig-trajectory-grid", "fig-variance-scatter"):
        assert figures[key]["marks"] > 0, key
    speedups = [k for k in figures if k.startswith("fig-heat-speedup-")]
    ecdfs = [k for k in figures if k.startswith("fig-ecdf-mean-")]
    assert speedups and len(ecdfs) == 3 and all(figures[k]["marks"] > 0 for k in speedups + ecdfs)
    hover_shows_label(browser, page, "fig-heat-fitness", trace=0, point=0)
    drag_zoom_changes_range(browser, page, "fig-fitness-time-per-n")
    page.close()
