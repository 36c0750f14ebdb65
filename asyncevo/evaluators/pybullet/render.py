"""Pictures of a robot in its arena, rendered by PyBullet's own TinyRenderer in DIRECT mode.

:func:`robot_picture` runs one evaluation with visual shapes, then renders the robot at its final pose
over a tiled floor (visited tiles tinted green), draws the trajectory (yellow at the start to red at the
end) into the image and writes a caption. :func:`write_png` is a minimal PNG encoder (zlib, no extra
dependency).
"""

from __future__ import annotations

import struct
import time
import zlib
from pathlib import Path

import numpy as np
import pybullet as p

from asyncevo.body.plan import BodyPlan
from asyncevo.evaluators.protocol import EvalResult, TaskSettings
from asyncevo.evaluators.pybullet.build import build_arena, build_robot
from asyncevo.evaluators.pybullet.evaluator import run_episode, score
from asyncevo.evaluators.pybullet_settings import PhysicsSettings
from asyncevo.task.arena import Arena, load_arena
from asyncevo.task.scoring import visited_matrix

_GLYPHS = {  # 3 x 5 font, rows top to bottom, '#' = ink
    "A": ".#.#.#####.##.#", "B": "##.#.###.#.###.", "C": ".###..#..#...##", "D": "##.#.##.##.###.",
    "E": "####..##.#..###", "F": "####..##.#..#..", "G": ".###..#.##.#.##", "H": "#.##.#####.##.#",
    "I": "###.#..#..#.###", "J": "..#..#..##.#.#.", "K": "#.##.###.#.##.#", "L": "#..#..#..#..###",
    "M": "#.########.##.#", "N": "##.#.##.##.##.#", "O": ".#.#.##.##.#.#.", "P": "##.#.###.#..#..",
    "Q": ".#.#.##.###..##", "R": "##.#.###.#.##.#", "S": ".###...#...###.", "T": "###.#..#..#..#.",
    "U": "#.##.##.##.####", "V": "#.##.##.##.#.#.", "W": "#.##.########.#", "X": "#.##.#.#.#.##.#",
    "Y": "#.##.#.#..#..#.", "Z": "###..#.#.#..###", "0": "####.##.##.####", "1": ".#.##..#..#.###",
    "2": "##...#.#.#..###", "3": "##...#.#...###.", "4": "#.##.####..#..#", "5": "####..##...###.",
    "6": ".###..####.####", "7": "###..#.#..#..#.", "8": "####.#####.####", "9": "####.####..###.",
    " ": "...............", ".": ".............#.", ",": "..........#.#..", ":": "....#.....#....",
    "=": "...###...###...", "/": "..#..#.#.#..#..", "-": "......###......", "(": ".#.#..#..#...#.",
    ")": ".#...#..#..#.#.", "|": ".#..#..#..#..#.", "+": "....#.###.#....", "#": "#.####.#.####.#",
}


def _glyph(ch: str) -> np.ndarray:
    """(5, 3) bool bitmap of a character (upper case; unknown characters are blank)."""
    return np.array([c == "#" for c in _GLYPHS.get(ch.upper(), _GLYPHS[" "])]).reshape(5, 3)


def draw_text(img: np.ndarray, text: str, x: int, y: int, scale: int = 3, colour: tuple[int, int, int] = (255, 255, 255)) -> None:
    """Write ``text`` into ``img (H, W, 3)`` at pixel (x, y), ``scale`` pixels per font dot."""
    for i, ch in enumerate(text):
        mask = np.kron(_glyph(ch), np.ones((scale, scale), dtype=bool))
        x0 = x + i * 4 * scale
        h, w = mask.shape
        if x0 + w > img.shape[1] or y + h > img.shape[0]:
            break
        img[y : y + h, x0 : x0 + w][mask] = colour


