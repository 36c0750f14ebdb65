"""A sweep directory's record of its sweep (asyncevo.sweep_record): sweep.toml, a sweep file that reads back
as the same sweep and runs it again."""

import os
from pathlib import Path

import pytest

import asyncevo
from asyncevo.cli import main
from asyncevo.errors import UserError
from asyncevo.sweep import Sweep
from asyncevo.sweep_record import SWEEP_RECORD, sweep_toml

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios" / "sweeps").glob("*.toml"))


def small_sweep(tmp_path: Path, extra: str = "") -> Path:
    path = tmp_path / "design.toml"
    path.write_text(
        f'base = "{ROOT / "scenarios" / "quickstart.toml"}"\nseeds = [1, 2]\nlevels = [0.05, 0.5]\ntargets = [0.2]\n'
        '[set]\n"task.evaluator" = "trivial"\n"stop.robots" = 8\n"learning.budget" = 12\n"evolution.pool_size" = 4\n'
        f'[grid]\n"evolution.n_sync" = [1, 4]\n{extra}'
    )
    return path


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_the_record_of_each_shipped_sweep_reads_back_as_the_same_sweep(path, tmp_path):
    sweep = Sweep.from_toml(path)
    record = tmp_path / SWEEP_RECORD
    record.write_text(sweep_toml(sweep), encoding="utf-8")
    again = Sweep.from_toml(record)
    assert again == sweep  # base, grid, variants, seeds, fixed settings, levels and targets
    assert [(p.name, p.config) for p in again.points()] == [(p.name, p.config) for p in sweep.points()]
    assert sweep_toml(again) == sweep_toml(sweep)  # the same sweep, the same bytes


def test_a_sweep_records_itself_and_its_record_runs_it_again(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(small_sweep(tmp_path)), "--out", str(out)]) == 0
    record, summary = (out / SWEEP_RECORD).read_bytes(), (out / "summary.parquet").read_bytes()
    assert record.startswith(b"# The sweep this directory was last run with")
    assert Sweep.from_toml(out / SWEEP_RECORD) == Sweep.from_toml(small_sweep(tmp_path))
    monkeypatch.chdir(out)  # as the record's first lines say
    capsys.readouterr()
    assert main(["sweep", SWEEP_RECORD, "--out", "."]) == 0
    assert "4 runs, 4 already complete, 0 to run" in capsys.readouterr().out
    assert (out / SWEEP_RECORD).read_bytes() == record and (out / "summary.parquet").read_bytes() == summary
    study = asyncevo.load(out)
    assert study.sweep() == Sweep.from_toml(out / SWEEP_RECORD)
    os.remove(out / SWEEP_RECORD)  # a directory from before the record
    assert asyncevo.load(out).sweep() is None


def test_the_record_is_written_before_the_first_run(tmp_path, monkeypatch):
    """An interrupted sweep says what it was; and a directory holding only its record is the sweep's own."""
    import importlib

    sweep_module = importlib.import_module("asyncevo.sweep")  # (the attribute asyncevo.sweep is the API's function)
    out = tmp_path / "out"

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_module, "_run_point", interrupted)
    with pytest.raises(KeyboardInterrupt):
        Sweep.from_toml(small_sweep(tmp_path)).run(out, progress=False)
    assert sorted(p.name for p in out.iterdir()) == [SWEEP_RECORD]
    monkeypatch.undo()
    Sweep.from_toml(small_sweep(tmp_path)).run(out, progress=False)  # not "holds no sweep"
    assert (out / "summary.parquet").is_file()


def test_a_base_table_finds_its_relative_input_files_beside_the_sweep_file(tmp_path):
    arena = (ROOT / "asyncevo" / "task" / "arenas" / "side_obstacles.toml").read_text(encoding="utf-8")
    (tmp_path / "mine.toml").write_text(arena, encoding="utf-8")
    path = tmp_path / "inline.toml"
    path.write_text('seeds = [1]\n[base]\nseed = 1\n[base.task]\nevaluator = "trivial"\narena = "mine.toml"\n', encoding="utf-8")
    assert Sweep.from_toml(path).base["task"]["arena"] == str((tmp_path / "mine.toml").resolve())
    path.write_text("seeds = [1]\n[base]\n", encoding="utf-8")
    with pytest.raises(UserError, match=r"\[base\] holds no settings"):
        Sweep.from_toml(path)
    path.write_text("seeds = [1]\nbase = 3\n", encoding="utf-8")
    with pytest.raises(UserError, match=r"needs base = .* or the scenario itself as a \[base\] table"):
        Sweep.from_toml(path)


def test_a_folder_where_the_record_goes_is_refused_before_any_run(tmp_path, capsys):
    out = tmp_path / "out"
    (out / SWEEP_RECORD).mkdir(parents=True)
    assert main(["sweep", str(small_sweep(tmp_path)), "--out", str(out)]) == 2
    assert f"{out / SWEEP_RECORD} is a folder where a file is to be written" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == [SWEEP_RECORD]  # no run started
