"""Sweeps: points, parallel runs, skipping complete runs, the summary."""

import json
import tomllib
from pathlib import Path

import polars as pl
import pytest

from asyncevo.cli import main
from asyncevo.errors import UserError
from asyncevo.sweep import Sweep

ROOT = Path(__file__).resolve().parents[1]


def sweep_file(tmp_path: Path, evaluator: str = "trivial", extra: str = "") -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(
        f'base = "{ROOT / "scenarios" / "quickstart.toml"}"\nseeds = [1, 2]\nlevels = [0.05, 0.5]\n'
        f'[set]\n"task.evaluator" = "{evaluator}"\n"stop.robots" = 8\n"learning.budget" = 20\n"evolution.pool_size" = 4\n'
        f'[grid]\n"evolution.n_sync" = [1, 4]\n"cluster.cores" = [2, 8, 16, 64]\n{extra}'
    )
    return path


def test_points_cover_the_grid_and_seeds(tmp_path):
    points = Sweep.from_toml(sweep_file(tmp_path)).points()
    assert len(points) == 16
    assert {p.seed for p in points} == {1, 2}
    assert {(p.config.n_sync, p.config.cluster.cores) for p in points} == {(n, m) for n in (1, 4) for m in (2, 8, 16, 64)}
    assert len({p.name for p in points}) == 16


def test_bad_sweep_files(tmp_path):
    bad = tmp_path / "b.toml"
    bad.write_text('base = "nope.toml"\n')
    with pytest.raises(UserError, match="does not exist"):
        Sweep.from_toml(bad)
    with pytest.raises(UserError, match="sweep point n_sync=9__s1: .*n_sync = 9 must be <="):
        Sweep.from_base(ROOT / "scenarios" / "quickstart.toml", sets={"evolution.pool_size": 4}, grid={"evolution.n_sync": [9]}).points()
    bad.write_text('base = "x.toml"\ncolour = 3\n')
    with pytest.raises(UserError, match="unknown key colour"):
        Sweep.from_toml(bad)


def test_sweep_runs_in_parallel_resumes_and_summarises(tmp_path, capsys):
    path = sweep_file(tmp_path, evaluator="kinematic")
    out = tmp_path / "out"
    # first all but two of it (as if interrupted), by hand in this process: the sweep runs the last two
    # side by side, each in its own process (--jobs 2), and leaves the complete ones as they are
    from asyncevo.runner import run

    sweep = Sweep.from_toml(path)
    for p in sweep.points()[:14]:
        run(p.config, out / p.name, executor="inline")
    before = {p: (out / p / "manifest.json").stat().st_mtime_ns for p in [q.name for q in sweep.points()[:14]]}
    assert main(["sweep", str(path), "--out", str(out), "--jobs", "2"]) == 0
    text = capsys.readouterr().out
    assert "14 already complete, 2 to run" in text
    assert {p: (out / p / "manifest.json").stat().st_mtime_ns for p in before} == before  # not redone
    summary = pl.read_parquet(out / "summary.parquet")
    assert summary.height == 16
    for col in ("evolution.n_sync", "cluster.cores", "seed", "final_fitness", "best_fitness", "robots", "evaluations",
                "virtual_makespan_s", "mean_core_utilisation", "t_to_0.05", "t_to_0.5", "wall_clock_s"):
        assert col in summary.columns, col
    assert (summary["robots"] == 8).all()
    assert main(["sweep", str(path), "--out", str(out)]) == 0
    assert "16 already complete, 0 to run" in capsys.readouterr().out


def test_shipped_sweeps_are_valid():
    n_by_m = Sweep.from_toml(ROOT / "scenarios" / "sweeps" / "n_by_cores.toml").points()
    assert len(n_by_m) == 4 * 4 * 5
    assert all(p.config.task.evaluator == "kinematic" for p in n_by_m)
    variants = Sweep.from_toml(ROOT / "scenarios" / "sweeps" / "paper_variants.toml").points()
    assert len(variants) == 5 * 15
    assert {p.variant for p in variants} == {"sgo", "ago", "sgw", "agw", "anw"}


