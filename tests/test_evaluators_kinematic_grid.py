"""The obstacles on the tile grid: the tile walk finds exactly what testing every obstacle finds, and the
kernel on crowded arenas equals the numpy model bit for bit."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from asyncevo.body import decode, random_genome
from asyncevo.body.geometry import SENSOR_RANGE
from asyncevo.control.elman import n_params
from asyncevo.evaluators import EvalRequest, EvalResult, TaskSettings
from asyncevo.evaluators import kinematic_grid as kg
from asyncevo.evaluators.kinematic import simulate
from asyncevo.evaluators.kinematic_jit import simulate_jit
from asyncevo.seeding import SeedTree
from asyncevo.task.arena import load_arena


def same(a: EvalResult, b: EvalResult) -> bool:
    return (
        a.fitness == b.fitness and a.moved == b.moved and a.sim_time == b.sim_time and a.steps == b.steps
        and np.array_equal(a.descriptor, b.descriptor) and np.array_equal(a.trajectory, b.trajectory)
    )


def random_requests(n: int, seed: int, task: TaskSettings) -> list[EvalRequest]:
    rng = SeedTree(seed).rng("test", "bodies")
    out: list[EvalRequest] = []
    while len(out) < n:
        plan = decode(random_genome(rng))
        if plan.viable:
            out.append(EvalRequest(plan, rng.uniform(-1, 1, n_params(*plan.controller_shape)), seed=len(out), task=task))
    return out


def crowded_arena(tmp: Path, seed: int, tiles: int = 8, share: float = 0.8) -> str:
    """An arena TOML with a block on about ``share`` of its tiles (random sizes, some reaching into
    the next tile, random heights above and below the sensors), the start's corner kept free."""
    rng = np.random.default_rng(seed)
    size, t = 2.0, 2.0 / tiles
    blocks = []
    for ix in range(tiles):
        for iy in range(tiles):
            x0, y0 = -1.0 + ix * t, -1.0 + iy * t
            if (x0 > 0.0 and y0 < -0.25) or rng.random() > share:  # the start's quarter stays open
                continue
            w, h = rng.uniform(0.02, 0.6 * t, 2)
            if rng.random() < 0.2:
                w = min(rng.uniform(t, 1.5 * t), 1.0 - x0 - 1e-3 if x0 + 1.5 * t > 1.0 else 1.5 * t)
            bx = x0 + rng.uniform(0, t - min(w, t))
            by = y0 + rng.uniform(0, t - h)
            if rng.random() < 0.15:  # exactly on the tile lines
                bx, w = x0, t
            bx1 = min(bx + w, 1.0)
            x, y, z = [float(bx), float(bx1)], [float(by), float(by + h)], float(rng.choice([0.02, 0.05, 0.15, 0.3]))
            blocks.append(f"[[obstacles]]\nx = {x!r}\ny = {y!r}\nheight = {z!r}\n")
    path = tmp / f"crowded_{seed}.toml"
    path.write_text(f'name = "crowded_{seed}"\nsize = {size}\ntiles = {tiles}\n[start]\nx = 0.6\ny = -0.6\nheading_deg = 180.0\n\n'
                    + "\n".join(blocks))
    assert len(load_arena(str(path)).obstacles) >= kg.GRID_MIN_OBSTACLES
    return str(path)


