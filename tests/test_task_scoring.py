"""Scoring shared by every evaluator: tiles, descriptor, fitness, 180-point trajectories."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from asyncevo.evaluators.protocol import N_TRAJECTORY_POINTS
from asyncevo.task.arena import load_arena
from asyncevo.task.scoring import fitness, mark_visited, resample_trajectory, tile_index, visited_matrix

ARENA = load_arena("side_obstacles")


def test_tile_index_is_floor_over_quarter_metres_plus_four_clipped() -> None:
    coords = np.array([-1.2, -1.0, -0.76, -0.75, -0.01, 0.0, 0.24, 0.25, 0.99, 1.0, 3.0])
    assert tile_index(coords, ARENA).tolist() == [0, 0, 0, 1, 3, 4, 4, 5, 7, 7, 7]


@given(st.floats(-5, 5, allow_nan=False))
def test_tile_index_matches_the_formula(x: float) -> None:
    assert int(tile_index(x, ARENA)) == min(max(int(np.floor(x / 0.25 + 4)), 0), 7)


def test_descriptor_and_fitness() -> None:
    xy = np.array([[0.6, -0.6], [0.6, -0.61], [0.3, -0.6], [-0.9, -0.9]])
    d = visited_matrix(xy, ARENA)
    assert d.shape == (8, 8) and d.dtype == bool
    assert d[6, 1] and d[5, 1] and d[0, 0] and d.sum() == 3
    assert fitness(d) == 3 / 64


def test_mark_visited_batched_equals_single() -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1, 1, (30, 5, 2))
    batch = np.zeros((5, 8, 8), dtype=bool)
    for t in range(30):
        mark_visited(batch, pts[t], ARENA)
    for b in range(5):
        assert np.array_equal(batch[b], visited_matrix(pts[:, b], ARENA))


def test_resample_180_points_holds_the_last_position() -> None:
    times = np.arange(101) * 0.1  # stopped after 10 s
    xy = np.stack([np.linspace(0, 1, 101), np.zeros(101)], axis=1)
    traj = resample_trajectory(times, xy, 60.0)
    assert traj.shape == (N_TRAJECTORY_POINTS, 2)
    assert traj[0].tolist() == [0.0, 0.0] and traj[-1].tolist() == [1.0, 0.0]
    k = np.linspace(0, 60, 180)
    assert np.allclose(traj[k <= 10, 0], k[k <= 10] / 10)
    assert np.all(traj[k > 10, 0] == 1.0)
