"""``asyncevo show body`` end to end, and the figure it draws."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import plotly.graph_objects as go
import pytest

from asyncevo.body import decode, random_genome
from asyncevo.body.figure import body_figure
from asyncevo.cli import main
from asyncevo.seeding import SeedTree


def _figure_json(html: str) -> list[dict]:
    """The trace list passed to Plotly.newPlot in a written HTML file."""
    match = re.search(r"Plotly\.newPlot\(\s*\"[^\"]+\",\s*(\[.*?\])\s*,\s*\{", html, re.S)
    assert match, "the HTML calls Plotly.newPlot with the figure's traces"
    return json.loads(match.group(1))


def test_show_body_writes_an_interactive_html_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "body.html"
    assert main(["show", "body", "--seed", "3", "--viable", "--out", str(out)]) == 0
    assert "viable" in capsys.readouterr().out
    html = out.read_text()
    assert "plotly" in html.lower() and "Plotly.newPlot" in html
    traces = _figure_json(html)
    types = [t["type"] for t in traces]
    assert "mesh3d" in types
    names = [t.get("name", "") for t in traces]
    assert any(n.startswith("chassis") for n in names) and "head (computer)" in names
    assert any(re.match(r"(wheel|leg) \(\d\)", n) for n in names), "a viable body shows its actuators"


def test_show_body_draws_a_body_of_the_chosen_encoding(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from asyncevo.body.encoding import encoding

    out = tmp_path / "body.html"
    assert main(["show", "body", "--seed", "3", "--encoding", "reference", "--out", str(out)]) == 0
    plan = encoding("reference").decode(encoding("reference").random(SeedTree(3).rng("show", "body")))
    assert capsys.readouterr().out.startswith(f"{out}: {plan.n_voxels} voxels")
    assert main(["show", "body", "--encoding", "nn2", "--out", str(out)]) == 2
    assert "choose from asyncevo, reference" in capsys.readouterr().err


def test_show_body_refuses_a_bad_output_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", "body", "--out", str(tmp_path / "body.png")]) == 2
    assert "expected a file ending in .html" in capsys.readouterr().err


def _plan(seed: int, viable: bool = True):
    rng = SeedTree(seed).rng("test")
    plan = decode(random_genome(rng))
    while viable and not plan.viable:
        plan = decode(random_genome(rng))
    return plan


def test_figure_draws_every_voxel_in_one_mesh_and_organs_by_kind() -> None:
    plan = _plan(5)
    fig = body_figure(plan, "a body")
    meshes = [t for t in fig.data if isinstance(t, go.Mesh3d)]
    chassis = [t for t in meshes if t.name.startswith("chassis")]
    assert len(chassis) == 1, "one Mesh3d for all voxels"
    v = plan.voxels
    padded = np.pad(v, 1)
    exposed = sum(int((v & ~np.roll(padded, s, a)[1:-1, 1:-1, 1:-1]).sum()) for a in range(3) for s in (1, -1))
    assert len(chassis[0].i) == 2 * exposed, "two triangles per outer voxel face"
    xs = np.asarray(chassis[0].x)
    assert xs.min() >= -5.5 * 0.0198 - 1e-12 and xs.max() <= 5.5 * 0.0198 + 1e-12, "metres"
    kinds_present = {o.kind for o in plan.organs}
    legend = {t.name.split(" ")[0] for t in fig.data if t.showlegend}
    assert kinds_present <= legend and {"chassis", "head"} <= legend
    markers = [t for t in fig.data if isinstance(t, go.Scatter3d) and t.mode == "markers"]
    assert sum(len(t.x) for t in markers) == len(plan.organs)
    scene = fig.layout.scene
    assert scene.aspectmode == "cube"
    spans = [r[1] - r[0] for r in (scene.xaxis.range, scene.yaxis.range, scene.zaxis.range)]
    assert max(spans) - min(spans) < 1e-12, "equal scale on the three axes"
    assert all("(m" in t for t in (scene.xaxis.title.text, scene.yaxis.title.text, scene.zaxis.title.text))
    assert fig.layout.title.text.startswith("a body")


def test_figure_of_a_bare_ring() -> None:
    plan = _plan(3, viable=False)
    fig = body_figure(plan, "ring")
    assert any(isinstance(t, go.Mesh3d) for t in fig.data)