def _rays(rng: np.random.Generator, n: int) -> np.ndarray:
    """Ray origins and unit directions (n, 4): random, on tile lines, along the axes and diagonals."""
    o = rng.uniform(-1.0, 1.0, (n, 2))
    o[: n // 4] = np.round(o[: n // 4] * 4) / 4  # on tile corners and lines
    a = rng.uniform(-math.pi, math.pi, n)
    a[n // 4 : n // 2] = rng.integers(-4, 4, n // 4) * (math.pi / 4)  # axes and diagonals
    d = np.stack([np.cos(a), np.sin(a)], axis=1)
    d[np.abs(d) < 1e-15] = 0.0
    return np.concatenate([o, d], axis=1)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_tile_walk_finds_the_nearest_hit_of_all_obstacles(tmp_path: Path, seed: int) -> None:
    arena = load_arena(crowded_arena(tmp_path, seed))
    obs, start, listed, use_grid = kg.arena_grid(arena)
    assert use_grid and len(listed) >= len(obs)
    rng = np.random.default_rng(seed)
    below = rng.random((len(obs), 1)) < 0.7
    rays = _rays(rng, 4000)
    with np.errstate(divide="ignore"):
        for ox, oy, dx, dy in rays:
            inv_x, inv_y = 1.0 / dx, 1.0 / dy
            walls = min((math.copysign(arena.half, dx) - ox) * inv_x, (math.copysign(arena.half, dy) - oy) * inv_y)
            args = (ox, oy, dx, dy, inv_x, inv_y, 0, obs, below, start, listed)
            walk = kg.ray_hit(walls, *args, True, arena.tiles, arena.tile_size, arena.half)
            every = kg.ray_hit(walls, *args, False, arena.tiles, arena.tile_size, arena.half)
            if every <= SENSOR_RANGE:
                assert walk == every
            else:
                assert not walk <= SENSOR_RANGE


def test_the_near_obstacles_are_all_that_a_footprint_can_touch(tmp_path: Path) -> None:
    arena = load_arena(crowded_arena(tmp_path, 4))
    obs, start, listed, _ = kg.arena_grid(arena)
    rng = np.random.default_rng(4)
    body = np.array([0.01, -0.02, 0.12, 0.07, math.hypot(0.13, 0.09)])
    mark, near, every = np.full(len(obs), -1), np.empty(len(obs), dtype=np.int64), np.arange(len(obs))
    hits = 0
    for k in range(5000):
        x, y, yaw = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi)
        r = body[kg.B_R]
        n = kg.near_obstacles(x - r, x + r, y - r, y + r, start, listed, True, arena.tiles, arena.tile_size, mark, k, near)
        assert len(set(near[:n])) == n
        for o in range(len(obs)):  # every obstacle the pre-check passes is among the near ones
            if abs(x - obs[o, 4]) < obs[o, 6] + r and abs(y - obs[o, 5]) < obs[o, 7] + r:
                assert o in near[:n]
        got = kg.collides(x, y, yaw, body, obs, near, n, arena.half)
        assert got == kg.collides(x, y, yaw, body, obs, every, len(obs), arena.half)
        hits += got
    assert 0 < hits < 5000


def _first_free(old: tuple, new: tuple, body, obs, near, n, half) -> tuple:
    """``kinematic.move``'s rule for one pose, one test per pose: ``new`` if free, else the first free
    slide (x and yaw, y and yaw, x, y, yaw), else ``old``."""
    if not kg.collides(*new, body, obs, near, n, half):
        return new
    for m in range(5):
        cand = (new[0] if m in (0, 2) else old[0], new[1] if m in (1, 3) else old[1], new[2] if m in (0, 1, 4) else old[2])
        if not kg.collides_exact(*cand, body, obs, near, n, half):
            return cand
    return old


def test_move_pose_is_the_first_free_slide(tmp_path: Path) -> None:
    arena = load_arena(crowded_arena(tmp_path, 7))
    obs, _, _, _ = kg.arena_grid(arena)
    rng = np.random.default_rng(7)
    body = np.array([0.03, -0.01, 0.12, 0.05, math.hypot(0.15, 0.06)])
    near = np.empty(len(obs), dtype=np.int64)
    n = kg.every_obstacle(near)
    assert near.tolist() == list(range(len(obs)))
    seen = set()
    for _ in range(20000):
        old = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi))
        new = (old[0] + rng.normal(0, 0.03), old[1] + rng.normal(0, 0.03), old[2] + rng.normal(0, 0.3))
        want = _first_free(old, new, body, obs, near, n, arena.half)
        got = kg.move_pose(*old, *new, body, obs, near, n, arena.half)
        assert got == want
        seen.add(tuple(a is b for a, b in zip(want, new)) + (want == old,))
    assert len(seen) >= 6  # free, every slide and stuck all occur


def test_the_kernel_equals_the_numpy_model_on_crowded_arenas(tmp_path: Path) -> None:
    for seed in (5, 6):
        task = TaskSettings(arena=crowded_arena(tmp_path, seed), stop_if_still_after=20.0, duration=20.0)
        reqs = random_requests(16, seed, task)
        for legged in (False, True):
            group = [r for r in reqs if (r.body.n_legs > 0) == legged]
            ref = simulate([r.body for r in group], [r.params for r in group], [r.seed for r in group], task)
            got = simulate_jit([r.body for r in group], [r.params for r in group], [r.seed for r in group], task,
                               arithmetic="numpy")  # the oracle's bits
            bad = [i for i, (a, b) in enumerate(zip(ref, got)) if not same(a, b)]
            assert not bad, f"{len(bad)} of {len(group)} differ"


def test_few_obstacles_are_tested_all_and_tiles_list_what_touches_them() -> None:
    arena = load_arena("side_obstacles")
    obs, start, listed, use_grid = kg.arena_grid(arena)
    assert not use_grid and obs.shape == (2, 8)
    lists = [set(listed[start[c]:start[c + 1]]) for c in range(arena.tiles ** 2)]
    # block 0 covers tiles x 0..1, y 2..5 and touches x 2 and y 1, 6 along its edges (within SLACK)
    assert all(0 in lists[ix * 8 + iy] for ix in range(0, 3) for iy in range(1, 7))
    assert not any(0 in lists[ix * 8 + iy] for ix in range(3, 8) for iy in range(8))
