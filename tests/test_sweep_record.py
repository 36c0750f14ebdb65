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
    path.write_text("seeds = [1]\n[base]\n", encoding="utf-8")  # said by the table itself: every default
    assert Sweep.from_toml(path).base == {}
    path.write_text("seeds = [1]\nbase = 3\n", encoding="utf-8")
    with pytest.raises(UserError, match=r"needs base = .* or the scenario itself as a \[base\] table"):
        Sweep.from_toml(path)


def test_a_folder_where_the_record_goes_is_refused_before_any_run(tmp_path, capsys):
    out = tmp_path / "out"
    (out / SWEEP_RECORD).mkdir(parents=True)
    assert main(["sweep", str(small_sweep(tmp_path)), "--out", str(out)]) == 2
    assert f"{out / SWEEP_RECORD} is a folder where a file is to be written" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == [SWEEP_RECORD]  # no run started


def test_a_sweep_file_of_ones_own_named_sweep_toml_is_never_replaced(tmp_path, monkeypatch, capsys):
    """Only a record (its first line) makes a directory a sweep's: a researcher's own sweep.toml beside
    their notes is refused as --out, not overwritten."""
    proj = tmp_path / "proj"
    proj.mkdir()
    mine = "# my design, with notes\n" + small_sweep(tmp_path).read_text(encoding="utf-8")
    (proj / SWEEP_RECORD).write_text(mine, encoding="utf-8")
    (proj / "notes.txt").write_text("x", encoding="utf-8")
    monkeypatch.chdir(proj)
    assert main(["sweep", SWEEP_RECORD, "--out", "."]) == 2
    assert "sweep.toml is not a sweep record (a sweep file of yours?)" in capsys.readouterr().err
    assert (proj / SWEEP_RECORD).read_text(encoding="utf-8") == mine
    assert sorted(p.name for p in proj.iterdir()) == ["notes.txt", SWEEP_RECORD]


def test_values_toml_writes_otherwise_are_recorded_and_read_back(tmp_path):
    """A range axis (a Python sweep) is recorded as its list, an empty table as an inline table, an empty
    base as an empty [base]; a value TOML cannot hold is refused before anything is written."""
    base = Sweep.from_toml(small_sweep(tmp_path)).base
    sweep = Sweep(base=base, grid={"evolution.n_sync": range(1, 3)}, sets={"task.evaluator": "trivial", "stop.robots": 4,
                                                                        "cost.body": {}})
    again = Sweep.from_toml(_record_of(tmp_path, sweep))
    assert again.grid == {"evolution.n_sync": [1, 2]} and again.sets["cost.body"] == {}
    assert [(p.name, p.config) for p in again.points()] == [(p.name, p.config) for p in sweep.points()]
    assert Sweep.from_toml(_record_of(tmp_path, Sweep(base={}))).base == {}
    odd = Sweep(base=base, sets={"name": object()})
    with pytest.raises(UserError, match="sweep: set.name = <object .*> cannot be written to the sweep's record"):
        odd.run(tmp_path / "odd", progress=False)
    assert not (tmp_path / "odd").exists()


def _record_of(tmp_path: Path, sweep: Sweep) -> Path:
    path = tmp_path / "record.toml"
    path.write_text(sweep_toml(sweep), encoding="utf-8")
    return path


def test_readers_name_the_record_and_refuse_one_that_is_not_the_directory_s(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(small_sweep(tmp_path)), "--out", str(out), "--quiet"]) == 0
    text = (out / SWEEP_RECORD).read_text(encoding="utf-8")
    (out / SWEEP_RECORD).write_text(text.replace("seeds = [1, 2]", "seeds = [1]"), encoding="utf-8")  # edited
    with pytest.raises(UserError, match=r"is not the sweep of .* \(its summary's run n_sync=1__s2 is no point of it; the record edited\?\)"):
        asyncevo.load(out).sweep()
    (out / SWEEP_RECORD).write_text(text[:len(text) // 3], encoding="utf-8")  # truncated
    with pytest.raises(UserError, match="is a sweep directory's record, damaged or edited: running the sweep's own file"):
        asyncevo.load(out).sweep()
    only = tmp_path / "only"  # a sweep interrupted before its first run: the record alone
    only.mkdir()
    (only / SWEEP_RECORD).write_text(text, encoding="utf-8")
    assert main(["report", str(only)]) == 2
    assert f"finish it with: asyncevo sweep {only / SWEEP_RECORD} --out {only}" in capsys.readouterr().err
    with pytest.raises(UserError, match="is an unfinished sweep"):
        asyncevo.load(only)


def test_a_python_sweep_is_one_form_and_its_record_reruns_to_the_same_bytes(tmp_path):
    """Unsorted targets, integer levels, a range of seeds, nested or "key=value" settings: the Sweep holds
    one form (equal to its record's), so running its record leaves the summary and the record as they were."""
    base = Sweep.from_toml(small_sweep(tmp_path)).base
    sweep = Sweep(base=base, sets=["task.evaluator=trivial", "stop.robots=4", "evolution.pool_size=4", "learning.budget=12"],
                  grid={"evolution": {"n_sync": range(1, 3)}}, seeds=range(1, 3), levels=[0, 1], targets=[0.3, 0.2, 0.3])
    assert (sweep.grid, sweep.seeds, sweep.levels, sweep.targets) == ({"evolution.n_sync": [1, 2]}, [1, 2], [0.0, 1.0], [0.2, 0.3])
    out = tmp_path / "out"
    sweep.run(out, progress=False)
    record, summary = (out / SWEEP_RECORD).read_bytes(), (out / "summary.parquet").read_bytes()
    assert Sweep.from_toml(out / SWEEP_RECORD) == sweep
    Sweep.from_toml(out / SWEEP_RECORD).run(out, progress=False)
    assert (out / SWEEP_RECORD).read_bytes() == record and (out / "summary.parquet").read_bytes() == summary


def test_study_sweep_takes_only_a_record_that_holds_the_directory_s_runs(tmp_path):
    out = tmp_path / "out"
    assert main(["sweep", str(small_sweep(tmp_path)), "--out", str(out), "--quiet"]) == 0
    text = (out / SWEEP_RECORD).read_text(encoding="utf-8")
    (out / SWEEP_RECORD).write_text(text.replace('"stop.robots" = 8', '"stop.robots" = 5'), encoding="utf-8")
    with pytest.raises(UserError, match=r"sweep.toml is not the sweep of .*recorded with another config"):
        asyncevo.load(out).sweep()  # the same run names, other configs
    (out / SWEEP_RECORD).write_text(text.split("\n", 1)[1], encoding="utf-8")  # not a record: someone's own file
    assert asyncevo.load(out).sweep() is None


def test_set_values_reach_the_config_as_given_and_none_is_refused(tmp_path):
    base = Sweep.from_toml(small_sweep(tmp_path)).base
    quoted = Sweep(base=base, sets={"task.evaluator": "trivial", "name": 'say "hi" \\ there'})
    assert quoted.points()[0].config.name == 'say "hi" \\ there'  # it got its quotes doubled: '"say "hi" ..."'
    assert Sweep.from_toml(_record_of(tmp_path, quoted)).points()[0].config == quoted.points()[0].config
    with pytest.raises(UserError, match="sweep: set.name = None cannot be written to the sweep's record"):
        Sweep(base=base, sets={"name": None}).run(tmp_path / "none", progress=False)
    assert not (tmp_path / "none").exists()
