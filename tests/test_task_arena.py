"""Arenas as data: packaged TOML arenas, user files, validation, start poses."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from asyncevo.task.arena import Arena, known_arenas, load_arena


def test_packaged_arenas_are_listed_and_load() -> None:
    assert {"side_obstacles", "empty"} <= set(known_arenas())
    for name in known_arenas():
        arena = load_arena(name)
        assert isinstance(arena, Arena) and arena.name == name


def test_side_obstacles_is_the_issue_layout() -> None:
    arena = load_arena("side_obstacles")
    assert arena.size == 2.0 and arena.tiles == 8 and arena.tile_size == 0.25
    assert arena.start_xy == (0.6, -0.6)
    assert math.isclose(arena.start_heading, math.pi)
    assert [ob.height for ob in arena.obstacles] == [0.15, 0.15]
    blocked = arena.inaccessible_tiles()
    assert blocked.sum() == 16
    expected = np.zeros((8, 8), dtype=bool)
    expected[[0, 1, 6, 7], 2:6] = True
    assert np.array_equal(blocked, expected)


def test_empty_has_no_obstacles() -> None:
    arena = load_arena("empty")
    assert arena.obstacles == () and arena.inaccessible_tiles().sum() == 0


def test_unknown_name_lists_known_ones_and_mentions_paths() -> None:
    with pytest.raises(ValueError) as err:
        load_arena("no_such_arena")
    message = str(err.value)
    assert "side_obstacles" in message and "empty" in message and "path" in message


def test_user_toml_file(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(
        'name = "mine"\nsize = 4.0\ntiles = 8\n[start]\nx = 0.0\ny = 0.0\nheading_deg = 90\n'
        "[[obstacles]]\nx = [1.0, 1.5]\ny = [-1.5, 1.5]\nheight = 0.2\n"
    )
    arena = load_arena(path)
    assert arena.name == "mine" and arena.tile_size == 0.5 and len(arena.obstacles) == 1
    assert math.isclose(arena.start_heading, math.pi / 2)
    assert load_arena(str(path)) == arena


@pytest.mark.parametrize(
    "body, fragment",
    [
        ('name = "x"\n[start]\nx = 0.6\ny = -0.6\n[[obstacles]]\nx = [0.5, 1.2]\ny = [0, 0.5]\nheight = 0.1\n', "outside"),
        ('name = "x"\n[start]\nx = 0.7\ny = 0.0\n[[obstacles]]\nx = [0.5, 1.0]\ny = [-0.5, 0.5]\nheight = 0.1\n', "start"),
        ('name = "x"\ncolour = "red"\n[start]\nx = 0\ny = 0\n', "unknown keys"),
        ('name = "x"\n', "needs the key 'start'"),
        ('name = "x"\ntiles = 6\n[start]\nx = 0\ny = 0\n', "tiles = 6; the evaluators and records support tiles = 8"),
        ('name = "x"\ntiles = 1.5\n[start]\nx = 0\ny = 0\n', "tiles = 1.5; the evaluators"),
        ('name = "x"\ntiles = 100000\n[start]\nx = 0\ny = 0\n', "tiles = 100000; the evaluators"),
        ('name = "x"\nsize = inf\n[start]\nx = 0\ny = 0\n', "size = inf must be finite"),
        ('name = "x"\nsize = "big"\n[start]\nx = 0\ny = 0\n', "size = 'big' must be a number"),
        ('name = "x"\n[start]\nx = nan\ny = 0\n', "start.x = nan must be finite"),
        ('name = "x"\n[start]\nx = 0\ny = 0\n[[obstacles]]\nx = [0.5, 0.6, 0.7]\ny = [0, 0.5]\nheight = 0.1\n', "exactly two numbers"),
        ('name = "x"\n[start]\nx = 0\ny = 0\n' + "[[obstacles]]\nx = [0.5, 0.6]\ny = [0.5, 0.6]\nheight = 0.1\n" * 65, "65 obstacles; an arena of 8 x 8 tiles holds at most 64"),
        ('name = "x"\n' + "a = " + "[" * 3000 + "]" * 3000 + "\n", "nests tables or arrays too deeply"),
    ],
)
def test_bad_arena_files_fail_loudly(tmp_path: Path, body: str, fragment: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(body)
    with pytest.raises(ValueError, match=fragment):
        load_arena(path)


def test_missing_file_is_an_error() -> None:
    with pytest.raises(ValueError, match="does not exist"):
        load_arena("/nonexistent/arena.toml")


def test_start_pose_clears_big_footprints() -> None:
    arena = load_arena("side_obstacles")
    small = arena.start_pose((-0.05, 0.05, -0.05, 0.05))
    assert small == (0.6, -0.6, arena.start_heading)
    for fp in [(-0.18, 0.18, -0.18, 0.18), (-0.1, 0.25, -0.2, 0.1)]:
        x, y, heading = arena.start_pose(fp)
        corners = np.array([[fp[0], fp[2]], [fp[1], fp[3]]])
        c, s = math.cos(heading), math.sin(heading)
        world = corners @ np.array([[c, s], [-s, c]]) + (x, y)
        assert arena.rect_clear(world.min(axis=0), world.max(axis=0), margin=0.009)
        assert math.hypot(x - 0.6, y + 0.6) < 0.2


def test_an_arena_file_saved_with_a_byte_order_mark_is_named_as_such(tmp_path: Path) -> None:
    """As a config file: TOML has no BOM, and the error says so and how to save the file."""
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + b'name = "x"\n[start]\nx = 0\ny = 0\n')
    with pytest.raises(ValueError, match="is not valid TOML .*it starts with a byte-order mark .*without a BOM"):
        load_arena(path)
    path.write_bytes(b'name = "x"\n[start\n')  # malformed without a BOM: no such note
    with pytest.raises(ValueError) as err:
        load_arena(path)
    assert "byte-order" not in str(err.value)