def test_sweep_targets_reach_the_summary_and_the_answer_table(tmp_path, capsys):
    path = tmp_path / "t.toml"
    path.write_text(f'base = "{ROOT / "scenarios" / "quickstart.toml"}"\nseeds = [1]\ntargets = [0.3, 0.99]\n'
                    '[set]\n"task.evaluator" = "trivial"\n"stop.robots" = 8\n"learning.budget" = 12\n"evolution.pool_size" = 4\n'
                    '[grid]\n"evolution.n_sync" = [1, 4]\n')
    assert Sweep.from_toml(path).targets == [0.3, 0.99]
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 0
    assert "answer table" in capsys.readouterr().out
    summary = pl.read_parquet(out / "summary.parquet")
    assert summary["t_mean_to_0.99"].null_count() == 2  # never reached: censored, kept as null, not dropped
    assert summary["t_mean_to_0.3"].null_count() == 0
    answer = pl.read_csv(out / "answer.csv")
    assert sorted(set(answer["target"].to_list())) == [0.3, 0.99]
    never = answer.filter((pl.col("target") == 0.99) & (pl.col("signal") == "mean"))
    assert never["censored"].to_list() == [2] and never["best_n"].is_null().all()
    bad = tmp_path / "b.toml"
    bad.write_text(f'base = "{ROOT / "scenarios" / "quickstart.toml"}"\ntargets = "high"\n')
    with pytest.raises(UserError, match="targets = .high.: give a non-empty list of fitness values"):
        Sweep.from_toml(bad)


def test_a_sweep_into_another_designs_out_is_refused_and_nothing_is_touched(tmp_path):
    # the same --out, a grid value changed (n_sync=4 runs would silently fall out of the summary) or a
    # [set] value changed (the old runs, same names, would be skipped as if they were the new design's)
    base = ROOT / "scenarios" / "quickstart.toml"
    sets = {"task.evaluator": "trivial", "stop.robots": 6, "learning.budget": 12, "evolution.pool_size": 4}
    out = tmp_path / "out"
    Sweep.from_base(base, seeds=[1], sets=sets, grid={"evolution.n_sync": [1, 4]}).run(out, progress=False)
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    with pytest.raises(UserError, match="holds run n_sync=4__s1, which is no point of this sweep file"):
        Sweep.from_base(base, seeds=[1], sets=sets, grid={"evolution.n_sync": [1, 2]}).run(out, progress=False)
    with pytest.raises(UserError, match="run n_sync=1__s1 was recorded with another config"):
        Sweep.from_base(base, seeds=[1], sets={**sets, "stop.robots": 8}, grid={"evolution.n_sync": [1, 4]}).run(out, progress=False)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == before
    assert not (out / "n_sync=2__s1").exists()
    (out / "n_sync=1__s2").write_text("mine")  # a file where a new point's run would go: refused, kept
    with pytest.raises(UserError, match="n_sync=1__s2 is a file where the sweep keeps run n_sync=1__s2; move it away"):
        Sweep.from_base(base, seeds=[1, 2], sets=sets, grid={"evolution.n_sync": [1, 4]}).run(out, progress=False)
    assert (out / "n_sync=1__s2").read_text() == "mine"
    (out / "n_sync=1__s2").unlink()
    more = Sweep.from_base(base, seeds=[1, 2], sets=sets, grid={"evolution.n_sync": [1, 4]}).run(out, progress=False)
    assert more.height == 4  # more replicates of the same design: the recorded runs kept, the new ones added


