"""An interactive 3D picture of a body-plan (plotly): chassis voxels, head, organs coloured by kind.

Drawn in the body frame, metres, z up, equal scale on the three axes:

- the chassis as one ``Mesh3d`` of the voxels' outer faces (faces between two voxels are not drawn),
  with the voxel edges as thin lines so single voxels can be counted;
- the head (the embedded computer) as a translucent grey box;
- organs, one legend entry per kind present, each drawn at its mounting face and extending along the
  face normal, inside its collision envelope: wheels as a hub and a disc whose axis is the normal,
  sensors and legs as their (rolled) envelope boxes, casters as an arm and a ball whose bottom is level
  with a wheel's; a dot marks every mounting point, with kind, cell, normal and roll on hover.
"""

from __future__ import annotations

import math

import numpy as np
import plotly.graph_objects as go

from asyncevo.body.geometry import GRID, HALF, HEAD_CENTRE, HEAD_SIZE, ORGAN_KINDS, ORGAN_SPECS, VOXEL_SIZE
from asyncevo.body.plan import BodyPlan, Organ

KIND_COLOURS = {"wheel": "#d62728", "sensor": "#2ca02c", "leg": "#9467bd", "caster": "#ff7f0e"}
CHASSIS_COLOUR = "#8da0cb"
HEAD_COLOUR = "#7f7f7f"

# the unit cube's 6 faces as 4 corners (counter-clockwise seen from outside), keyed by outward normal
_FACES = {
    (1, 0, 0): ((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)),
    (-1, 0, 0): ((0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)),
    (0, 1, 0): ((0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)),
    (0, -1, 0): ((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)),
    (0, 0, 1): ((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)),
    (0, 0, -1): ((0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)),
}


