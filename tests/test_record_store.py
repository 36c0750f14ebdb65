import json

import numpy as np
import polars as pl
import pytest

from asyncevo.errors import UserError
from asyncevo.record import RunStore, read_manifest
from asyncevo.record.checkpoint import load_checkpoint
from asyncevo.record.schema import pack_descriptor, pack_descriptors, pack_voxels, unpack_descriptor, unpack_voxels


def test_descriptor_and_voxel_packing_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(200):
        d = rng.random((8, 8)) < 0.3
        assert np.array_equal(unpack_descriptor(pack_descriptor(d)), d)
        v = rng.random((11, 11, 11)) < 0.5
        assert np.array_equal(unpack_voxels(pack_voxels(v)), v)
    one = np.zeros((8, 8), bool)
    one[1, 2] = True
    assert pack_descriptor(one) == 1 << 10
    assert pack_descriptor(np.ones((8, 8), bool)) == 2**64 - 1


def test_descriptor_columns_pack_as_each_descriptor_does():
    rng = np.random.default_rng(1)
    matrices = [rng.random((8, 8)) < p for p in (0.0, 0.3, 0.7, 1.0)]
    packed = [pack_descriptor(d) for d in matrices]
    assert pack_descriptors(matrices).tolist() == packed
    assert pack_descriptors([5, matrices[1], 7, matrices[2]]) == [5, packed[1], 7, packed[2]]
    assert pack_descriptors([3, 4]) == [3, 4] and list(pack_descriptors([])) == []
    other_types = [matrices[1].astype(np.uint8) * 3, matrices[2].astype(np.float64), matrices[1].T, matrices[2][::-1]]
    assert pack_descriptors(other_types).tolist() == [pack_descriptor(d) for d in other_types]


def test_a_visited_matrix_in_a_row_is_recorded_packed(tmp_path):
    d = np.zeros((8, 8), bool)
    d[7, 7] = d[0, 1] = True
    store = RunStore(tmp_path / "run", flush_rows=2)
    store.create("seed = 1\n", seed=1, deterministic=True)
    for i in range(3):
        store.add("evaluations", {**eval_row(i), "descriptor": d if i != 1 else pack_descriptor(d)})
    store.finalize("complete", {})
    assert pl.read_parquet(tmp_path / "run" / "evaluations.parquet")["descriptor"].to_list() == [pack_descriptor(d)] * 3


def eval_row(i):
    return {"eval_id": i, "robot_id": 0, "candidate": i, "generation": 0, "restart": 0, "core": 0, "t_ready": 0.0,
            "t_start": float(i), "t_end": float(i) + 1, "sim_time": 60.0, "steps": 10, "moved": True, "fitness": 0.5,
            "descriptor": 3, "seed": 7}


def test_store_writes_segments_and_consolidates(tmp_path):
    store = RunStore(tmp_path / "run", flush_rows=3)
    store.create("seed = 1\n", seed=1, deterministic=True)
    for i in range(7):
        store.add("evaluations", eval_row(i))
    assert len(list((tmp_path / "run" / "segments").glob("evaluations-*.parquet"))) == 2
    store.add_many("scores", [{"eval_id": i, "novelty": 0.1 * i, "objective": 1.0} for i in range(5)])
    store.finalize("complete", {"evaluations": 7})
    ev = pl.read_parquet(tmp_path / "run" / "evaluations.parquet")
    assert ev["eval_id"].to_list() == list(range(7))
    assert ev["novelty"].null_count() == 2
    manifest = read_manifest(tmp_path / "run")
    assert manifest["status"] == "complete" and manifest["counts"] == {"evaluations": 7}


def test_store_refuses_to_overwrite(tmp_path):
    RunStore(tmp_path / "run").create("x = 1\n", seed=1, deterministic=True)
    with pytest.raises(UserError, match="already holds a run"):
        RunStore(tmp_path / "run").create("x = 2\n", seed=2, deterministic=True)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(UserError, match="not empty"):
        RunStore(tmp_path / "other").create("x = 1\n", seed=1, deterministic=True)
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"


def test_checkpoint_drops_torn_segments(tmp_path):
    store = RunStore(tmp_path / "run", flush_rows=2)
    store.create("x = 1\n", seed=1, deterministic=True)
    for i in range(4):
        store.add("evaluations", eval_row(i))
    seg = tmp_path / "run" / "segments"
    (seg / "evaluations-000002.parquet").write_bytes(b"PAR1 torn write")
    (seg / "robots-000000.parquet.tmp").write_bytes(b"half")
    cp = load_checkpoint(tmp_path / "run")
    assert sorted(cp.evaluations) == [0, 1, 2, 3]
    assert sorted(cp.dropped) == ["evaluations-000002.parquet", "robots-000000.parquet.tmp"]
    assert not (seg / "evaluations-000002.parquet").exists()
    assert cp.evaluations[2].duration_s == pytest.approx(1.0)


def test_bad_manifest_is_a_clear_error(tmp_path):
    (tmp_path / "manifest.json").write_text("{ not json")
    with pytest.raises(UserError, match="not valid JSON"):
        read_manifest(tmp_path)


def test_finalizing_pauses_the_collector_and_restores_it(tmp_path, monkeypatch):
    import gc

    import asyncevo.record.store as store_module

    seen = []
    consolidate = RunStore.consolidate
    monkeypatch.setattr(RunStore, "consolidate", lambda self, *a: seen.append(gc.isenabled()) or consolidate(self, *a))
    for enabled in (True, False):
        store = RunStore(tmp_path / f"run-{enabled}")
        store.create("seed = 1\n", seed=1, deterministic=True)
        store.add("evaluations", eval_row(0))
        (gc.enable if enabled else gc.disable)()
        try:
            store.finalize("complete", {})
            assert gc.isenabled() is enabled
        finally:
            gc.enable()
    assert seen == [False, False]
    assert store_module.read_manifest(tmp_path / "run-True")["tables"]["evaluations"]["rows"] == 1


def _filled_store(path, monkeypatch=None, keep_rows=None):
    import asyncevo.record.store as store_module

    if keep_rows is not None:
        monkeypatch.setattr(store_module, "KEEP_ROWS", keep_rows)
    store = RunStore(path, flush_rows=4)
    store.create("seed = 1\n", seed=1, deterministic=True)
    rng = np.random.default_rng(3)
    for i in rng.permutation(11).tolist():  # out of order: the tables are sorted when consolidated
        store.add("evaluations", {**eval_row(i), "descriptor": rng.random((8, 8)) < 0.4, "fitness": float(rng.random())})
        store.add_many("scores", [(i, float(rng.random()), float(rng.random()))])
        store.add_many("trajectories", [(i % 3, i, float(rng.random()), -1.5)])
    store.add("removals", {"robot_id": 2, "removed_at": 1.25})
    return store


def test_tables_from_the_kept_frames_are_the_bytes_read_back_from_the_segments(tmp_path, monkeypatch):
    from asyncevo.record.store import consolidated_frames

    kept = _filled_store(tmp_path / "kept")
    assert kept._written_frames() is not None  # two flushes so far, every frame kept
    kept.finalize("complete", {})
    let_go = _filled_store(tmp_path / "let-go", monkeypatch, keep_rows=5)  # past the bound: segments read back
    assert let_go._written_frames() is None
    let_go.finalize("complete", {})
    tables = read_manifest(tmp_path / "kept")["tables"]
    assert tables == read_manifest(tmp_path / "let-go")["tables"] and tables["evaluations"]["rows"] == 11
    for table, frame in consolidated_frames(tmp_path / "kept").items():
        assert frame.equals(pl.read_parquet(tmp_path / "kept" / f"{table}.parquet"))


def test_a_reopened_store_consolidates_the_earlier_segments_from_disk(tmp_path):
    earlier = _filled_store(tmp_path / "run")
    earlier.flush()  # 11 evaluations on disk, as a crashed run leaves them
    store = RunStore(tmp_path / "run", flush_rows=4)
    store.reopen(set(range(11)))
    assert store._written_frames() is None
    store.add("evaluations", eval_row(11))
    store.finalize("complete", {})
    assert pl.read_parquet(tmp_path / "run" / "evaluations.parquet")["eval_id"].to_list() == list(range(12))
    fresh = RunStore(tmp_path / "never-created")
    assert fresh._written_frames() is None  # neither created nor reopened: nothing kept, segments read


def test_add_evaluation_records_what_add_records(tmp_path):
    """One call per evaluation: rows buffered in schema order, a segment every ``flush_rows`` (a count
    only: a store has no clock to cut segments by), evaluations of the checkpoint skipped."""
    from asyncevo.record.schema import TABLES

    rows = [tuple(eval_row(i)[name] for name in TABLES["evaluations"]) for i in range(9)]
    by_call, by_add = RunStore(tmp_path / "a", flush_rows=4), RunStore(tmp_path / "b", flush_rows=4)
    for store in (by_call, by_add):
        store.create("seed = 1\n", seed=1, deterministic=True)
    for row in rows:
        by_call.add_evaluation(row)
        by_add.add("evaluations", row)
    for store in (by_call, by_add):
        assert len(store._buffers["evaluations"]) == 1  # 9 rows: two segments of 4 written, 1 buffered
        store.finalize("complete", {})
    assert (tmp_path / "a" / "evaluations.parquet").read_bytes() == (tmp_path / "b" / "evaluations.parquet").read_bytes()
    assert len(list((tmp_path / "a" / "segments").glob("evaluations-*.parquet"))) == 3  # 4 + 4 + the last one

    skipping = RunStore(tmp_path / "d")
    skipping._skip_evals = {0, 2}
    for row in rows[:4]:
        skipping.add_evaluation(row)
    assert [row[0] for row in skipping._buffers["evaluations"]] == [1, 3]


def test_a_runs_segments_are_the_same_files_on_a_slow_machine(tmp_path, monkeypatch):
    """Segments are cut by counts of evaluations, not by a real-time clock: a machine so slow that minutes
    pass between evaluations writes the very same segment files (same names, same bytes)."""
    import hashlib

    from engine_helpers import trivial_toml

    from asyncevo.config import config_from_dict, parse_toml
    from asyncevo.record import store as store_module
    from asyncevo.runner import run as run_study

    config = config_from_dict(parse_toml(trivial_toml(12), tmp_path / "c.toml"))

    def files(out):
        return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((out / "segments").iterdir())}

    run_study(config, tmp_path / "quick")
    clock = iter(range(0, 10**9, 60))  # a minute a reading
    monkeypatch.setattr(store_module.time, "monotonic", lambda: float(next(clock)))
    run_study(config, tmp_path / "slow")
    assert files(tmp_path / "quick") == files(tmp_path / "slow")
