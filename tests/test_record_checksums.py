"""Records that prove themselves: every segment carries the sha256 of its bytes in its name, the
manifest the rows and sha256 of every table and the sha256 of every input file. A changed byte is
dropped and recomputed (segments of an unfinished run), restored from the checked segments (tables of
a complete run), or refused with one line (the config, an input file): a resumed run equals the
uninterrupted one or says why not."""

from __future__ import annotations

import json
import shutil
from importlib import resources
from pathlib import Path

import polars as pl
import pytest

from asyncevo.cli import main
from asyncevo.record.store import SEGMENT_DIGEST, file_sha256, segment_intact
from engine_helpers import trivial_toml

TABLES = ("evaluations", "robots", "pool", "trajectories", "unfinished")
RUN = ["--quiet", "--no-report", "--executor", "inline", "--flush-rows", "20"]


def run_cli(*argv: str) -> int:
    return main(list(argv))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    ws = tmp_path_factory.mktemp("checksums")
    arena = ws / "arena.toml"
    arena.write_text((resources.files("asyncevo.task") / "arenas" / "side_obstacles.toml").read_text())
    (ws / "cfg.toml").write_text(trivial_toml(24).replace('[task]', f'[task]\narena = "{arena}"'))
    (ws / "other.toml").write_text(trivial_toml(24).replace("seed = 1", "seed = 9"))
    assert run_cli("run", str(ws / "cfg.toml"), "--out", str(ws / "ref"), *RUN) == 0
    assert run_cli("run", str(ws / "other.toml"), "--out", str(ws / "other"), *RUN) == 0
    return ws


def same_tables(a: Path, b: Path) -> None:
    for t in TABLES:
        assert pl.read_parquet(a / f"{t}.parquet").equals(pl.read_parquet(b / f"{t}.parquet")), t


def crashed_copy(ref: Path, dst: Path, keep: int) -> Path:
    """``ref`` as a crash after its first ``keep`` evaluation segments left it: status running, no tables."""
    shutil.copytree(ref, dst)
    for table in TABLES:
        (dst / f"{table}.parquet").unlink()
    for seg in sorted((dst / "segments").glob("evaluations-*.parquet"))[keep:]:
        seg.unlink()
    manifest = json.loads((dst / "manifest.json").read_text())
    manifest.update(status="running", counts={})
    manifest.pop("tables")
    (dst / "manifest.json").write_text(json.dumps(manifest))
    return dst


def flip_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def test_segments_are_named_by_their_checksum_and_the_manifest_holds_every_table(runs):
    ref = runs / "ref"
    segments = sorted((ref / "segments").glob("*.parquet"))
    assert len([s for s in segments if s.name.startswith("evaluations-")]) >= 3
    for seg in segments:
        assert seg.name.split(".")[1] == file_sha256(seg)[:SEGMENT_DIGEST] and segment_intact(seg)
    manifest = json.loads((ref / "manifest.json").read_text())
    assert set(manifest["tables"]) == set(TABLES)
    for table, entry in manifest["tables"].items():
        assert entry == {"rows": pl.read_parquet(ref / f"{table}.parquet").height, "sha256": file_sha256(ref / f"{table}.parquet")}
    assert manifest["inputs"]["task.arena"]["sha256"] == file_sha256(runs / "arena.toml")


def test_a_flipped_byte_in_a_checkpoint_segment_is_dropped_and_recomputed_to_identical_tables(runs, tmp_path, capsys):
    out = crashed_copy(runs / "ref", tmp_path / "crashed", keep=3)
    victim = sorted((out / "segments").glob("evaluations-*.parquet"))[1]
    flip_byte(victim)
    assert not segment_intact(victim)
    assert run_cli("resume", str(out), "--quiet", "--executor", "inline") == 0
    assert f"dropped torn segment(s) {victim.name}" in capsys.readouterr().out
    same_tables(out, runs / "ref")


def test_a_flipped_byte_in_a_complete_table_is_refused_by_readers_and_restored_by_resume(runs, tmp_path, capsys):
    out = tmp_path / "flipped"
    shutil.copytree(runs / "ref", out)
    flip_byte(out / "evaluations.parquet")
    capsys.readouterr()
    assert run_cli("report", str(out)) == 2
    assert "evaluations.parquet is not the table this run wrote" in capsys.readouterr().err
    assert run_cli("resume", str(out), "--quiet") == 0
    assert "rewritten from its segments" in capsys.readouterr().out
    same_tables(out, runs / "ref")


@pytest.mark.parametrize("table", ["pool", "trajectories", "unfinished", "robots", "evaluations"])
@pytest.mark.parametrize("damage", ["truncated", "foreign"])
def test_every_table_truncated_or_from_another_run_is_caught_and_restored(runs, tmp_path, capsys, table, damage):
    out = tmp_path / "damaged"
    shutil.copytree(runs / "ref", out)
    path = out / f"{table}.parquet"
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:
        shutil.copy(runs / "other" / f"{table}.parquet", path)
    capsys.readouterr()
    assert run_cli("report", str(out)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and table in err[0], err
    assert run_cli("resume", str(out), "--quiet") == 0
    assert f"{out}: {table}.parquet" in capsys.readouterr().out
    same_tables(out, runs / "ref")


def test_a_damaged_segment_of_a_complete_run_cannot_restore_a_damaged_table(runs, tmp_path, capsys):
    out = tmp_path / "both"
    shutil.copytree(runs / "ref", out)
    flip_byte(out / "pool.parquet")
    flip_byte(sorted((out / "segments").glob("pool-*.parquet"))[0])
    before = {p.name: p.read_bytes() for p in out.glob("*.parquet")}
    assert run_cli("resume", str(out), "--quiet") == 2
    err = capsys.readouterr().err
    assert "fails its checksum" in err and "nothing was changed" in err
    assert {p.name: p.read_bytes() for p in out.glob("*.parquet")} == before


def test_a_truncated_config_is_refused_by_resume_and_report(runs, tmp_path, capsys):
    for status in ("complete", "running"):
        out = tmp_path / status
        shutil.copytree(runs / "ref", out) if status == "complete" else crashed_copy(runs / "ref", out, keep=2)
        (out / "config.toml").write_text((out / "config.toml").read_text()[:40])
        capsys.readouterr()
        assert run_cli("resume", str(out), "--quiet") == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "config.toml was changed after the run started" in err[0], err


def test_an_arena_file_edited_after_the_run_is_refused_and_the_report_keeps_the_runs_arena(runs, tmp_path, capsys):
    from asyncevo.record.rundir import RunDir
    from asyncevo.report.run_report import run_arena
    from asyncevo.task.arena import load_arena

    arena = runs / "arena.toml"
    original = arena.read_text()
    crashed = crashed_copy(runs / "ref", tmp_path / "crashed", keep=2)
    try:
        arena.write_text(original.replace("size = 2.0", "size = 3.0"))
        capsys.readouterr()
        assert run_cli("resume", str(crashed), "--quiet") == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"task.arena = '{arena}' was changed after" in err[0], err
        assert run_cli("verify", str(runs / "ref")) == 2
        assert run_arena(RunDir(runs / "ref")).size == load_arena("side_obstacles").size  # the run's arena, not the edit
    finally:
        arena.write_text(original)
    assert run_cli("resume", str(crashed), "--quiet", "--executor", "inline") == 0
    same_tables(crashed, runs / "ref")