def write_png(path: str | Path, rgb: np.ndarray) -> None:
    """Write an ``(H, W, 3)`` uint8 image as a PNG file (8-bit RGB, no filtering, zlib level 6)."""
    img = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w, _ = img.shape
    raw = np.concatenate([np.zeros((h, 1), dtype=np.uint8), img.reshape(h, w * 3)], axis=1).tobytes()

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
    Path(path).write_bytes(png)


def _tile_floor(arena: Arena, visited: np.ndarray, client: int) -> None:
    """A visual-only floor of tiles: a checkerboard, visited tiles green, inaccessible ones dark."""
    blocked = arena.inaccessible_tiles()
    halves, centres, colours = [], [], []
    ts = arena.tile_size
    for ix in range(arena.tiles):
        for iy in range(arena.tiles):
            shade = 0.86 if (ix + iy) % 2 else 0.78
            colour = [0.45, 0.80, 0.45, 1] if visited[ix, iy] else [shade, shade, shade * 0.97, 1]
            if blocked[ix, iy]:
                colour = [0.35, 0.2, 0.2, 1]
            halves.append([ts / 2 - 0.002, ts / 2 - 0.002, 0.001])
            centres.append([(ix + 0.5) * ts - arena.half, (iy + 0.5) * ts - arena.half, 0.0005])
            colours.append(colour)
    for start in range(0, len(halves), 16):  # visual shape arrays stay small
        vis = p.createVisualShapeArray([p.GEOM_BOX] * len(halves[start : start + 16]), halfExtents=halves[start : start + 16],
                                       visualFramePositions=centres[start : start + 16], rgbaColors=colours[start : start + 16],
                                       physicsClientId=client)
        p.createMultiBody(0.0, -1, vis, physicsClientId=client)


def _project(points: np.ndarray, view: np.ndarray, proj: np.ndarray, w: int, h: int) -> np.ndarray:
    """Pixel coordinates (N, 2) of world points (N, 3) for column-major 4x4 view/projection lists."""
    v = np.asarray(view).reshape(4, 4).T
    pr = np.asarray(proj).reshape(4, 4).T
    hom = np.concatenate([points, np.ones((len(points), 1))], axis=1) @ (pr @ v).T
    ndc = hom[:, :3] / hom[:, 3:4]
    return np.stack([(ndc[:, 0] + 1) / 2 * w, (1 - ndc[:, 1]) / 2 * h], axis=1)


def _draw_path(img: np.ndarray, px: np.ndarray, radius: float) -> None:
    """A polyline through pixel points ``px`` (N, 2), coloured yellow (first) to red (last)."""
    h, w, _ = img.shape
    for i in range(len(px) - 1):
        a, b = px[i], px[i + 1]
        n = max(int(np.hypot(*(b - a)) * 2), 1)
        frac = i / max(len(px) - 2, 1)
        colour = np.array([230, int(220 * (1 - frac)) + 20, 30], dtype=np.uint8)
        for t in np.linspace(0, 1, n + 1):
            cx, cy = a + t * (b - a)
            x0, x1 = int(max(cx - radius, 0)), int(min(cx + radius + 1, w))
            y0, y1 = int(max(cy - radius, 0)), int(min(cy + radius + 1, h))
            if x0 >= x1 or y0 >= y1:
                continue
            yy, xx = np.mgrid[y0:y1, x0:x1]
            img[y0:y1, x0:x1][(xx - cx) ** 2 + (yy - cy) ** 2 <= radius * radius] = colour


def _dot(img: np.ndarray, at: np.ndarray, radius: float, colour: tuple[int, int, int]) -> None:
    h, w, _ = img.shape
    yy, xx = np.mgrid[0:h, 0:w]
    img[(xx - at[0]) ** 2 + (yy - at[1]) ** 2 <= radius * radius] = colour


