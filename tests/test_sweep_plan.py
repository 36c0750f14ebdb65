"""--dry-run's text: the sweep's parts and runs, and an estimate or why there is none."""

from pathlib import Path

from asyncevo.sweep import Sweep
from asyncevo.sweep_plan import dry_run_text, plan

BASE = {"evolution": {"pool_size": 6, "n_sync": 1}, "task": {"evaluator": "kinematic"}}


def test_the_text_names_variants_grid_seeds_and_the_estimate():
    sweep = Sweep(base={**BASE, "stop": {"robots": 10}}, grid={"cluster.cores": [2, 4]}, variants={"a": {}, "b": {"evolution.removal": "worst"}}, seeds=[1, 2, 3])
    text = dry_run_text(Path("s.toml"), sweep, 2)
    assert "12 runs = 2 variant(s) x 2 grid point(s) x 3 seed(s)" in text and "variants: a, b" in text and "seeds 1-3" in text
    assert "CPU time" in text and "real time" in text and "kinematic evaluation: asyncevo bench study" in text
    points, todo, est = plan(sweep, 4)
    assert len(points) == len(todo) == est.runs == 12


def test_a_sweep_bounded_only_by_virtual_time_has_no_estimate():
    sweep = Sweep(base={**BASE, "stop": {"robots": 0, "virtual_time": 100.0}})
    assert "estimate: not possible" in dry_run_text(Path("s.toml"), sweep, 1)
