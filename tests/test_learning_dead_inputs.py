"""DeadInputs: the reference's 2 S + 1 controller inputs, the S + 1 extra ones reading 0, as dead
search dimensions of the learner."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.benchmarks.learner import synthetic_result
from asyncevo.control.elman import n_params, unpack
from asyncevo.learning import NIPESConfig, NIPESLearner
from asyncevo.learning.dead_inputs import DeadInputs, full_params, live_params, reference_inputs
from asyncevo.seeding import SeedTree


def test_reference_inputs_are_two_per_sensor_plus_a_camera() -> None:
    assert [reference_inputs(s) for s in (0, 1, 3)] == [1, 3, 7]


def test_zero_inputs_give_the_outputs_of_the_live_network() -> None:
    rng = np.random.default_rng(1)
    n_in, n_out = 3, 2
    n_total = reference_inputs(n_in)
    full = rng.normal(size=n_params(n_total, n_out))
    live = live_params(full, n_in, n_total, n_out)
    assert live.shape == (n_params(n_in, n_out),)
    big, small = unpack(full, n_total, n_out).instance(), unpack(live, n_in, n_out).instance()
    for _ in range(5):
        x = rng.uniform(0, 1.2, n_in)
        np.testing.assert_allclose(big.step(np.concatenate([x, np.zeros(n_total - n_in)])), small.step(x), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(live_params(full_params(live, n_in, n_total, n_out), n_in, n_total, n_out), live)
    with pytest.raises(ValueError, match="parameters"):
        live_params(live, n_in, n_total, n_out)


def test_the_learner_searches_the_full_space_and_hands_out_live_controllers() -> None:
    n_in, n_out = 2, 2
    n_total = reference_inputs(n_in)
    inner = NIPESLearner(n_params(n_total, n_out), SeedTree(3), NIPESConfig(budget=20))
    learner = DeadInputs(inner, n_in, n_total, n_out)
    assert learner.best_params is None
    while not learner.done:
        batch = learner.ask()
        assert all(c.params.shape == (n_params(n_in, n_out),) and not c.params.flags.writeable for c in batch)
        for c in batch:
            learner.tell(c.id, synthetic_result(c.params))
    assert inner.cma.n == n_params(n_total, n_out) == n_params(n_in, n_out) + 6 * (n_in + 1)
    assert learner.best_params.shape == (n_params(n_in, n_out),)
    assert learner.n_evals == inner.n_evals >= 20 and learner.best_id == inner.best_id


def test_a_run_with_reference_inputs_completes_and_verifies(tmp_path, capsys) -> None:
    from pathlib import Path

    import polars as pl

    from asyncevo.cli import main  # the commands in this process: the claim is the run and its verification

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "run"
    sets = ["learning.inputs=reference", "task.evaluator=kinematic", "evolution.pool_size=4", "stop.robots=8",
            "learning.pop_size=4", "learning.budget=8", "task.duration=12.0", "cluster.cores=4"]
    code = main(["run", str(root / "scenarios" / "quickstart.toml"), "--out", str(out), "--quiet", *[a for s in sets for a in ("--set", s)]])
    assert code == 0, capsys.readouterr().err
    robots = pl.read_parquet(out / "robots.parquet").filter(pl.col("best_params").is_not_null())
    assert robots.height > 0  # ToF-only controllers in the records
    code = main(["verify", str(out), "--recompute", "4"])
    assert code == 0, "".join(capsys.readouterr())
