"""Scoring of the exploration task, shared by every evaluator.

- tile index of a coordinate: ``floor(coord / tile_size + tiles / 2)`` clipped to ``0..tiles-1``
  (``floor(coord / 0.25 + 4)`` in 0..7 for the 2 m, 8 x 8 arenas);
- behavioural descriptor: bool ``(tiles, tiles)`` matrix of visited tiles, indexed ``[ix, iy]``;
- fitness: distinct tiles visited / ``tiles**2`` (inaccessible tiles count in the denominator, as in
  the reference: 48/64 = 0.75 is the best possible in ``side_obstacles``);
- trajectory: 180 points (x, y) at the times ``k * duration / 179``, k = 0..179, linearly
  interpolated between the positions recorded at every control step; after an evaluation that stopped
  early (not moved) the robot holds its last position.

Evaluators record the position of the chassis centre (the body-frame origin) at t = 0 and after every
control step; the tiles visited are the tiles of those positions.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from asyncevo.protocols import N_TRAJECTORY_POINTS
from asyncevo.task.arena import Arena


def tile_index(coord: np.ndarray | float, arena: Arena) -> np.ndarray:
    """Tile index (int, ``0..tiles-1``) of coordinates in metres (x and y alike), any shape."""
    raw = np.floor(np.asarray(coord, dtype=np.float64) / arena.tile_size + arena.tiles / 2)
    return np.clip(raw, 0, arena.tiles - 1).astype(np.int64)


def visited_matrix(xy: np.ndarray, arena: Arena) -> np.ndarray:
    """Bool ``(tiles, tiles)`` ``[ix, iy]``: the tiles of the positions ``xy`` (shape ``(T, 2)``, metres)."""
    pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    out = np.zeros((arena.tiles, arena.tiles), dtype=bool)
    out[tile_index(pts[:, 0], arena), tile_index(pts[:, 1], arena)] = True
    return out


def mark_visited(visited: np.ndarray, xy: np.ndarray, arena: Arena) -> None:
    """Batched, in place: ``visited[b, ix, iy] = True`` for positions ``xy[b] = (x, y)`` (shape ``(B, 2)``)."""
    b = np.arange(visited.shape[0])
    visited[b, tile_index(xy[:, 0], arena), tile_index(xy[:, 1], arena)] = True


def fitness(descriptor: np.ndarray) -> float:
    """Distinct tiles visited / number of tiles."""
    d = np.asarray(descriptor, dtype=bool)
    return float(d.sum()) / d.size


def resample_trajectory(times: np.ndarray, xy: np.ndarray, duration: float, n: int = N_TRAJECTORY_POINTS) -> np.ndarray:
    """``(n, 2)`` positions at ``k * duration / (n - 1)`` from samples ``xy[T, 2]`` taken at ``times[T]``
    (seconds, increasing); linear interpolation, the last sample held after ``times[-1]``."""
    t = np.asarray(times, dtype=np.float64)
    pts = np.asarray(xy, dtype=np.float64)
    if t.ndim != 1 or pts.shape != (t.size, 2) or t.size == 0:
        raise ValueError(f"resample_trajectory needs times (T,) and xy (T, 2), got {t.shape} and {pts.shape}")
    query = np.linspace(0.0, duration, n)
    return np.stack([np.interp(query, t, pts[:, 0]), np.interp(query, t, pts[:, 1])], axis=1)


def resample_batch(xy: np.ndarray, n_recorded: np.ndarray, control_period: float, duration: float,
                   n: int = N_TRAJECTORY_POINTS) -> np.ndarray:
    """Batched :func:`resample_trajectory` for samples every ``control_period`` s from t = 0:
    ``xy[B, T, 2]`` with ``n_recorded[b]`` valid samples in row b (the rest ignored); returns ``(B, n, 2)``."""
    out = np.empty((xy.shape[0], n, 2))
    for b in range(xy.shape[0]):
        k = int(n_recorded[b])
        out[b] = resample_trajectory(np.arange(k) * control_period, xy[b, :k], duration, n)
    return out


def fitness_values_problem(values: Any, empty_ok: bool = False) -> str | None:
    """Why ``values`` is not a list of fitness values (numbers, finite, from 0 to 1: a fitness is the
    fraction of tiles visited), None when it is: the one rule for targets and levels, wherever given."""
    if not isinstance(values, (list, tuple)) or (not values and not empty_ok):
        return "give a non-empty list of fitness values" if not empty_ok else "give a list of fitness values"
    for v in values:
        if not isinstance(v, numbers.Real) or isinstance(v, (bool, np.bool_)):
            return f"{v!r} is not a number"
        if not (math.isfinite(v) and 0.0 <= v <= 1.0):
            return f"{v!r} is not a fitness value (a finite fraction of the tiles visited, from 0 to 1)"
    return None