def test_a_rerun_with_no_answer_leaves_no_older_answer_behind(tmp_path):
    # targets dropped from the sweep file (the runs the same): the default rule finds no target here, so
    # the answer.csv of the first targets must go, not stand beside a summary that no longer has them
    base = ROOT / "scenarios" / "quickstart.toml"
    sets = {"task.evaluator": "trivial", "stop.robots": 6, "learning.budget": 12, "evolution.pool_size": 4}
    out = tmp_path / "out"
    Sweep.from_base(base, seeds=[1], sets=sets, grid={"evolution.n_sync": [1, 4]}, targets=[0.01]).run(out, progress=False)
    assert (out / "answer.csv").is_file()
    summary = Sweep.from_base(base, seeds=[1], sets=sets, grid={"evolution.n_sync": [1, 4]}).run(out, progress=False)
    assert "t_mean_to_0.01" not in summary.columns
    assert not any((out / name).exists() for name in ("answer.csv", "answer.parquet", "time_to_target.parquet"))


def test_a_sweep_into_a_run_directory_is_refused_before_anything_is_written(tmp_path):
    from asyncevo.config import config_from_dict, parse_toml
    from asyncevo.runner import run as run_study
    from engine_helpers import trivial_toml

    run_dir = tmp_path / "run"
    run_study(config_from_dict(parse_toml(trivial_toml(8), run_dir)), run_dir)
    before = sorted(p.name for p in run_dir.iterdir())
    with pytest.raises(UserError, match="is a run directory, not a sweep's"):
        Sweep.from_toml(sweep_file(tmp_path)).run(run_dir, progress=False)
    assert sorted(p.name for p in run_dir.iterdir()) == before


def test_a_sweep_into_a_directory_of_other_files_is_refused_and_they_are_kept(tmp_path):
    # a folder holding someone else's files (one named summary.parquet among them): a sweep must not write
    # its runs beside them, nor its summary over theirs
    base = ROOT / "scenarios" / "quickstart.toml"
    sets = {"task.evaluator": "trivial", "stop.robots": 6, "learning.budget": 12, "evolution.pool_size": 4}
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "data").mkdir()
    with pytest.raises(UserError, match=r"sweep output .*mine is not empty and holds no sweep \(data, notes.txt\)"):
        Sweep.from_base(base, seeds=[1], sets=sets, grid={"evolution.n_sync": [1, 4]}).run(out, progress=False)
    assert sorted(p.name for p in out.iterdir()) == ["data", "notes.txt"] and (out / "notes.txt").read_text() == "mine"
    empty = tmp_path / "empty"
    empty.mkdir()
    assert Sweep.from_base(base, seeds=[1], sets=sets, grid={"evolution.n_sync": [1, 4]}).run(empty, progress=False).height == 2


def test_when_every_run_of_a_sweep_fails_it_does_not_say_the_others_are_complete(tmp_path, monkeypatch):
    import importlib

    sweep_module = importlib.import_module("asyncevo.sweep")  # the module, not the package's asyncevo.sweep function

    def fail(config, out, progress=None):
        raise RuntimeError("injected")

    monkeypatch.setattr(sweep_module, "_run_point", fail)
    base = ROOT / "scenarios" / "quickstart.toml"
    sets = {"task.evaluator": "trivial", "stop.robots": 6, "learning.budget": 12, "evolution.pool_size": 4}
    with pytest.raises(UserError) as err:
        Sweep.from_base(base, seeds=[1], sets=sets, grid={"evolution.n_sync": [1, 4]}).run(tmp_path / "out", progress=False)
    assert "2 of 2 runs failed" in str(err.value) and "the others are complete" not in str(err.value)


def test_a_summary_row_leaves_what_the_run_did_not_record_missing(tmp_path):
    """A manifest without the wall clock or the counts (hand-edited, another program's) gives nulls, not
    made-up zeros; the counts the tables hold are counted from them."""
    from engine_helpers import run_trivial, small_config

    from asyncevo.sweep import run_summary, summarise

    out = tmp_path / "run"
    run_trivial(small_config(stop={"robots": 8}), out)
    full = run_summary(out, [0.05])
    assert full["wall_clock_s"] >= 0.0 and full["virtual_makespan_s"] > 0.0 and full["evaluations"] > 0
    manifest = json.loads((out / "manifest.json").read_text())
    for key in ("evaluations", "virtual_makespan_s", "mean_core_utilisation", "robots_finished"):
        manifest["counts"].pop(key)
    manifest.pop("wall_clock_s")
    (out / "manifest.json").write_text(json.dumps(manifest))
    row = run_summary(out, [0.05])
    assert row["wall_clock_s"] is None and row["virtual_makespan_s"] is None and row["mean_core_utilisation"] is None
    assert row["evaluations"] == full["evaluations"] and isinstance(row["robots"], int) and row["robots"] > 0
    point = type("P", (), {"name": "run", "variant": "v", "seed": 3, "values": {}})()
    table = summarise(tmp_path, [point], [0.05])
    assert table.schema["wall_clock_s"] == pl.Float64 and table["wall_clock_s"].null_count() == 1


