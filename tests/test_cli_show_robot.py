"""``asyncevo show robot``: a PNG rendered by PyBullet, and clean errors."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from asyncevo.cli import main
from asyncevo.evaluators.pybullet.render import draw_text, write_png


def read_png(path: Path) -> np.ndarray:
    """Decode the PNGs that write_png makes (8-bit RGB, filter 0)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, size = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        assert struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])[0] == zlib.crc32(kind + body) & 0xFFFFFFFF
        if kind == b"IHDR":
            size = struct.unpack(">II", body[:8])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    w, h = size
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + 3 * w)
    assert np.all(raw[:, 0] == 0)
    return raw[:, 1:].reshape(h, w, 3)


def test_png_writer_round_trips(tmp_path: Path) -> None:
    img = np.random.default_rng(0).integers(0, 256, (7, 5, 3), dtype=np.uint8)
    write_png(tmp_path / "x.png", img)
    assert np.array_equal(read_png(tmp_path / "x.png"), img)


def test_text_is_drawn() -> None:
    img = np.zeros((20, 100, 3), dtype=np.uint8)
    draw_text(img, "SEED 12: OK", 1, 1, scale=2)
    assert img.any() and img[:, :, 0].max() == 255


@pytest.mark.slow
def test_show_robot_writes_a_picture(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "robot.png"
    assert main(["show", "robot", "--seed", "6", "--out", str(out), "--size", "240"]) == 0
    img = read_png(out)
    assert img.shape == (240, 240, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50  # a rendered scene, not a blank
    assert (img[..., 1] > 150).sum() > 0 and "fitness" in capsys.readouterr().out


def test_gui_without_display_is_a_clean_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["show", "robot", "--seed", "1", "--out", str(tmp_path / "r.png"), "--gui"]) == 2
    assert "display" in capsys.readouterr().err


@pytest.mark.parametrize("args, fragment", [
    (["--out", "robot.jpg"], ".png"),
    (["--out", "/no/such/dir/r.png"], "does not exist"),
    (["--out", "r.png", "--arena", "moon"], "known arenas"),
    (["--out", "r.png", "--seed", "-1"], "non-negative"),
])
def test_bad_arguments(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                       args: list[str], fragment: str) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["show", "robot", *args]) == 2
    assert fragment in capsys.readouterr().err


@pytest.mark.slow
def test_show_robot_moving_draws_until_a_robot_moves(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "robot.png"
    assert main(["show", "robot", "--seed", "12", "--moving", "--out", str(out), "--size", "128"]) == 0
    assert read_png(out).shape == (128, 128, 3) and ", moved" in capsys.readouterr().out


@pytest.mark.slow
def test_show_recorded_robot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import polars as pl

    from engine_helpers import run_trivial, small_config

    run = tmp_path / "run"
    run_trivial(small_config(stop={"robots": 4}), run)
    robots = pl.read_parquet(run / "robots.parquet").filter(pl.col("best_params").is_not_null())
    robot_id = int(robots["robot_id"][0])
    missing = int(pl.read_parquet(run / "robots.parquet")["robot_id"].max()) + 1
    out = tmp_path / "r.png"
    assert main(["show", "robot", "--run", str(run), "--robot", str(robot_id), "--out", str(out), "--size", "128"]) == 0
    assert read_png(out).shape == (128, 128, 3)
    assert main(["show", "robot", "--run", str(run), "--robot", str(missing), "--out", str(out)]) == 2
    assert "no such robot_id" in capsys.readouterr().err
    assert main(["show", "robot", "--run", str(run), "--out", str(out)]) == 2


def test_a_recorded_robot_that_is_not_there_is_one_line_before_pybullet_speaks(tmp_path: Path) -> None:
    """Importing PyBullet prints its build banner: the checks of --run/--robot come first, so the error is
    the process's only line (a fresh process: this one has PyBullet imported already)."""
    import subprocess
    import sys

    from engine_helpers import run_trivial, small_config

    run = tmp_path / "run"
    run_trivial(small_config(stop={"robots": 2}), run)
    for extra in (["--run", str(run), "--robot", "99999"], ["--robot", "1"]):
        done = subprocess.run([sys.executable, "-m", "asyncevo", "show", "robot", *extra, "--out", str(tmp_path / "r.png")],
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 2
        assert done.stdout == "" and len(done.stderr.splitlines()) == 1, done.stderr
        assert "pybullet" not in done.stderr.lower()
