"""RunDir, the one reader of a run directory: manifest, hash-checked config, schema-checked tables."""

from __future__ import annotations

import json

import polars as pl
import pytest

from asyncevo.errors import UserError
from asyncevo.record.rundir import RunDir
from asyncevo.record.schema import CONSOLIDATED
from engine_helpers import run_trivial, small_config


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("rundir") / "run"
    run_trivial(small_config(stop={"robots": 8}), out)
    return out


def copy_files(run, to):
    """A copy of the run directory's files (not its segments)."""
    to.mkdir()
    for f in run.iterdir():
        if f.is_file():
            (to / f.name).write_bytes(f.read_bytes())
    return to


def test_a_finished_run_reads_through_rundir(finished):
    run = RunDir(finished)
    assert run.complete and run.require_complete() is run
    assert run.config.seed == 3 and run.config.evolution.pool_size == 6
    for name, schema in CONSOLIDATED.items():
        frame = run.table(name)
        assert {c: frame.schema[c] for c in schema} == schema
    assert run.table("robots") is run.table("robots")  # read once
    run.drop_tables()
    assert run.table("pool").height > 0


def test_a_changed_config_is_refused(finished, tmp_path):
    copy = copy_files(finished, tmp_path / "copy")
    (copy / "config.toml").write_text((finished / "config.toml").read_text() + "\n# edited\n")
    with pytest.raises(UserError, match="changed after the run started"):
        RunDir(copy).config


def test_a_missing_or_foreign_table_gets_one_clear_error(finished, tmp_path):
    copy = copy_files(finished, tmp_path / "copy")
    (copy / "pool.parquet").unlink()
    with pytest.raises(UserError, match="has no pool.parquet; is the run complete"):
        RunDir(copy).table("pool")
    pl.read_parquet(finished / "robots.parquet").drop("fitness").write_parquet(copy / "robots.parquet")
    with pytest.raises(UserError, match="robots.parquet is not the table this run wrote"):
        RunDir(copy).table("robots")  # the manifest's sha256 catches it first
    with pytest.raises(UserError, match="robots.parquet has no column fitness"):
        RunDir(copy).table("robots", checksum=False)
    pl.read_parquet(finished / "trajectories.parquet").with_columns(pl.col("x").cast(pl.Float32)).write_parquet(copy / "trajectories.parquet")
    with pytest.raises(UserError, match="column x is Float32, expected Float64"):
        RunDir(copy).table("trajectories", checksum=False)
    (copy / "evaluations.parquet").write_bytes(b"not parquet")
    with pytest.raises(UserError, match="is not a readable parquet file"):
        RunDir(copy).table("evaluations", checksum=False)


def test_not_a_run_directory_and_an_unfinished_run(tmp_path):
    with pytest.raises(UserError, match="does not exist"):
        RunDir(tmp_path / "nowhere")
    with pytest.raises(UserError, match="is not a run directory"):
        RunDir(tmp_path)
    (tmp_path / "manifest.json").write_text(json.dumps({"status": "running"}))
    with pytest.raises(UserError, match="not a complete run .status 'running'.; finish it first with: asyncevo resume"):
        RunDir(tmp_path).require_complete()
    (tmp_path / "manifest.json").write_text("[1, 2]")
    with pytest.raises(UserError, match="is not a JSON object"):
        RunDir(tmp_path).manifest