def robot_picture(plan: BodyPlan, params: np.ndarray, seed: int, task: TaskSettings = TaskSettings(),
                  size: int = 800, caption: str = "", physics: PhysicsSettings = PhysicsSettings()) -> tuple[np.ndarray, EvalResult]:
    """Evaluate ``plan`` with ``params`` (under ``physics``, a run's ``[task.pybullet]``) and return the
    picture ``(size, size, 3)`` and the result."""
    arena = load_arena(task.arena)
    client = p.connect(p.DIRECT)
    try:  # the evaluation itself, exactly as the evaluator runs it
        episode = run_episode(plan, params, seed, task, client, physics)
    finally:
        p.disconnect(client)
    result = score(episode, task, arena)
    client = p.connect(p.DIRECT)
    try:  # a visual scene: the arena, a tiled floor and the robot posed as it ended
        build_arena(arena, client, visual=True)
        _tile_floor(arena, visited_matrix(episode.xyz[:, :2], arena), client)
        robot = build_robot(plan, (0.0, 0.0, 0.0), client, visual=True)
        p.resetBasePositionAndOrientation(robot.body, *episode.final_base, physicsClientId=client)
        for j, angle in enumerate(episode.final_joints):
            p.resetJointState(robot.body, j, angle, physicsClientId=client)
        view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=[0, -0.12, 0], distance=3.1, yaw=0, pitch=-62,
                                                   roll=0, upAxisIndex=2, physicsClientId=client)
        proj = p.computeProjectionMatrixFOV(fov=45, aspect=1.0, nearVal=0.05, farVal=10.0, physicsClientId=client)
        _, _, rgba, _, _ = p.getCameraImage(size, size, view, proj, lightDirection=[0.4, -0.6, 1.0], shadow=1,
                                            renderer=p.ER_TINY_RENDERER, physicsClientId=client)
    finally:
        p.disconnect(client)
    img = np.array(rgba, dtype=np.uint8).reshape(size, size, 4)[:, :, :3].copy()
    path = np.concatenate([episode.xyz[:, :2], np.full((len(episode.xyz), 1), 0.004)], axis=1)
    px = _project(path, view, proj, size, size)
    scale = max(size // 400, 1)
    _draw_path(img, px, radius=1.2 * scale)
    _dot(img, px[0], 5 * scale, (240, 220, 20))
    _dot(img, px[-1], 5 * scale, (220, 30, 30))
    band = 22 * scale
    img[:band] = (img[:band] * 0.25).astype(np.uint8)
    img[-band:] = (img[-band:] * 0.25).astype(np.uint8)
    legend = "PATH: YELLOW=START, RED=END | GREEN=VISITED TILES"
    for text, y in ((caption, 3 * scale), (legend, size - band + 4 * scale)):
        fit = max(min(scale * 2, (size - 12 * scale) // max(4 * len(text), 1)), 1)  # shrink long lines to fit
        draw_text(img, text, 6 * scale, y, scale=fit)
    return img, result


def gui_rerun(plan: BodyPlan, params: np.ndarray, seed: int, task: TaskSettings = TaskSettings(),
               physics: PhysicsSettings = PhysicsSettings()) -> EvalResult:
    """Replay the evaluation in a PyBullet GUI window in real time (needs a display).

    The same episode with visual shapes; a body with more than 16 visual boxes carries the extra ones
    on fixed links of 1e-6 kg, so a replay can drift from the headless evaluation in its last digits."""
    client = p.connect(p.GUI)
    if client < 0:
        raise RuntimeError("PyBullet could not open a GUI window")
    try:
        p.resetDebugVisualizerCamera(2.6, 0, -60, [0, 0, 0], physicsClientId=client)
        start = time.perf_counter()

        def pace(k: int, _xyz: np.ndarray) -> None:
            delay = k * task.control_period - (time.perf_counter() - start)
            if delay > 0:
                time.sleep(delay)

        episode = run_episode(plan, params, seed, task, client, physics, visual=True, on_control_step=pace)
        return score(episode, task, load_arena(task.arena))
    finally:
        p.disconnect(client)


__all__ = ["draw_text", "gui_rerun", "robot_picture", "write_png"]
