"""Arenas of the exploration task, as data: frozen dataclasses read from TOML.

An arena is a walled square centred on the world origin (z up, metres), its floor cut into
``tiles x tiles`` square tiles, with axis-aligned box obstacles standing on the floor and a start pose.
The packaged arenas live in ``asyncevo/task/arenas/*.toml`` (``side_obstacles``, the default, and
``empty``); :func:`load_arena` also takes the path of a user's own TOML file with the same keys::

    name = "my_arena"
    size = 2.0              # metres, inner side of the square
    tiles = 8               # tiles per side
    wall_height = 0.3       # metres
    wall_thickness = 0.05   # metres
    [start]
    x = 0.6                 # metres, where the chassis centre starts
    y = -0.6
    heading_deg = 180.0     # yaw of the body frame (0 = body +x along world +x)
    [[obstacles]]           # any number of blocks
    x = [-1.0, -0.5]        # metres, min and max
    y = [-0.5, 0.5]
    height = 0.15           # metres
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from asyncevo.errors import bom_note

START_CLEARANCE = 0.01  # metres kept between a robot's footprint and any wall or obstacle at its start


@dataclass(frozen=True)
class Obstacle:
    """A solid block on the floor: ``x`` and ``y`` are (min, max) in metres, ``height`` in metres."""

    x: tuple[float, float]
    y: tuple[float, float]
    height: float

    def __post_init__(self) -> None:
        if not (self.x[0] < self.x[1] and self.y[0] < self.y[1] and self.height > 0):
            raise ValueError(f"an obstacle needs x, y as (min, max) with min < max and height > 0, got {self}")

    @property
    def centre(self) -> tuple[float, float, float]:
        return ((self.x[0] + self.x[1]) / 2, (self.y[0] + self.y[1]) / 2, self.height / 2)

    @property
    def half_extents(self) -> tuple[float, float, float]:
        return ((self.x[1] - self.x[0]) / 2, (self.y[1] - self.y[0]) / 2, self.height / 2)


@dataclass(frozen=True)
class Arena:
    """A walled square arena (see the module docstring). Lengths in metres, heading in radians."""

    name: str
    size: float
    tiles: int
    wall_height: float
    wall_thickness: float
    obstacles: tuple[Obstacle, ...]
    start_xy: tuple[float, float]
    start_heading: float
    description: str = ""

    def __post_init__(self) -> None:
        if self.size <= 0 or self.tiles < 1 or self.wall_height <= 0 or self.wall_thickness <= 0:
            raise ValueError(f"arena {self.name!r}: size, tiles, wall_height, wall_thickness must be positive")
        h = self.half
        for ob in self.obstacles:
            if ob.x[0] < -h or ob.x[1] > h or ob.y[0] < -h or ob.y[1] > h:
                raise ValueError(f"arena {self.name!r}: obstacle {ob} reaches outside the {self.size} m square")
        x, y = self.start_xy
        if not (-h < x < h and -h < y < h) or self.blocked(np.array([[x, y]]))[0]:
            raise ValueError(f"arena {self.name!r}: start {self.start_xy} is outside the floor or inside an obstacle")

    @property
    def half(self) -> float:
        """Half the inner side (metres): the walls' inner faces are at +-half on x and y."""
        return self.size / 2

    @property
    def tile_size(self) -> float:
        return self.size / self.tiles

    @property
    def n_tiles(self) -> int:
        return self.tiles * self.tiles

    def blocked(self, xy: np.ndarray) -> np.ndarray:
        """Bool per point ``xy[..., 2]``: outside the walls or inside an obstacle."""
        xy = np.asarray(xy, dtype=np.float64)
        x, y = xy[..., 0], xy[..., 1]
        out = (np.abs(x) >= self.half) | (np.abs(y) >= self.half)
        for ob in self.obstacles:
            out |= (x > ob.x[0]) & (x < ob.x[1]) & (y > ob.y[0]) & (y < ob.y[1])
        return out

    def inaccessible_tiles(self) -> np.ndarray:
        """Bool ``(tiles, tiles)`` indexed ``[ix, iy]``: tiles whose centre lies inside an obstacle."""
        centres = (np.arange(self.tiles) + 0.5) * self.tile_size - self.half
        gx, gy = np.meshgrid(centres, centres, indexing="ij")
        return self.blocked(np.stack([gx, gy], axis=-1))

    def wall_boxes(self) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
        """The four walls as (centre, half extents) boxes in metres, inner faces at +-half."""
        h, t, zh = self.half, self.wall_thickness, self.wall_height / 2
        long = h + t
        return [
            ((h + t / 2, 0.0, zh), (t / 2, long, zh)),
            ((-h - t / 2, 0.0, zh), (t / 2, long, zh)),
            ((0.0, h + t / 2, zh), (long, t / 2, zh)),
            ((0.0, -h - t / 2, zh), (long, t / 2, zh)),
        ]

    def rect_clear(self, lo: np.ndarray, hi: np.ndarray, margin: float = 0.0) -> bool:
        """Whether the axis-aligned world rectangle ``lo..hi`` (metres) lies inside the walls and off
        every obstacle, with ``margin`` metres to spare."""
        if lo[0] - margin < -self.half or lo[1] - margin < -self.half:
            return False
        if hi[0] + margin > self.half or hi[1] + margin > self.half:
            return False
        for ob in self.obstacles:
            if lo[0] - margin < ob.x[1] and hi[0] + margin > ob.x[0] and lo[1] - margin < ob.y[1] and hi[1] + margin > ob.y[0]:
                return False
        return True

    def start_pose(self, footprint: tuple[float, float, float, float]) -> tuple[float, float, float]:
        """World (x, y, heading) of the chassis centre at the start, for a robot whose rest footprint
        is the body-frame rectangle ``(xmin, xmax, ymin, ymax)`` (metres).

        The start is ``start_xy`` unless the footprint, turned by ``start_heading``, would touch a wall or
        an obstacle (big robots at (0.6, -0.6) reach the block 0.1 m away); then it is the nearest point
        of a 5 mm grid around ``start_xy`` that leaves ``START_CLEARANCE`` all round. Deterministic.
        """
        corners = np.array([[footprint[0], footprint[2]], [footprint[0], footprint[3]],
                            [footprint[1], footprint[2]], [footprint[1], footprint[3]]])
        c, s = math.cos(self.start_heading), math.sin(self.start_heading)
        world = corners @ np.array([[c, s], [-s, c]])
        lo, hi = world.min(axis=0), world.max(axis=0)
        for offset in start_offsets():  # nearest first: usually the first few are tried
            x, y = self.start_xy[0] + float(offset[0]), self.start_xy[1] + float(offset[1])
            if self.rect_clear(lo + (x, y), hi + (x, y), START_CLEARANCE):
                return x, y, self.start_heading
        raise ValueError(f"arena {self.name!r}: no clear start within 0.5 m of {self.start_xy} for footprint {footprint}")


