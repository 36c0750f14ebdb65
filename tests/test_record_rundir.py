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


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    from asyncevo.cli import main
    from engine_helpers import trivial_toml

    ws = tmp_path_factory.mktemp("manifest_fields")
    (ws / "good.toml").write_text(trivial_toml(10))
    assert main(["run", str(ws / "good.toml"), "--out", str(ws / "run"), "--quiet", "--no-report", "--executor", "inline"]) == 0
    return ws / "run"


@pytest.mark.parametrize("command, status", [("resume", "complete"), ("resume", "interrupted"), ("report", "complete")])
@pytest.mark.parametrize("field, value", [("counts", "x"), ("inputs", 5), ("tables", [1]), ("status", ["complete"]), ("config_hash", 7)])
def test_a_manifest_field_of_the_wrong_kind_is_a_one_line_error_and_nothing_is_written(finished_run, tmp_path, capsys,
                                                                                        command, field, value, status):
    """A manifest edited by hand (or by another program) with a field of another JSON kind than asyncevo
    writes is refused where it is read, naming the field, for every command; the run is left as it was."""
    import shutil

    from asyncevo.cli import main

    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    manifest = json.loads((run / "manifest.json").read_text())
    manifest.update(status=status)
    manifest[field] = value
    (run / "manifest.json").write_text(json.dumps(manifest))
    before = {p.name: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    argv = ["resume", str(run), "--quiet", "--executor", "inline"] if command == "resume" else ["report", str(run), "--out", str(tmp_path / "r.html")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"manifest.json: {field} = {json.dumps(value)} is not a JSON" in err and "damaged" in err, err
    assert {p.name: p.read_bytes() for p in run.rglob("*") if p.is_file()} == before


def test_a_recorded_number_is_the_manifests_or_none_and_a_wrong_one_is_an_error(finished, tmp_path):
    run = RunDir(finished)
    counts = run.manifest["counts"]
    assert run.recorded("evaluations", "counts") == float(counts["evaluations"]) > 0
    assert run.recorded("wall_clock_s") == float(run.manifest["wall_clock_s"])
    assert run.recorded("no_such_count", "counts") is None and run.recorded("no_such_key") is None
    copy = copy_files(finished, tmp_path / "copy")
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["counts"]["evaluations"] = "12"
    manifest.pop("wall_clock_s")
    (copy / "manifest.json").write_text(json.dumps(manifest))
    damaged = RunDir(copy)
    assert damaged.recorded("wall_clock_s") is None  # not recorded: no made-up 0
    with pytest.raises(UserError, match='manifest.json: counts.evaluations = "12" is not a JSON number.*damaged'):
        damaged.recorded("evaluations", "counts")
