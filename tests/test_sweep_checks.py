"""sweep_checks: a Sweep made in Python is checked as a sweep file is (seeds, grid, variants, levels and
targets), each a one-line UserError naming the value, before anything is planned or written."""

from __future__ import annotations

from pathlib import Path

import re

import pytest

from asyncevo.errors import UserError
from asyncevo.sweep import Sweep
from asyncevo.sweep_checks import check_design


@pytest.mark.parametrize("kwargs, message", [
    ({"grid": {"cluster.cores": []}}, 'grid."cluster.cores" must be a non-empty list of values, not []'),
    ({"grid": {"cluster.cores": 8}}, 'grid."cluster.cores" must be a non-empty list of values, not 8'),
    ({"grid": {"cluster.cores": "8"}}, "not '8'"),
    ({"grid": [("cluster.cores", [1])]}, "grid must be a dict"),
    ({"seeds": []}, "seeds must be a non-empty list of non-negative integers, not []"),
    ({"seeds": "1-2"}, "not '1-2'"),
    ({"seeds": [1, -3]}, "seeds: -3"),
    ({"seeds": [1.5]}, "seeds: 1.5"),
    ({"variants": {"a": 1}}, "variants.a must be a table of overrides"),
    ({"targets": []}, "targets"),
])
def test_a_sweep_made_in_python_is_checked_as_its_file_would_be(kwargs, message):
    with pytest.raises(UserError, match=f"^Sweep: .*{re.escape(message)}"):
        Sweep(base={}, **kwargs)


def test_a_good_sweep_passes_and_ranges_are_lists_of_values():
    sweep = Sweep(base={}, grid={"evolution.n_sync": range(1, 3)}, seeds=range(1, 4))
    assert len(sweep.points()) == 6


def test_a_sweep_file_and_a_sweep_share_the_rule(tmp_path: Path):
    scenario = tmp_path / "s.toml"
    scenario.write_text("[stop]\nrobots = 9\n")
    (tmp_path / "w.toml").write_text('base = "s.toml"\nseeds = []\n')
    with pytest.raises(UserError, match="w.toml: seeds must be a non-empty list"):
        Sweep.from_toml(tmp_path / "w.toml")
    with pytest.raises(UserError, match=r"^here: grid\.\"k\""):
        check_design("here", [1], {"k": []}, {})


@pytest.mark.parametrize("obstacle", ["answer.parquet", "time_to_target.parquet", "summary.parquet"])
def test_a_folder_where_a_sweep_writes_a_file_is_refused_before_any_run(tmp_path: Path, obstacle):
    from engine_helpers import trivial_toml

    scenario = tmp_path / "cfg.toml"
    scenario.write_text(trivial_toml(12))
    out = tmp_path / "s"
    (out / obstacle).mkdir(parents=True)
    with pytest.raises(UserError, match=f"sweep {out}: {out / obstacle} is a folder where a file is to be written"):
        Sweep.from_base(scenario, grid={"evolution.n_sync": [1, 8]}, sets={"stop.robots": 9}).run(out, progress=False)
    assert sorted(p.name for p in out.iterdir()) == [obstacle]  # no run started


def test_an_answer_written_in_part_leaves_no_old_file_beside_new_ones(tmp_path: Path, monkeypatch):
    import polars as pl

    from asyncevo.report import build

    (tmp_path / "answer.csv").write_text("an old answer")
    table = pl.DataFrame({"a": [1]})
    answer = build.Answer.__new__(build.Answer)
    object.__setattr__(answer, "table", table)
    object.__setattr__(answer, "ttt", table)

    def refuse(self, path, *args, **kwargs):
        raise PermissionError(13, "Permission denied", str(path))
    monkeypatch.setattr(pl.DataFrame, "write_parquet", refuse)
    assert build.write_answer(answer, tmp_path) == []
    assert not (tmp_path / "answer.csv").exists()


def test_a_point_directory_without_its_manifest_is_named_with_the_fix(tmp_path: Path):
    from engine_helpers import trivial_toml

    scenario = tmp_path / "cfg.toml"
    scenario.write_text(trivial_toml(12))
    sweep = Sweep.from_base(scenario, grid={"evolution.n_sync": [1, 8]}, sets={"stop.robots": 9})
    out = tmp_path / "s"
    name = sweep.points()[0].name
    (out / name / "segments").mkdir(parents=True)
    (out / name / "config.toml").write_text("")  # a creation torn before its manifest: the run clears it
    sweep.run(out, progress=False)
    (out / name / "manifest.json").unlink()  # damaged since
    with pytest.raises(UserError, match=f"{out / name} holds files but no manifest.json .*move it away, or restore its manifest"):
        sweep.run(out, progress=False)


def test_a_grid_value_naming_a_missing_arena_is_refused_before_any_run(tmp_path: Path):
    from engine_helpers import trivial_toml

    scenario = tmp_path / "cfg.toml"
    scenario.write_text(trivial_toml(12))
    out = tmp_path / "s"
    sweep = Sweep.from_base(scenario, grid={"task.arena": ["empty", "../x/y.toml"]}, sets={"stop.robots": 9})
    with pytest.raises(UserError, match=r"sweep point arena=.*: task.arena = '../x/y.toml': arena file ../x/y.toml does not exist"):
        sweep.run(out, progress=False)
    assert not out.exists() or not any(out.iterdir())


def test_an_interrupted_sweep_says_how_to_finish_it(tmp_path: Path, monkeypatch):
    from engine_helpers import trivial_toml

    from asyncevo.interrupts import Interrupted

    scenario = tmp_path / "cfg.toml"
    scenario.write_text(trivial_toml(12))
    sweep = Sweep.from_base(scenario, grid={"evolution.n_sync": [1, 8]}, sets={"stop.robots": 9})

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(Sweep, "_run_locked", interrupted)
    with pytest.raises(Interrupted) as caught:
        sweep.run(tmp_path / "s", progress=False)
    assert caught.value.note == (f"the runs finished so far are kept in {tmp_path / 's'}; run the same sweep again "
                                 "to finish it (its interrupted runs resume)")
