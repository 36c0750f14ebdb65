"""A hostile user's inputs: each gets exit 2 and one line naming the problem, no traceback, no
directory left behind, and an existing run untouched. One row per input: (what, argv, env, message)."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from asyncevo.cli import main
from engine_helpers import trivial_toml

GOOD = trivial_toml(10)
RUN = ["run", "{ws}/good.toml", "--quiet", "--no-report", "--executor", "inline"]
NEW = ["--out", "{ws}/new"]


def run_with(*sets: str) -> list[str]:
    return [*RUN, *NEW, *[x for s in sets for x in ("--set", s)]]


CASES: list[tuple[str, list[str], dict[str, str], str]] = [
    # the arena, resolved and parsed before the run starts
    ("unknown arena", run_with("task.arena=moon"), {}, "task.arena = 'moon': unknown arena 'moon'"),
    ("missing arena file", run_with("task.arena={ws}/none.toml"), {}, "none.toml does not exist"),
    ("malformed arena TOML", run_with("task.arena={ws}/arena_bad.toml"), {}, "arena_bad.toml is not valid TOML"),
    ("arena with unknown keys", run_with("task.arena={ws}/arena_keys.toml"), {}, "unknown keys ['moons']"),
    ("arena is a directory", run_with("task.arena={ws}/adir"), {}, "adir is a directory"),
    ("arena without a name", run_with("task.arena={ws}/arena_start.toml"), {}, "the arena needs the key 'name'"),
    ("arena start outside its floor", run_with("task.arena={ws}/arena_floor.toml"), {}, "is outside the floor"),
    # durations and times: finite and bounded
    ("huge fixed duration", run_with("cost.model=fixed", "cost.fixed.duration_s=1e308"), {}, "cost.fixed.duration_s = 1e+308 must be > 0 and <= 86400"),
    ("infinite mean", run_with("cost.lognormal.mean_s=inf"), {}, "cost.lognormal.mean_s = inf must be finite"),
    ("NaN mean", run_with("cost.lognormal.mean_s=nan"), {}, "cost.lognormal.mean_s = nan must be finite"),
    ("negative sigma", run_with("cost.lognormal.sigma=-1"), {}, "cost.lognormal.sigma = -1.0 must be between 0 and 5"),
    ("zero duration", run_with("task.duration=0"), {}, "task.duration = 0.0 must be > 0 and <= 86400"),
    ("year-long duration", run_with("task.duration=3e7"), {}, "task.duration = 30000000.0 must be > 0 and <= 86400"),
    ("control period over duration", run_with("task.duration=1", "task.control_period=5"), {}, "task.control_period = 5.0 must be <= task.duration = 1.0"),
    ("negative control period", run_with("task.control_period=-1"), {}, "task.control_period = -1.0 must be > 0"),
    ("negative still time", run_with("task.stop_if_still_after=-1"), {}, "task.stop_if_still_after = -1.0 must be between 0 and 86400"),
    ("move threshold of metres", run_with("task.move_threshold=5"), {}, "task.move_threshold = 5.0 must be between 0 and 1"),
    ("negative still moves", run_with("task.still_moves=-1"), {}, "task.still_moves = -1 must be between 0 and 1e+09"),
    ("setup of days", run_with("cost.model=sim_time", "cost.sim_time.setup_s=1e9"), {}, "cost.sim_time.setup_s = 1000000000.0 must be between 0 and 86400"),
    ("virtual time past centuries", run_with("stop.virtual_time=1e300"), {}, "stop.virtual_time = 1e+300 must be between 0 and 1e+10"),
    ("infinite virtual time", run_with("stop.virtual_time=inf"), {}, "stop.virtual_time = inf must be finite"),
    # values of the wrong kind or range
    ("zero cores", run_with("cluster.cores=0"), {}, "cluster.cores = 0 must be between 1 and 1e+07"),
    ("cores as a word", run_with("cluster.cores=lots"), {}, "cluster.cores = 'lots' must be an integer"),
    ("fractional cores", run_with("cluster.cores=2.5"), {}, "cluster.cores = 2.5 must be an integer"),
    ("cores past int64", run_with("cluster.cores=99999999999999999999"), {}, "is past the 64-bit integer range"),
    ("boolean pool", run_with("evolution.pool_size=true"), {}, "evolution.pool_size = True must be an integer"),
    ("unknown dispatch", run_with("cluster.dispatch=sideways"), {}, "cluster.dispatch = 'sideways' must be one of fifo, lifo, random"),
    ("N above P", run_with("evolution.n_sync=100"), {}, "evolution.n_sync = 100 must be <= evolution.pool_size = 8"),
    ("empty pool", run_with("evolution.pool_size=0"), {}, "evolution.pool_size = 0 must be >= 1"),
    ("unknown removal", run_with("evolution.removal=random"), {}, "evolution.removal = 'random' must be one of oldest, worst"),
    ("unknown objective", run_with("evolution.objective=speed"), {}, "must be one of goal, novelty"),
    ("ratio above one", ["run", "{ws}/ratio.toml", *NEW], {}, "evolution.sync_ratio = 2.0 must be between 0 and 1"),
    ("N and ratio both", run_with("evolution.sync_ratio=0.5", "evolution.n_sync=2"), {},
     "evolution.n_sync and evolution.sync_ratio both given; they set one thing (N) two ways"),
    ("unknown evolution key", run_with("evolution.bogus=1"), {}, "unknown config key evolution.bogus"),
    ("unknown section", run_with("bogus.key=1"), {}, "unknown config key bogus"),
    ("section as a value", run_with("task=3"), {}, "config key task must be a [task] table"),
    ("key under a value", run_with("task.evaluator.x=1"), {}, "evaluator is not a table"),
    ("zero budget", run_with("learning.budget=0"), {}, "budget must be an integer >= 1"),
    ("infinite sigma0", run_with("learning.sigma0=inf"), {}, "sigma0 must be a finite number > 0"),
    ("word population", run_with("learning.pop_size=many"), {}, "learning.pop_size = 'many' must be an integer"),
    ("archive as a number", run_with("learning.use_archive=3"), {}, "learning.use_archive = 3 must be true or false"),
    ("unknown learning key", run_with("learning.speed=1"), {}, "unknown config key learning.speed"),
    ("no stop rule", run_with("stop.robots=0"), {}, "config [stop] sets no limit"),
    ("negative evaluations", run_with("stop.evaluations=-1"), {}, "stop.evaluations = -1 must be >= 0"),
    ("unknown cost model", run_with("cost.model=moon"), {}, "must be one of body, sim_time, lognormal, fixed, measured, trace"),
    ("trace model without trace", run_with("cost.model=trace"), {}, "needs cost.trace.path"),
    ("missing cost trace", run_with("cost.model=trace", "cost.trace.path={ws}/none.csv"), {}, "cost.trace.path = '{ws}/none.csv': no such file"),
    ("garbage cost trace", run_with("cost.model=trace", "cost.trace.path={ws}/garbage.csv"), {}, "garbage.csv lacks column(s)"),
    ("negative cost trace", run_with("cost.model=trace", "cost.trace.path={ws}/negative.csv"), {}, "line 2: start_us = -5 microseconds is outside 0 .. 1e+15"),
    ("unknown evaluator", run_with("task.evaluator=quantum"), {}, "must be one of pybullet, kinematic, trivial"),
    ("negative seed", [*RUN, *NEW, "--seed", "-1"], {}, "--seed -1: a seed must be a non-negative integer, at most 2**63 - 1 = 9223372036854775807"),
    ("seed past 64 bits", [*RUN, *NEW, "--seed", "99999999999999999999"], {}, "--seed 99999999999999999999: a seed must be a non-negative integer, at most 2**63 - 1"),
    ("config seed past 64 bits", run_with("seed=99999999999999999999"), {}, "config key seed = 99999999999999999999: a seed must be a non-negative integer, at most 2**63 - 1"),
    ("show body seed past 64 bits", ["show", "body", "--seed", "99999999999999999999", "--out", "{ws}/b.html"], {}, "--seed 99999999999999999999: a seed must be a non-negative integer, at most 2**63 - 1"),
    ("quoted set key", [*RUN, *NEW, "--set", '"cluster.cores"=3'], {}, 'quotes are not part of a key; give the dotted key bare'),
    ("set without =", [*RUN, *NEW, "--set", "cores"], {}, "--set 'cores': expected key=value"),
    ("set with no key", [*RUN, *NEW, "--set", "=3"], {}, "--set '=3': empty key"),
    # command-line options
    ("zero workers", [*RUN, *NEW, "--workers", "0"], {}, "--workers 0: need at least one worker"),
    ("workers with the inline executor", [*RUN, *NEW, "--workers", "2"], {}, "2 workers with the inline executor, which evaluates one request at a time"),
    ("negative retries", [*RUN, *NEW, "--retries", "-1"], {}, "--retries -1: must be >= 0"),
    ("infinite timeout", [*RUN, *NEW, "--eval-timeout", "inf"], {}, "--eval-timeout inf: must be a finite number of seconds"),
    ("NaN timeout", [*RUN, *NEW, "--eval-timeout", "nan"], {}, "--eval-timeout nan: must be a finite number of seconds"),
    ("negative timeout", [*RUN, *NEW, "--eval-timeout", "-3"], {}, "--eval-timeout -3: must be a finite number of seconds"),
    ("timeout as a word", [*RUN, *NEW, "--eval-timeout", "soon"], {}, "--eval-timeout soon: give seconds (a number) or none"),
    ("zero flush rows", [*RUN, *NEW, "--flush-rows", "0"], {}, "--flush-rows 0: must be at least 1"),
    ("ray address without ray", [*RUN, *NEW, "--ray-address", "auto"], {}, "--ray-address needs --executor ray"),
    ("out under a file", [*RUN, "--out", "{ws}/afile/run"], {}, "afile is a file, not a directory"),
    ("out is a file", [*RUN, "--out", "{ws}/afile"], {}, "it exists and is not a directory"),
    ("out in /proc", [*RUN, "--out", "/proc/asyncevo-run"], {}, "--out /proc/asyncevo-run: cannot write in /proc"),
    ("out holds another run", [*RUN, "--out", "{ws}/existing", "--set", "stop.robots=11"], {}, "already holds another run"),
    ("out not empty", [*RUN, "--out", "{ws}/adir"], {}, "is not empty"),
    ("out holds a folder named manifest.json", [*RUN, "--out", "{ws}/fake_run"], {}, "fake_run is not empty; choose a new or empty --out"),
    # files
    ("missing config", ["run", "{ws}/none.toml", *NEW], {}, "config file {ws}/none.toml does not exist"),
    ("config is a directory", ["run", "{ws}/adir", *NEW], {}, "is a directory; give a .toml file"),
    ("malformed config", ["run", "{ws}/bad.toml", *NEW], {}, "is not valid TOML"),
    ("binary config", ["run", "{ws}/binary.toml", *NEW], {}, "is not a text file"),
    ("bad fault spec", [*RUN, *NEW], {"ASYNCEVO_INJECT_FAULTS": "x:explode"}, "ASYNCEVO_INJECT_FAULTS: 'x:explode' should be EVAL_ID:"),
    # sweeps
    ("sweep grid not a table", ["sweep", "{ws}/sweep_grid.toml", "--out", "{ws}/sw"], {}, "grid must be a table"),
    ("sweep set not a table", ["sweep", "{ws}/sweep_set.toml", "--out", "{ws}/sw"], {}, "set must be a table"),
    ("sweep variants not a table", ["sweep", "{ws}/sweep_variants.toml", "--out", "{ws}/sw"], {}, "variants must be a table"),
    ("seed in a sweep grid", ["sweep", "{ws}/sweep_seed.toml", "--out", "{ws}/sw"], {}, "seed in [grid] would label runs with seeds they do not use"),
    ("sweep seeds and replicates", ["sweep", "{ws}/sweep_both.toml", "--out", "{ws}/sw"], {}, "give seeds or replicates, not both"),
    ("sweep seeds given twice", ["sweep", "{ws}/sweep_twice.toml", "--out", "{ws}/sw"], {}, "same directory name s1; make the grid values and the seeds distinct"),
    ("sweep seed past 64 bits", ["sweep", "{ws}/sweep_bigseed.toml", "--out", "{ws}/sw"], {}, "seeds: 99999999999999999999: a seed must be a non-negative integer, at most 2**63 - 1"),
    ("sweep --seeds past 64 bits", ["sweep", "{ws}/sweep_twice.toml", "--seeds", "1,99999999999999999999", "--out", "{ws}/sw"], {}, "--seeds 1,99999999999999999999: 99999999999999999999: a seed must be"),
    ("sweep with a bad point", ["sweep", "{ws}/sweep_badpoint.toml", "--out", "{ws}/sw"], {}, "sweep point cores=0__s1:"),
    # reading runs
    ("resume of nothing", ["resume", "{ws}/nowhere"], {}, "{ws}/nowhere does not exist or is not a directory"),
    ("resume of a plain directory", ["resume", "{ws}/adir"], {}, "is not a run directory (no manifest.json)"),
    ("verify an unfinished run", ["verify", "{ws}/unfinished"], {}, "is not a complete run (status 'failed')"),
    ("recompute as a word", ["verify", "{ws}/existing", "--recompute", "lots"], {}, "--recompute lots: give a number"),
    ("retime on zero cores", ["retime", "{ws}/existing", "--cores", "0", "--out", "{ws}/rt"], {}, "every core count must be >= 1"),
    ("trace with negative times", ["retime", "--import-times", "{ws}/negative.csv"], {}, "line 2: start_us = -5 microseconds is outside"),
    ("trace of 9.2e18 microseconds", ["retime", "--import-times", "{ws}/huge.csv"], {}, "line 3: end_us = 9200000000000000000 microseconds is outside 0 .. 1e+15"),
    ("trace past int64", ["retime", "--import-times", "{ws}/int64.csv"], {}, "line 2: end_us = 99999999999999999999 is past the 64-bit integer range"),
    ("trace is a directory", ["retime", "--import-times", "{ws}/adir"], {}, "adir is a directory; give a times.csv file"),
    ("missing trace", ["retime", "--import-times", "{ws}/none.csv"], {}, "none.csv does not exist"),
    ("report of nothing", ["report", "{ws}/nowhere"], {}, "nowhere"),
    ("report of an unfinished run", ["report", "{ws}/unfinished"], {}, "not a complete run"),
]


def _tree(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(root.rglob("*")) if p.is_file()}


def _dirs(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_dir()}


@pytest.fixture(scope="module")
def ws(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp("bad_inputs")
    (ws / "good.toml").write_text(GOOD)
    (ws / "bad.toml").write_text("[task\nevaluator = ")
    (ws / "binary.toml").write_bytes(b"\xff\xfe\x00\x01")
    (ws / "arena_bad.toml").write_text("size = [")
    (ws / "arena_keys.toml").write_text("moons = 2\n")
    (ws / "arena_start.toml").write_text("[start]\nx = 0.0\ny = 0.0\n")
    (ws / "arena_floor.toml").write_text('name = "far"\n[start]\nx = 9.0\ny = 9.0\n')
    (ws / "ratio.toml").write_text(GOOD.replace("n_sync = 1", "sync_ratio = 2.0"))
    (ws / "adir").mkdir()
    (ws / "adir" / "x.txt").write_text("mine")
    (ws / "fake_run" / "manifest.json").mkdir(parents=True)  # no run: not "another run", not resumed
    (ws / "afile").write_text("a file")
    (ws / "garbage.csv").write_bytes(b"\x00\x01garbage\xff")
    (ws / "negative.csv").write_text("eval,id,start_us,end_us\n0,0,-5,100\n")
    (ws / "huge.csv").write_text("eval,id,start_us,end_us\n0,0,0,100\n1,0,100,9200000000000000000\n")
    (ws / "int64.csv").write_text("eval,id,start_us,end_us\n0,0,0,99999999999999999999\n")
    sweep = '[grid]\n"cluster.cores" = [2, 4]\n'
    (ws / "sweep_grid.toml").write_text('base = "good.toml"\ngrid = 3\n')
    (ws / "sweep_set.toml").write_text('base = "good.toml"\nset = "cores"\n' + sweep)
    (ws / "sweep_variants.toml").write_text('base = "good.toml"\nvariants = [1]\n' + sweep)
    (ws / "sweep_seed.toml").write_text('base = "good.toml"\n[grid]\nseed = [1, 2]\n')
    (ws / "sweep_both.toml").write_text('base = "good.toml"\nseeds = [1]\nreplicates = 2\n' + sweep)
    (ws / "sweep_twice.toml").write_text('base = "good.toml"\nseeds = [1, 1]\n')
    (ws / "sweep_bigseed.toml").write_text('base = "good.toml"\nseeds = [1, 99999999999999999999]\n')
    (ws / "sweep_badpoint.toml").write_text('base = "good.toml"\n[grid]\n"cluster.cores" = [0]\n')
    assert main([*[a.format(ws=ws) for a in RUN], "--out", str(ws / "existing")]) == 0
    unfinished = ws / "unfinished"
    unfinished.mkdir()
    (unfinished / "config.toml").write_text((ws / "existing" / "config.toml").read_text())
    (unfinished / "manifest.json").write_text('{"status": "failed"}')
    return ws


def test_there_are_at_least_sixty_cases():
    assert len(CASES) >= 60 and len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("what, argv, env, message", CASES, ids=[c[0] for c in CASES])
def test_bad_input(what, argv, env, message, ws, capsys, monkeypatch):
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    monkeypatch.chdir(ws)
    before_dirs, before_existing = _dirs(ws), _tree(ws / "existing")
    code = main([a.format(ws=ws) for a in argv])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert message.format(ws=ws) in lines[0], lines[0]
    assert _dirs(ws) == before_dirs  # no directory left behind
    assert _tree(ws / "existing") == before_existing  # an existing run untouched


def test_the_same_in_a_real_process_has_no_traceback(ws):
    for argv, message in ((run_with("task.arena=moon"), "unknown arena 'moon'"), ([*RUN, *NEW, "--eval-timeout", "inf"], "must be a finite")):
        proc = subprocess.run([sys.executable, "-m", "asyncevo", *[a.format(ws=ws) for a in argv]], capture_output=True, text=True, cwd=ws)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr and message in proc.stderr
        assert not (ws / "new").exists()


def test_infinite_target_fitness_disables_the_target_as_documented(ws):
    from asyncevo.config import load_config

    assert load_config(ws / "good.toml", sets=["learning.target_fitness=inf"]).nipes().target_fitness == float("inf")
    os.environ.pop("ASYNCEVO_INJECT_FAULTS", None)