@pytest.mark.parametrize("line, said", [
    ("targets = [0.2, 5.0]", "targets = \\[0.2, 5.0\\]: 5.0 is not a fitness value"),
    ("targets = [inf]", "targets = \\[inf\\]: inf is not a fitness value"),
    ("targets = []", "targets = \\[\\]: give a non-empty list of fitness values"),
    ("levels = [0.1, nan]", "levels = \\[0.1, nan\\]: nan is not a fitness value"),
    ("levels = [-0.5]", "levels = \\[-0.5\\]: -0.5 is not a fitness value"),
    ('levels = ["0.2"]', "levels = \\['0.2'\\]: '0.2' is not a number"),
])
def test_targets_and_levels_outside_the_fitness_range_are_refused_naming_the_value(tmp_path, line, said):
    """A fitness is a fraction of the tiles visited: a target or level outside 0..1 is never reached, so
    it is a slip to name, not a column of nulls; the same rule for a sweep file and a Sweep made in Python."""
    bad = tmp_path / "b.toml"
    bad.write_text(f'base = "{ROOT / "scenarios" / "quickstart.toml"}"\n{line}\n')
    with pytest.raises(UserError, match=f"sweep {bad}: {said}.*e.g."):
        Sweep.from_toml(bad)
    name = line.split(" = ")[0]
    with pytest.raises(UserError, match=f"Sweep: {name}=.*{said.split(': ', 1)[1]}"):
        Sweep.from_base(ROOT / "scenarios" / "quickstart.toml", **{name: tomllib.loads(line)[name]})
    assert Sweep.from_base(ROOT / "scenarios" / "quickstart.toml", targets=[0.0, 1.0], levels=[]).targets == [0.0, 1.0]


def test_nested_set_and_variant_tables_give_the_points_of_dotted_keys(tmp_path):
    """``[set]`` and ``[variants.X]`` as nested tables (``task.evaluator = ...`` unquoted) or quoted dotted
    keys are the same sweep (Sweep.from_toml(...).points() refused the nested form: 'config key task must
    be a [task] table'), and so is ``sets`` as ``key=value`` strings."""
    base = f'base = "{ROOT / "scenarios" / "quickstart.toml"}"\nseeds = [1]\n'
    dotted, nested = tmp_path / "dotted.toml", tmp_path / "nested.toml"
    dotted.write_text(base + '[set]\n"task.evaluator" = "trivial"\n"stop.robots" = 4\n'
                      '[variants.w]\n"evolution.removal" = "worst"\n[variants.o]\n"evolution.removal" = "oldest"\n')
    nested.write_text(base + '[set]\ntask.evaluator = "trivial"\nstop.robots = 4\n'
                      '[variants.w]\nevolution.removal = "worst"\n[variants.o]\nevolution.removal = "oldest"\n')
    points = [(p.name, p.config) for p in Sweep.from_toml(dotted).points()]
    assert [(p.name, p.config) for p in Sweep.from_toml(nested).points()] == points
    assert [p.config.task.evaluator for p in Sweep.from_toml(nested).points()] == ["trivial", "trivial"]
    as_strings = Sweep(base=Sweep.from_toml(dotted).base, sets=["task.evaluator=trivial", "stop.robots=4"],
                       variants={"w": {"evolution.removal": "worst"}, "o": {"evolution.removal": "oldest"}})
    assert [(p.name, p.config) for p in as_strings.points()] == points