@lru_cache(maxsize=1)
def start_offsets() -> np.ndarray:
    """Offsets (metres, ``(N, 2)``) on a 5 mm grid within 0.5 m, nearest first (ties in a fixed order)."""
    k = np.arange(-100, 101)
    gx, gy = (a.ravel() for a in np.meshgrid(k, k, indexing="ij"))
    d2 = gx * gx + gy * gy
    keep = d2 <= 100 * 100
    order = np.lexsort((gy[keep], gx[keep], d2[keep]))
    return np.stack([gx[keep][order], gy[keep][order]], axis=1) * 0.005


def known_arenas() -> list[str]:
    """Names of the packaged arenas."""
    folder = resources.files("asyncevo.task") / "arenas"
    return sorted(entry.name[: -len(".toml")] for entry in folder.iterdir() if entry.name.endswith(".toml"))


def load_arena(name_or_path: str | Path) -> Arena:
    """A packaged arena by name (``side_obstacles``, ``empty``) or the arena in a TOML file at a path."""
    return _load_cached(str(name_or_path))


@lru_cache(maxsize=32)
def _load_cached(key: str) -> Arena:
    path = Path(key)
    if key in known_arenas():
        text = (resources.files("asyncevo.task") / "arenas" / f"{key}.toml").read_text()
        source = f"packaged arena {key}"
    elif path.is_dir():
        raise ValueError(f"arena file {key} is a directory; give an arena .toml file")
    elif path.is_file():
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f"arena file {key} cannot be read as text ({type(exc).__name__})") from None
        source = str(path)
    elif key.endswith(".toml") or "/" in key:
        raise ValueError(f"arena file {key} does not exist")
    else:
        raise ValueError(
            f"unknown arena {key!r}: known arenas are {', '.join(known_arenas())}; "
            "a path to your own arena TOML file works too"
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source} is not valid TOML ({exc}){bom_note(text)}") from None
    except RecursionError:
        raise ValueError(f"{source} nests tables or arrays too deeply to be an arena") from None
    return arena_from_dict(data, source)


