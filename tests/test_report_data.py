"""Small real run and sweep directories for the report tests (made once per test session, on the
synthetic evaluator; a few seconds). Holds no test of its own."""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from asyncevo.config import apply_sets, config_from_dict, read_toml
from asyncevo.runner import run
from asyncevo.sweep import Sweep

ROOT = Path(__file__).resolve().parents[1]
QUICKSTART = ROOT / "scenarios" / "quickstart.toml"
SMALL = ["task.evaluator=\"trivial\"", "evolution.pool_size=6", "stop.robots=14", "learning.budget=20", "cluster.cores=8"]


@dataclass(frozen=True)
class ReportData:
    root: Path
    run_async: Path  # N = 1
    run_sync: Path  # N = P
    run_async_2: Path  # N = 1, another seed
    sweep: Path  # grid N in {1, 6} x M in {4, 8}, two seeds


def make_run(out: Path, sets: list[str], seed: int = 1) -> Path:
    data = apply_sets(read_toml(QUICKSTART), SMALL + sets)
    data["seed"] = seed
    run(config_from_dict(data), out, executor="inline")
    return out


@functools.cache
def report_data() -> ReportData:
    root = Path(tempfile.mkdtemp(prefix="asyncevo-report-tests-"))
    atexit.register(shutil.rmtree, root, True)
    run_async = make_run(root / "async", ["evolution.n_sync=1"])
    run_sync = make_run(root / "sync", ["evolution.n_sync=6"])
    run_async_2 = make_run(root / "async-s2", ["evolution.n_sync=1"], seed=2)
    sweep = Sweep.from_base(
        QUICKSTART,
        grid={"evolution.n_sync": [1, 6], "cluster.cores": [4, 8]},
        seeds=[1, 2],
        sets={"task.evaluator": "trivial", "evolution.pool_size": 6, "stop.robots": 12, "learning.budget": 20},
        levels=[0.5, 0.6, 0.7],
    )
    sweep.run(root / "sweep", jobs=1, progress=False)
    return ReportData(root, run_async, run_sync, run_async_2, root / "sweep")


def copy_run(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst
