"""verify, re-timing and imported schedule traces; the old names (``asyncevo replay``, cost model ``trace``)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from asyncevo.cli import main
from asyncevo.retime import import_times, retime_run
from asyncevo.verify import verify

ROOT = Path(__file__).resolve().parents[1]
BASE = [str(ROOT / "scenarios" / "quickstart.toml"), "--set", "task.evaluator=trivial", "--set", "learning.budget=30", "--executor", "inline", "--quiet"]


def make_run(out: Path, *sets: str) -> Path:
    assert main(["run", *BASE, "--out", str(out), *sets]) == 0
    return out


@pytest.fixture(scope="module")
def sync_run(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("sync") / "run", "--set", "evolution.n_sync=8", "--set", "stop.robots=24")


@pytest.fixture(scope="module")
def async_run(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("async") / "run", "--set", "stop.robots=20", "--set", "cost.model=lognormal")


def test_verify_passes_on_fresh_runs(sync_run, async_run, capsys):
    for run in (sync_run, async_run):
        report = verify(run)
        assert report.ok, report.problems
        assert report.checked["evaluations"] > 100
    assert main(["verify", str(async_run)]) == 0
    assert "verified" in capsys.readouterr().out


@pytest.mark.parametrize("column, change", [("fitness", 1.0 / 64), ("t_end", 0.5), ("moved", None)])
def test_verify_fails_clearly_on_altered_records(tmp_path, async_run, capsys, column, change):
    import shutil

    run = tmp_path / "altered"
    shutil.copytree(async_run, run)
    ev = pl.read_parquet(run / "evaluations.parquet")
    i = ev.height // 2
    col = ev[column].to_list()
    col[i] = (not col[i]) if change is None else col[i] + change
    ev.with_columns(pl.Series(column, col, dtype=ev[column].dtype)).write_parquet(run / "evaluations.parquet")
    report = verify(run)
    assert not report.ok and report.problems
    assert main(["verify", str(run)]) == 1
    out = capsys.readouterr().out
    assert "NOT verified" in out


def test_retiming_a_synchronous_run_on_its_own_cores_reproduces_its_schedule(sync_run):
    schedules, info = retime_run(sync_run, [16])
    assert info["synchronous"]
    (s,) = schedules
    assert s.makespan_s == pytest.approx(info["recorded_makespan_s"], rel=0, abs=1e-9)
    recorded = pl.read_parquet(sync_run / "evaluations.parquet").select("eval_id", "core", "t_start", "t_end")
    mine = s.jobs.filter(pl.col("completed")).select("eval_id", "core", "t_start", "t_end")
    assert recorded.equals(mine)


def test_more_cores_never_make_the_makespan_grow(sync_run, async_run):
    for run in (sync_run, async_run):
        schedules, _ = retime_run(run, [1, 2, 4, 8, 16, 32, 64, 128])
        spans = [s.makespan_s for s in schedules]
        assert all(b <= a + 1e-9 for a, b in zip(spans, spans[1:])), spans
        assert schedules[0].utilisation == pytest.approx(1.0)


def test_retime_cli_writes_schedules_and_says_what_it_means(tmp_path, async_run, capsys):
    out = tmp_path / "rt"
    assert main(["retime", str(async_run), "--cores", "4", "64", "--dispatch", "lifo", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "asynchronous" in text and "recorded work fixed" in text
    summary = json.loads((out / "summary.json").read_text())
    assert [s["cores"] for s in summary["schedules"]] == [4, 64]
    sched = pl.read_parquet(out / "schedule_4_lifo.parquet")
    for _, g in sched.sort("t_start").group_by("core"):
        assert (g["t_start"][1:].to_numpy() >= g["t_end"][:-1].to_numpy() - 1e-12).all()


def write_trace(path: Path, rows: list[tuple]) -> Path:
    path.write_text("eval,id,start_us,end_us\n" + "".join(f"{a},{b},{c},{d}\n" for a, b, c, d in rows))
    return path


def test_import_times_analyses_a_trace_and_fits_a_cost_model(tmp_path, capsys):
    rng = np.random.default_rng(0)
    rows, clock = [], [0, 0, 0]
    for e in range(300):
        core = e % 3
        d = int(rng.lognormal(np.log(2e6), 0.3))
        rows.append((e, core, clock[core], clock[core] + d))
        clock[core] += d + 1000
    trace = write_trace(tmp_path / "times.csv", rows)
    a = import_times(trace)
    assert a.cores == 3 and a.jobs.height == 300
    assert 0.95 < a.utilisation <= 1.0
    assert a.lognormal_sigma == pytest.approx(0.3, abs=0.05)
    assert a.lognormal_mean_s == pytest.approx(2.0 * np.exp(0.045), rel=0.1)
    assert main(["retime", "--import-times", str(trace), "--out", str(tmp_path / "imp")]) == 0
    out = capsys.readouterr().out
    assert "cost.model=lognormal" in out and (tmp_path / "imp" / "schedule_trace.parquet").is_file()
    # and the trace works as a cost model
    run = tmp_path / "traced"
    assert main(["run", *BASE, "--out", str(run), "--set", "stop.robots=10", "--set", "cost.model=trace", "--set", f"cost.trace.path={trace}"]) == 0
    ev = pl.read_parquet(run / "evaluations.parquet").sort("eval_id")
    durations = (ev["t_end"] - ev["t_start"]).to_numpy()
    expected = np.array([(r[3] - r[2]) / 1e6 for r in rows])
    assert np.allclose(durations, expected[ev["eval_id"].to_numpy() % len(rows)])


@pytest.mark.parametrize(
    "content, message",
    [
        ("eval,id,start_us,end_us\n0,0,0,100\n1,0,50,200\n", "at the same time"),
        ("eval,id,start_us\n0,0,0\n", "lacks column(s) end_us"),
        ("eval,id,start_us,end_us\n0,0,zero,100\n", "line 2: start_us = 'zero' is not an integer"),
        ("\x00\x01garbage\xff", ""),
        ("eval,id,start_us,end_us\n0,0,100,50\n", "end before they start"),
    ],
)
def test_bad_traces_get_a_one_line_error(tmp_path, content, message):
    path = tmp_path / "t.csv"
    path.write_bytes(content.encode("latin-1"))
    proc = subprocess.run([sys.executable, "-m", "asyncevo", "retime", "--import-times", str(path)], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and message in proc.stderr


def test_replay_needs_a_complete_run(tmp_path, capsys):
    assert main(["verify", str(tmp_path)]) == 2
    assert "not a run directory" in capsys.readouterr().err
    assert main(["replay", "--verify"]) == 2


def _tamper(frame: pl.DataFrame, eval_id: int) -> pl.DataFrame:
    """One more visited tile and the fitness that goes with it: a change every record check accepts."""
    row = frame.filter(pl.col("eval_id") == eval_id).row(0, named=True)
    free = next(b for b in range(64) if not (row["descriptor"] >> b) & 1)
    return frame.with_columns(
        pl.when(pl.col("eval_id") == eval_id).then(pl.col("descriptor") | (1 << free)).otherwise(pl.col("descriptor")).alias("descriptor"),
        pl.when(pl.col("eval_id") == eval_id).then(pl.col("fitness") + 1 / 64).otherwise(pl.col("fitness")).alias("fitness"),
    )


def _resign(run):
    """Give every segment and table of ``run`` the checksum of its present bytes."""
    import json

    from asyncevo.record.store import SEGMENT_DIGEST, file_sha256

    for segment in (run / "segments").glob("*.parquet"):
        head, _, _ = segment.name.partition(".")
        segment.rename(segment.with_name(f"{head}.{file_sha256(segment)[:SEGMENT_DIGEST]}.parquet"))
    manifest = json.loads((run / "manifest.json").read_text())
    for table, entry in manifest["tables"].items():
        entry["sha256"] = file_sha256(run / f"{table}.parquet")
    (run / "manifest.json").write_text(json.dumps(manifest))


def test_verify_catches_a_consistent_change_to_a_dropped_evaluation(tmp_path, async_run, capsys):
    import shutil

    ev = pl.read_parquet(async_run / "evaluations.parquet")
    dropped = ev.filter(~pl.col("moved"))
    assert dropped.height > 0
    eid = int(dropped["eval_id"][dropped.height // 2])
    run = tmp_path / "tampered"
    shutil.copytree(async_run, run)
    _tamper(ev, eid).write_parquet(run / "evaluations.parquet")
    report = verify(run, recompute=0)  # the table alone changed: the segments give it away
    assert not report.ok and any(p.startswith("segments disagree with the table: evaluations") for p in report.problems)
    assert any(p.startswith("checksums: evaluations.parquet is not the table this run wrote") for p in report.problems)
    for segment in sorted((run / "segments").glob("evaluations-*.parquet")):
        frame = pl.read_parquet(segment)
        if eid in frame["eval_id"].to_list():
            _tamper(frame, eid).write_parquet(segment)
    report = verify(run, recompute=0)  # the segment changed too: its own checksum gives it away
    assert any(p.startswith("segments: segment") and "fails its checksum" in p for p in report.problems)
    _resign(run)  # a forger who also rewrites every checksum: only evaluating again can tell
    report = verify(run, recompute=0)
    assert report.recomputed == 0 and report.not_recomputed == ev.height
    assert not any(p.startswith(("segments", "checksums")) for p in report.problems)  # (the learner may still tell, if the change moved its ranking)
    report = verify(run, recompute=None)  # evaluating it again always tells
    assert not report.ok and report.recomputed == ev.height and report.recomputed_dropped == dropped.height
    fitness = ev.filter(pl.col("eval_id") == eid)["fitness"][0]
    assert f"evaluations: eval {eid} recorded fitness = {fitness + 1 / 64!r}, evaluating it again gives {fitness!r}" in report.problems
    assert main(["verify", str(async_run), "--recompute", "all"]) == 0
    out = capsys.readouterr().out
    assert f"{ev.height} results evaluated again and identical ({dropped.height} of them dropped evaluations); 0 results" in out


def test_the_default_sample_takes_dropped_evaluations_first():
    from asyncevo.verify import recompute_sample

    frame = pl.DataFrame({"eval_id": list(range(100)), "moved": [i % 10 != 0 for i in range(100)]})
    sample = recompute_sample(frame, 20)  # half of it: the 10 dropped ones
    assert len(sample) == 20 and {i for i in sample if i % 10 == 0} == set(range(0, 100, 10))
    assert len({i for i in recompute_sample(frame, 16) if i % 10 == 0}) == 8  # at most half
    assert recompute_sample(frame, None) == set(range(100)) and recompute_sample(frame, 0) == set()


def test_a_reference_sequence_run_with_n_equal_p_is_not_called_synchronous(tmp_path, capsys):
    # under the reference's sequence the first child to finish meets the removal: timing decides it
    run = make_run(tmp_path / "ref", "--set", "evolution.n_sync=8", "--set", "stop.robots=24", "--set", "profile=reference")
    schedules, info = retime_run(run, [16])
    assert not info["synchronous"]
    assert schedules[0].makespan_s == pytest.approx(info["recorded_makespan_s"], rel=0, abs=1e-9)  # its own cores
    assert main(["retime", str(run), "--cores", "4", "--out", str(tmp_path / "re")]) == 0
    text = capsys.readouterr().out
    assert "timing-dependent (N = P = 8 under the reference's update sequence)" in text and "depends on timing" in text


def test_old_names_keep_working(async_run, tmp_path, capsys):
    """``asyncevo replay RUN --verify | --cores ...`` still verify and re-time (``verify`` and ``retime``
    are their names now)."""
    assert main(["replay", str(async_run), "--verify", "--recompute", "2"]) == 0
    assert main(["replay", str(async_run), "--cores", "4", "--out", str(tmp_path / "old-retime")]) == 0
    assert "verified:" in capsys.readouterr().out and (tmp_path / "old-retime" / "summary.json").is_file()


@pytest.mark.parametrize("cores", ["99999999999", "10000001"])
def test_retime_on_more_cores_than_a_cluster_can_have_is_a_one_line_error(async_run, tmp_path, capsys, cores):
    """The core counts of a re-timing are checked as cluster.cores is (at most 10**7), not allocated."""
    assert main(["retime", str(async_run), "--cores", "2", cores, "--out", str(tmp_path / "rt")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"--cores {cores}: must be between 1 and 1e+07 (as cluster.cores)" in err, err
    assert not (tmp_path / "rt").exists()
