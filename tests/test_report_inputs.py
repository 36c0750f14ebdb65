"""Readers of a sweep directory (``asyncevo report``, ``asyncevo.load``): a sweep whose runs do not
match its summary (a run interrupted, added or gone since the summary was written) is refused with
the command that finishes it, never shown as if whole."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import asyncevo
from asyncevo.cli import main
from asyncevo.errors import UserError
from asyncevo.sweep import Sweep

ROOT = Path(__file__).resolve().parents[1]


def small_sweep(replicates: int) -> Sweep:
    return Sweep.from_base(ROOT / "scenarios" / "quickstart.toml", seeds=list(range(1, replicates + 1)), levels=[0.05],
                           sets={"task.evaluator": "trivial", "stop.robots": 6, "learning.budget": 12, "evolution.pool_size": 4},
                           grid={"evolution.n_sync": [1, 4]})


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "out"
    small_sweep(2).run(out, progress=False)
    return out


def damaged(sweep_dir: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "copy"
    shutil.copytree(sweep_dir, copy)
    return copy


def refused(path: Path, capsys, match: str) -> None:
    assert main(["report", str(path)]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err, err
    with pytest.raises(UserError, match=match.replace("(", r"\(").replace(")", r"\)")):
        asyncevo.load(path)


def test_a_run_newer_than_the_summary_is_refused_not_dropped(sweep_dir, tmp_path, capsys):
    # a sweep extended to a third replicate and interrupted: the old summary lists 4 of the 5 runs
    out = damaged(sweep_dir, tmp_path)
    shutil.copytree(out / "n_sync=4__s2", out / "n_sync=4__s3")
    manifest = out / "n_sync=4__s3" / "manifest.json"
    manifest.write_text(json.dumps({**json.loads(manifest.read_text()), "status": "interrupted"}))
    refused(out, capsys, "run n_sync=4__s3 (status interrupted) is not in summary.parquet")
    assert f"asyncevo sweep SWEEP.toml --out {out}" in str(pytest.raises(UserError, asyncevo.load, out).value)


def test_a_listed_run_left_incomplete_is_refused_by_the_study_too(sweep_dir, tmp_path, capsys):
    out = damaged(sweep_dir, tmp_path)
    manifest = out / "n_sync=1__s2" / "manifest.json"
    manifest.write_text(json.dumps({**json.loads(manifest.read_text()), "status": "interrupted"}))
    refused(out, capsys, "asyncevo resume")
    shutil.rmtree(out / "n_sync=1__s2")
    refused(out, capsys, "run n_sync=1__s2 listed in summary.parquet is missing")


def test_an_unfinished_sweep_without_a_summary_names_the_sweep_command(sweep_dir, tmp_path, capsys):
    out = damaged(sweep_dir, tmp_path)
    (out / "summary.parquet").unlink()
    refused(out, capsys, "is an unfinished sweep: 4 run directories but no summary.parquet")


def test_foreign_files_and_folders_are_left_alone(sweep_dir, tmp_path, capsys):
    out = damaged(sweep_dir, tmp_path)
    (out / "notes.txt").write_text("mine")
    (out / "extra").mkdir()
    (out / "extra" / "a.csv").write_text("x")
    study = asyncevo.load(out)
    assert study.summary.height == 4 and len(study.runs()) == 4