class _Mesh:
    """Vertices and triangles accumulated for one Mesh3d trace."""

    def __init__(self) -> None:
        self.vertices: list[np.ndarray] = []
        self.triangles: list[np.ndarray] = []
        self._n = 0

    def add(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        self.vertices.append(np.asarray(vertices, dtype=np.float64))
        self.triangles.append(np.asarray(triangles, dtype=np.int64) + self._n)
        self._n += len(vertices)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        if not self.vertices:
            return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
        return np.concatenate(self.vertices), np.concatenate(self.triangles)

    def trace(self, **kwargs: object) -> go.Mesh3d:
        v, t = self.arrays()
        return go.Mesh3d(x=v[:, 0], y=v[:, 1], z=v[:, 2], i=t[:, 0], j=t[:, 1], k=t[:, 2], **kwargs)


_BOX_TRIANGLES = np.array(
    [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
)


def _box(centre: np.ndarray, axes: tuple[np.ndarray, np.ndarray, np.ndarray], half: tuple[float, float, float]) -> np.ndarray:
    """The 8 corners of a box; corner ``4a + 2b + c`` has signs (a, b, c) along ``axes``."""
    corners = []
    for a in (-1, 1):
        for b in (-1, 1):
            for c in (-1, 1):
                corners.append(centre + a * half[0] * axes[0] + b * half[1] * axes[1] + c * half[2] * axes[2])
    return np.array(corners)


def _cylinder(base: np.ndarray, axes: tuple[np.ndarray, np.ndarray, np.ndarray], radius: float, length: float, sides: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Closed cylinder from ``base`` along ``axes[0]``; its circle spans ``axes[1]`` and ``axes[2]``."""
    theta = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    ring = radius * (np.cos(theta)[:, None] * axes[1] + np.sin(theta)[:, None] * axes[2])
    vertices = np.concatenate([base + ring, base + length * axes[0] + ring, [base, base + length * axes[0]]])
    triangles = []
    for s in range(sides):
        t = (s + 1) % sides
        triangles += [[s, t, sides + t], [s, sides + t, sides + s], [2 * sides, t, s], [2 * sides + 1, sides + s, sides + t]]
    return vertices, np.array(triangles)


def _sphere(centre: np.ndarray, radius: float, rings: int = 8, sides: int = 14) -> tuple[np.ndarray, np.ndarray]:
    phi = np.linspace(0.0, math.pi, rings + 1)
    theta = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    pts = np.array([[math.sin(p) * math.cos(t), math.sin(p) * math.sin(t), math.cos(p)] for p in phi for t in theta])
    triangles = []
    for r in range(rings):
        for s in range(sides):
            a, b = r * sides + s, r * sides + (s + 1) % sides
            triangles += [[a, b, b + sides], [a, b + sides, a + sides]]
    return centre + radius * pts, np.array(triangles)


def _organ_shape(organ: Organ, mesh: _Mesh) -> None:
    spec = ORGAN_SPECS[organ.kind]
    n, across, up = (np.array(v) for v in organ.axes)
    p = np.array(organ.position)
    if organ.kind == "wheel":
        hub_length = spec.reach - 0.01  # motor housing, then a 0.01 m thick disc
        mesh.add(*_cylinder(p, (n, across, up), 0.006, hub_length))
        mesh.add(*_cylinder(p + hub_length * n, (n, across, up), spec.half_height, spec.reach - hub_length))
    elif organ.kind == "caster":
        ball = 0.012
        centre = p + (spec.reach - ball) * n + (-spec.half_height + ball) * up
        mesh.add(_box(p + 0.5 * (spec.reach - ball) * n, (n, across, up), (0.5 * (spec.reach - ball), 0.003, 0.004)), _BOX_TRIANGLES)
        mesh.add(_box(centre + 0.5 * (spec.half_height - ball) * up, (n, across, up), (0.003, 0.003, 0.5 * (spec.half_height - ball))), _BOX_TRIANGLES)
        mesh.add(*_sphere(centre, ball))
    else:  # sensor, leg: the rolled envelope itself
        centre = p + 0.5 * spec.reach * n
        mesh.add(_box(centre, (n, across, up), (0.5 * spec.reach, spec.half_width, spec.half_height)), _BOX_TRIANGLES)


def _chassis(voxels: np.ndarray) -> tuple[_Mesh, np.ndarray]:
    """Outer faces of the voxels as a mesh, and their edges as a (k, 3) polyline with NaN breaks."""
    mesh = _Mesh()
    filled = np.argwhere(voxels)
    edges: list[np.ndarray] = []
    corner_offsets = {normal: np.array(c, dtype=np.float64) - 0.5 for normal, c in _FACES.items()}
    quad = np.array([[0, 1, 2], [0, 2, 3]])
    for idx in filled:
        for normal, offsets in corner_offsets.items():
            nb = idx + np.array(normal)
            if np.all((nb >= 0) & (nb < GRID)) and voxels[tuple(nb)]:
                continue
            corners = (idx - HALF + offsets) * VOXEL_SIZE
            mesh.add(corners, quad)
            edges.append(np.concatenate([corners, corners[:1], np.full((1, 3), np.nan)]))
    return mesh, (np.concatenate(edges) if edges else np.zeros((0, 3)))


def body_figure(plan: BodyPlan, title: str) -> go.Figure:
    """An interactive 3D figure of ``plan`` (body frame, metres); ``title`` heads it, counts follow."""
    fig = go.Figure()
    lighting = dict(ambient=0.55, diffuse=0.8, specular=0.1, roughness=0.9, facenormalsepsilon=0)
    chassis, lines = _chassis(plan.voxels)
    all_points = [chassis.arrays()[0]]
    fig.add_trace(
        chassis.trace(
            name=f"chassis ({plan.n_voxels} voxels)", color=CHASSIS_COLOUR, flatshading=True, lighting=lighting,
            showlegend=True, legendgroup="chassis", hoverinfo="skip",
        )
    )
    fig.add_trace(
        go.Scatter3d(
            x=lines[:, 0], y=lines[:, 1], z=lines[:, 2], mode="lines", line=dict(color="#2f3b52", width=1.5),
            legendgroup="chassis", showlegend=False, hoverinfo="skip", connectgaps=False,
        )
    )
    head = _Mesh()
    eye = np.eye(3)
    head.add(_box(np.array(HEAD_CENTRE), (eye[0], eye[1], eye[2]), tuple(s / 2 for s in HEAD_SIZE)), _BOX_TRIANGLES)
    all_points.append(head.arrays()[0])
    fig.add_trace(
        head.trace(name="head (computer)", color=HEAD_COLOUR, opacity=0.45, flatshading=True, showlegend=True, hoverinfo="name")
    )
    for kind in ORGAN_KINDS:
        organs = [o for o in plan.organs if o.kind == kind]
        if not organs:
            continue
        mesh = _Mesh()
        for organ in organs:
            _organ_shape(organ, mesh)
        all_points.append(mesh.arrays()[0])
        label = f"{kind} ({len(organs)})"
        fig.add_trace(
            mesh.trace(name=label, color=KIND_COLOURS[kind], flatshading=True, lighting=lighting, showlegend=True, legendgroup=kind, hoverinfo="name")
        )
        pos = np.array([o.position for o in organs])
        text = [
            f"{kind}<br>cell {o.cell}<br>normal {o.normal}<br>roll {math.degrees(o.roll):+.1f} deg<br>"
            f"at ({o.position[0]:.3f}, {o.position[1]:.3f}, {o.position[2]:.3f}) m"
            for o in organs
        ]
        fig.add_trace(
            go.Scatter3d(
                x=pos[:, 0], y=pos[:, 1], z=pos[:, 2], mode="markers", name=label, legendgroup=kind, showlegend=False,
                marker=dict(size=4, color=KIND_COLOURS[kind], line=dict(color="black", width=1)), text=text, hoverinfo="text",
            )
        )
    points = np.concatenate(all_points)
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    half = float((points.max(axis=0) - points.min(axis=0)).max()) / 2 * 1.05
    axis = dict(showbackground=True, backgroundcolor="#f4f4f4", gridcolor="#d0d0d0", zerolinecolor="#a0a0a0")
    counts = ", ".join(f"{plan.count(k)} {k}{'s' if plan.count(k) != 1 else ''}" for k in ORGAN_KINDS)
    fig.update_layout(
        title=dict(
            text=f"{title}<br><sup>{plan.n_voxels} voxels, {counts}; {plan.mass:.3f} kg; "
            f"{'viable' if plan.viable else 'not viable (no wheel, no leg)'}</sup>"
        ),
        scene=dict(
            xaxis=dict(title="x (m)", range=[centre[0] - half, centre[0] + half], **axis),
            yaxis=dict(title="y (m)", range=[centre[1] - half, centre[1] + half], **axis),
            zaxis=dict(title="z (m, up)", range=[centre[2] - half, centre[2] + half], **axis),
            aspectmode="cube",
            camera=dict(eye=dict(x=1.5, y=-1.5, z=1.0), up=dict(x=0, y=0, z=1)),
        ),
        legend=dict(title="click to hide / show", itemsizing="constant"),
        margin=dict(l=0, r=0, t=70, b=0),
    )
    return fig