DESCRIPTOR_BITS = 64  # the records keep the visited tiles as one 64-bit integer (record/schema.py)
SUPPORTED_TILES = math.isqrt(DESCRIPTOR_BITS)  # tiles per side the evaluators and records support


def _number(value: object, key: str, source: str) -> float:
    """A finite number (not a bool, a string or a list); a ValueError naming ``key`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{source}: {key} = {value!r} must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{source}: {key} = {value!r} must be finite")
    return value


def _pair(value: object, key: str, source: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ValueError(f"{source}: {key} = {value!r} must be exactly two numbers [min, max] (metres)")
    return _number(value[0], key, source), _number(value[1], key, source)


def _obstacles(data: dict, source: str, tiles: int) -> tuple[Obstacle, ...]:
    """The obstacles, each exactly x = [min, max], y = [min, max], height; at most one per tile: the
    task scores the floor tile by tile, so an arena is described at that resolution."""
    raw = data.get("obstacles", [])
    if not isinstance(raw, list) or not all(isinstance(o, dict) for o in raw):
        raise ValueError(f"{source}: obstacles must be [[obstacles]] tables")
    if len(raw) > tiles * tiles:
        raise ValueError(f"{source}: {len(raw)} obstacles; an arena of {tiles} x {tiles} tiles holds at most {tiles * tiles}")
    out = []
    for i, o in enumerate(raw):
        extra = set(o) - {"x", "y", "height"}
        if extra:
            raise ValueError(f"{source}: obstacle {i + 1} has unknown keys {sorted(extra)}; give x, y, height")
        if not {"x", "y", "height"} <= set(o):
            raise ValueError(f"{source}: obstacle {i + 1} needs x = [min, max], y = [min, max] and height")
        out.append(Obstacle(x=_pair(o["x"], f"obstacle {i + 1} x", source), y=_pair(o["y"], f"obstacle {i + 1} y", source),
                            height=_number(o["height"], f"obstacle {i + 1} height", source)))
    return tuple(out)


def arena_from_dict(data: dict, source: str = "arena") -> Arena:
    """An :class:`Arena` from the parsed TOML table (see the module docstring for the keys); every
    value is checked: finite numbers, ``tiles`` an integer the evaluators support, obstacles of
    exactly two coordinates per axis, no more obstacles than tiles."""
    allowed = {"name", "description", "size", "tiles", "wall_height", "wall_thickness", "start", "obstacles"}
    unknown = set(data) - allowed
    if unknown:
        raise ValueError(f"{source}: unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")
    try:
        start = data["start"]
        if not isinstance(start, dict):
            raise ValueError(f"{source}: start must be a [start] table with x, y (metres)")
        tiles = data.get("tiles", SUPPORTED_TILES)
        if isinstance(tiles, bool) or not isinstance(tiles, int) or tiles != SUPPORTED_TILES:
            raise ValueError(f"{source}: tiles = {tiles!r}; the evaluators and records support tiles = {SUPPORTED_TILES} "
                             f"({SUPPORTED_TILES} x {SUPPORTED_TILES} tiles in a {DESCRIPTOR_BITS}-bit descriptor)")
        return Arena(
            name=str(data["name"]),
            description=str(data.get("description", "")),
            size=_number(data.get("size", 2.0), "size", source),
            tiles=tiles,
            wall_height=_number(data.get("wall_height", 0.3), "wall_height", source),
            wall_thickness=_number(data.get("wall_thickness", 0.05), "wall_thickness", source),
            obstacles=_obstacles(data, source, tiles),
            start_xy=(_number(start["x"], "start.x", source), _number(start["y"], "start.y", source)),
            start_heading=math.radians(_number(start.get("heading_deg", 0.0), "start.heading_deg", source)),
        )
    except KeyError as exc:
        raise ValueError(f"{source}: the arena needs the key {exc.args[0]!r} (name, start.x, start.y; obstacles need x, y, height)") from None
    except (IndexError, TypeError) as exc:
        raise ValueError(f"{source}: malformed arena table ({type(exc).__name__}: {exc})") from None
