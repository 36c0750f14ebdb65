"""Design warnings: they fire on a stop too early for N to matter, too few replicates and N compared
across different M only, and stay quiet on every shipped scenario and sweep."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import pytest

from asyncevo import design
from asyncevo.config import load_config
from asyncevo.sweep import Sweep

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml")) + sorted((ROOT / "scenarios" / "paper").glob("*.toml"))
SWEEPS = sorted((ROOT / "scenarios" / "sweeps").glob("*.toml"))


def cfg(*sets: str):
    return load_config(ROOT / "scenarios" / "paper" / "ago.toml", sets=list(sets))


def test_pool_updates_by_hand():
    assert design.pool_updates(40, 25, 25, "fill") == 1  # the case: N = 1 and N = 25 gave identical runs
    assert design.pool_updates(75, 25, 25, "fill") == 3
    assert design.pool_updates(24, 25, 1, "fill") == 0
    assert design.pool_updates(50, 25, 25, "breed") == 2


def test_stop_too_early_for_n_to_matter():
    (w,) = design.config_warnings(cfg("stop.robots=25"))
    assert "stop.robots = 25 <= P = 25" in w and "warmup = \"fill\"" in w
    (w,) = design.config_warnings(cfg("stop.robots=40"))
    assert "only 1 time(s)" in w and "at least 75" in w
    assert design.config_warnings(cfg("stop.robots=75")) == []
    assert design.config_warnings(cfg("stop.robots=0", "stop.evaluations=1000")) == []  # the number of updates is not known
    (w,) = design.config_warnings(cfg("stop.robots=40", "evolution.warmup=\"breed\""))
    assert "only 1 time(s)" in w


def test_too_few_replicates_and_confounded_n():
    (w,) = design.replicate_warnings({"a": 3, "b": 5})
    assert "fewer than 4 runs" in w and "fewest: 3" in w
    assert design.replicate_warnings({"a": 3}) == []  # nothing is compared
    confounded = [{"evolution.n_sync": 1, "cluster.cores": 8}, {"evolution.n_sync": 25, "cluster.cores": 64}]
    (w,) = design.confound_warnings(confounded)
    assert "no two groups differ in N alone" in w and "8, 64" in w
    assert design.confound_warnings(confounded + [{"evolution.n_sync": 25, "cluster.cores": 8}]) == []


def test_sweep_points_warn(tmp_path):
    sweep = Sweep.from_base(ROOT / "scenarios" / "paper" / "ago.toml", sets={"task.evaluator": "kinematic", "stop.robots": 40},
                            variants={"a": {"evolution.n_sync": 1, "cluster.cores": 8}, "b": {"evolution.n_sync": 25, "cluster.cores": 64}}, seeds=[1, 2])
    warnings = design.points_warnings(sweep.points())
    assert len(warnings) == 3, warnings
    assert any("only 1 time(s)" in w for w in warnings) and any("fewer than 4" in w for w in warnings)
    assert any("N alone" in w for w in warnings)


def test_print_warnings_is_the_one_printer_of_run_and_sweep(capsys):
    import io

    sweep = Sweep.from_base(ROOT / "scenarios" / "paper" / "ago.toml", sets={"task.evaluator": "kinematic", "stop.robots": 40},
                            variants={"a": {"evolution.n_sync": 1, "cluster.cores": 8}, "b": {"evolution.n_sync": 25, "cluster.cores": 64}}, seeds=[1, 2])
    points = sweep.points()
    stream = io.StringIO()
    printed = design.print_warnings(points, "sweep", stream)
    assert printed == design.points_warnings(points)
    assert stream.getvalue().splitlines() == [f"asyncevo sweep: warning: {w}" for w in printed]
    config = cfg("stop.robots=40")
    assert design.print_warnings(config, "run") == design.config_warnings(config)
    assert capsys.readouterr().err.splitlines() == [f"asyncevo run: warning: {w}" for w in design.config_warnings(config)]
    assert design.print_warnings(cfg("stop.robots=75"), "run") == [] and capsys.readouterr().err == ""
    # the commands print through it, and only through it
    assert design.print_warnings(["made by a report"], "report", stream) == ["made by a report"]
    assert stream.getvalue().splitlines()[-1] == "asyncevo report: warning: made by a report"
    for module in ("commands/run.py", "commands/sweep.py", "sweep.py", "commands/report.py", "commands/figures.py"):
        text = (ROOT / "asyncevo" / module).read_text()
        assert "print_warnings(" in text and ": warning: " not in text, module


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_quiet_on_shipped_scenarios(path):
    assert design.config_warnings(load_config(path)) == []


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.name)
def test_quiet_on_shipped_sweeps(path):
    assert design.points_warnings(Sweep.from_toml(path).points()) == []


def test_run_and_sweep_commands_print_the_warnings(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{ROOT / "scenarios" / "quickstart.toml"}"\nseeds = [1]\n[set]\n"task.evaluator" = "trivial"\n"stop.robots" = 8\n'
                     '[grid]\n"evolution.n_sync" = [1, 8]\n')
    res = subprocess.run([sys.executable, "-m", "asyncevo", "sweep", str(sweep), "--list", "--out", str(tmp_path / "o")], capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    lines = [line for line in res.stderr.splitlines() if "warning" in line]
    assert len(lines) == 2 and "stop.robots = 8 <= P = 8" in lines[0] and "fewer than 4 runs" in lines[1], res.stderr
    res = subprocess.run([sys.executable, "-m", "asyncevo", "run", str(ROOT / "scenarios" / "quickstart.toml"), "--set", 'task.evaluator="trivial"',
                          "--set", "stop.robots=8", "--set", "learning.budget=12", "--quiet", "--no-report", "--out", str(tmp_path / "r")],
                         capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stderr.count("asyncevo run: warning: stop.robots = 8 <= P = 8") == 1, res.stderr


def test_a_master_that_is_the_bottleneck_is_named():
    kinematic = ("task.evaluator=\"kinematic\"", "stop.robots=250")
    assert design.master_warnings([cfg(*kinematic, "evolution.n_sync=1", "cluster.cores=512")]) == []  # update_s = 0: no master cost
    slow = [cfg(*kinematic, f"evolution.n_sync={n}", f"cluster.cores={m}", "cluster.update_s=0.5") for n in (1, 25) for m in (8, 512)]
    (w,) = design.master_warnings(slow)
    assert w.startswith("the master is the bottleneck in 1 of 4 group(s) (N = 1, M = 512, update_s = 0.5)")
    assert "e.g. at N = 1, M = 512: its 226 pool updates x cluster.update_s = 0.5 s take 113 virtual s" in w and "on 250 usable cores" in w
    assert "raise N" in w
    (one,) = design.print_warnings(slow[1], "run", stream=io.StringIO())  # one run's config too
    assert one.startswith("the master is the bottleneck at N = 1, M = 512: its 226 pool updates")


def test_the_master_warning_reaches_a_sweeps_dry_run(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{ROOT / "scenarios" / "paper" / "ago.toml"}"\nreplicates = 4\n[set]\n"task.evaluator" = "kinematic"\n'
                     '"stop.robots" = 250\n"cluster.update_s" = 0.5\n[grid]\n"evolution.n_sync" = [1, 25]\n"cluster.cores" = [8, 512]\n')
    done = subprocess.run([sys.executable, "-m", "asyncevo", "sweep", str(sweep), "--dry-run"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "asyncevo sweep: warning: the master is the bottleneck in 1 of 4 group(s)" in done.stderr
    assert "master       5 - 113 virtual s per run" in done.stdout and "the bottleneck in 4 of 16 runs" in done.stdout
    assert "it changes no real time" in done.stdout
