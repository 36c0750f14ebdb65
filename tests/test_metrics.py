"""The study's metrics against values worked out by hand on small hand-made records."""

from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest

from asyncevo.report import metrics as m


def robots_frame(rows: list[dict]) -> pl.DataFrame:
    base = {"parent_a": -1, "parent_b": -1, "learn_start": 0.0, "learn_end": None, "pool_index": -1, "fitness": None, "genome": "",
            "width": 1, "depth": 1, "height": 1, "n_wheels": 0, "n_sensors": 0, "n_leg_joints": 0, "n_casters": 0}
    return pl.DataFrame([{**base, **r} for r in rows], schema_overrides={"learn_end": pl.Float64, "fitness": pl.Float64})


# Three robots finish in the order 0, 2, 1 (pool_index 0, 1, 2); P = 2, N = 1.
#   robot 0: fitness 0.5, learns 0 -> 10 s,  11 x 11 x 11 voxels, 2 wheels, 4 leg joints, 2 casters -> morph 3 + 8/16 = 3.5
#   robot 2: fitness 0.7, learns 10 -> 14 s, 8 x 8 x 4, 1 wheel, 1 sensor                          -> morph 20/11 + 2/16
#   robot 1: fitness 0.3, learns 0 -> 20 s,  5 x 5 x 5, 2 leg joints                              -> morph 15/11 + 2/16
# robot 3 (child of 0 and 2) and robot 4 (child of 0 and 0) are still learning at the end.
ROBOTS = robots_frame([
    {"robot_id": 0, "learn_end": 10.0, "pool_index": 0, "fitness": 0.5, "width": 11, "depth": 11, "height": 11, "n_wheels": 2, "n_leg_joints": 4, "n_casters": 2},
    {"robot_id": 1, "learn_end": 20.0, "pool_index": 2, "fitness": 0.3, "width": 5, "depth": 5, "height": 5, "n_leg_joints": 2},
    {"robot_id": 2, "learn_start": 10.0, "learn_end": 14.0, "pool_index": 1, "fitness": 0.7, "width": 8, "depth": 8, "height": 4, "n_wheels": 1, "n_sensors": 1},
    {"robot_id": 3, "parent_a": 0, "parent_b": 2, "learn_start": 14.0},
    {"robot_id": 4, "parent_a": 0, "parent_b": 0, "learn_start": 20.0},
])
POOL = pl.DataFrame({"update": [0, 1, 1, 2, 2], "time": [10.0, 14.0, 14.0, 20.0, 20.0], "entered": [1, 2, 2, 3, 3],
                     "robot_id": [0, 0, 2, 2, 1], "position": [0, 0, 1, 0, 1]})
MORPH = {0: 3.5, 1: 15 / 11 + 2 / 16, 2: 20 / 11 + 2 / 16}


def test_morph_value_is_the_summed_normalised_features():
    values = dict(ROBOTS.select("robot_id", m.MORPH_VALUE).iter_rows())
    for rid, expected in MORPH.items():
        assert values[rid] == pytest.approx(expected)


def test_morph_value_agrees_with_the_body_package():
    from asyncevo.body import decode, morph_variance_value, random_genome

    rng = np.random.default_rng(5)
    for _ in range(5):
        plan = decode(random_genome(rng))
        w, d, h = plan.extent()
        row = robots_frame([{"robot_id": 0, "width": w, "depth": d, "height": h, "n_wheels": plan.n_wheels, "n_sensors": plan.n_sensors,
                             "n_leg_joints": plan.n_leg_joints, "n_casters": plan.n_casters}])
        assert row.select(m.MORPH_VALUE).item() == pytest.approx(morph_variance_value(plan))


def test_pool_stats_by_hand():
    s = m.pool_stats(POOL, ROBOTS)
    assert s["update"].to_list() == [0, 1, 2]
    assert s["robots_entered"].to_list() == [1, 2, 3]
    assert s["size"].to_list() == [1, 2, 2]
    assert s["mean_fitness"].to_list() == pytest.approx([0.5, 0.6, 0.5])
    assert s["min_fitness"].to_list() == pytest.approx([0.5, 0.5, 0.3])
    assert s["max_fitness"].to_list() == pytest.approx([0.5, 0.7, 0.7])
    # population variance of two values a, b is ((a - b) / 2)^2
    assert s["morph_variance"].to_list() == pytest.approx([0.0, ((MORPH[0] - MORPH[2]) / 2) ** 2, ((MORPH[2] - MORPH[1]) / 2) ** 2])
    # learning times: robot 0 10 s, robot 2 4 s, robot 1 20 s
    assert s["mean_learn_time"].to_list() == pytest.approx([10.0, 7.0, 12.0])
    assert s["entered_mean_learn_time"].to_list() == pytest.approx([10.0, 7.0, 34 / 3])
    assert s["learn_time_ratio"].to_list() == pytest.approx([1.0, 1.0, 12 / (34 / 3)])


def test_pool_stats_counts_robots_as_recorded():
    # an update recorded after two robots had entered (N = 2, or a start-up update of P = 2)
    s = m.pool_stats(POOL.filter(pl.col("update") == 0).with_columns(pl.lit(2).alias("entered")), ROBOTS)
    assert s["robots_entered"].to_list() == [2]
    assert s["entered_mean_learn_time"].to_list() == pytest.approx([7.0])  # robots 0 and 2
    assert m.pool_stats(POOL.clear(), ROBOTS).height == 0


def test_time_to_levels_is_when_a_robot_of_the_level_entered_the_pool():
    # N = 1 here: each robot enters at the update its arrival triggers (robot 2, fitness 0.7, at 14 s)
    assert m.time_to_levels(ROBOTS, POOL, [0.4, 0.6, 0.9]) == {"t_to_0.4": 10.0, "t_to_0.6": 14.0, "t_to_0.9": None}
    # N = 2: robots 0 and 2 (learned by 10 and 14 s) enter together at the batch's update at 14 s, robot 1 at 20 s
    batched = POOL.filter(pl.col("update") > 0).with_columns(pl.col("update") - 1)
    assert m.time_to_levels(ROBOTS, batched, [0.4, 0.25]) == {"t_to_0.4": 14.0, "t_to_0.25": 14.0}
    # a robot that learned but never entered (removed before its update, or the stop came first) reaches nothing
    assert m.time_to_levels(ROBOTS, POOL.filter(pl.col("robot_id") != 2), [0.6]) == {"t_to_0.6": None}
    # the same answer as the time-to-target of the pool's best robot
    curve = m.progress_curve(m.pool_stats(batched, ROBOTS), pl.DataFrame(schema={"t_start": pl.Float64, "t_end": pl.Float64, "cpu_s": pl.Float64}), None)
    best = m.time_to_target(curve, [0.4]).filter(pl.col("signal") == "best")
    assert best["time_s"].to_list() == [14.0]


def test_final_pool_and_entered():
    assert m.final_pool(POOL)["robot_id"].to_list() == [2, 1]
    assert m.entered(ROBOTS)["robot_id"].to_list() == [0, 2, 1]


def test_top_robots_takes_the_fittest_entrants_ties_to_the_earlier():
    robots = pl.concat([ROBOTS, robots_frame([{"robot_id": 5, "learn_end": 30.0, "pool_index": 3, "fitness": 0.5}])], how="diagonal_relaxed")
    assert m.top_robots(robots, 2)["robot_id"].to_list() == [2, 0]
    assert m.top_robots(robots, 3)["robot_id"].to_list() == [2, 0, 5]
    assert m.top_robots(robots, 10).height == 4  # robots 3 and 4 never entered


TRAJ = pl.DataFrame({
    "robot_id": [0, 0, 0, 1, 1, 1, 2, 2, 2],
    "point": [0, 1, 2] * 3,
    "x": [0.0, 0.0, 0.0, 3.0, 3.0, 0.0, 0.0, 0.0, 0.0],
    "y": [0.0, 0.0, 0.0, 4.0, 4.0, 0.0, 1.0, 1.0, 1.0],
})


def test_behavioural_variance_is_the_mean_pairwise_mean_distance():
    d01 = (5 + 5 + 0) / 3
    d02 = (1 + 1 + 1) / 3
    d12 = (math.sqrt(18) + math.sqrt(18) + 1) / 3
    assert m.behavioural_variance(TRAJ, [0, 1, 2]) == pytest.approx((d01 + d02 + d12) / 3)
    assert m.behavioural_variance(TRAJ, [0, 1, 9]) == pytest.approx(d01)  # robot 9 has no trajectory
    assert math.isnan(m.behavioural_variance(TRAJ, [0]))
    # only the points every trajectory has are compared
    assert m.behavioural_variance(TRAJ.filter(~((pl.col("robot_id") == 1) & (pl.col("point") == 2))), [0, 1]) == pytest.approx(5.0)


def test_top_summary_by_hand():
    s = m.top_summary(ROBOTS, TRAJ, k=2)  # robots 2 and 0
    assert s["top_n"] == 2
    assert s["top_fitness"] == pytest.approx(0.6)
    assert s["top_morph_variance"] == pytest.approx(((MORPH[0] - MORPH[2]) / 2) ** 2)
    assert s["top_behaviour_variance"] == pytest.approx(1.0)
    assert math.isnan(m.morph_variance(ROBOTS.clear()))


def evals_frame(rows: list[tuple]) -> pl.DataFrame:
    cols = ("eval_id", "robot_id", "candidate", "generation", "restart", "core", "t_ready", "t_start", "t_end")
    return pl.DataFrame([dict(zip(cols, r)) for r in rows], schema={c: (pl.Float64 if c.startswith("t_") else pl.Int64) for c in cols})


# two cores: core 0 runs e0 (0-2 s); core 1 runs e1 (0-1 s) then e2 (ready at 0.5, runs 1-4 s);
# e3 is in flight on core 0 at the stop (3-6 s).
EVALS = evals_frame([(0, 0, 0, 0, 0, 0, 0.0, 0.0, 2.0), (1, 0, 1, 0, 0, 1, 0.0, 0.0, 1.0), (2, 1, 0, 0, 0, 1, 0.5, 1.0, 4.0)])
UNFINISHED = evals_frame([(3, 1, 1, 0, 0, 0, 2.5, 3.0, 6.0)])


def test_utilisation_by_hand():
    assert m.makespan(EVALS) == 4.0
    u = m.utilisation(EVALS, None, cores=2, bins=2)
    assert u["utilisation"].to_list() == pytest.approx([1.0, 0.5])  # [0, 2]: 2 + 1 + 1 of 4; [2, 4]: 2 of 4
    assert m.mean_utilisation(EVALS, None, cores=2) == pytest.approx(6 / 8)
    # the evaluation in flight counts from 3 s to the makespan
    assert m.utilisation(EVALS, UNFINISHED, cores=2, bins=2)["utilisation"].to_list() == pytest.approx([1.0, 0.75])
    assert m.mean_utilisation(EVALS, UNFINISHED, cores=2) == pytest.approx(7 / 8)


def test_waiting_times_by_hand():
    assert m.waiting_times(EVALS)["wait"].to_list() == pytest.approx([0.0, 0.0, 0.5])
    s = m.waiting_summary(EVALS)
    assert s["wait_mean_s"] == pytest.approx(0.5 / 3)
    assert s["wait_median_s"] == 0.0
    assert s["wait_p95_s"] == pytest.approx(0.45)  # linear interpolation at rank 1.9 of 0, 0, 0.5
    assert s["wait_max_s"] == 0.5
    assert s["waited_share"] == pytest.approx(1 / 3)
    w = m.waiting_over_time(EVALS, bins=4)  # bins of 1 s by readiness: e0, e1, e2 all ready in [0, 1)
    assert w["n"].to_list() == [3]
    assert w["mean_wait"].to_list() == pytest.approx([0.5 / 3])
    assert w["max_wait"].to_list() == pytest.approx([0.5])
    assert math.isnan(m.waiting_summary(EVALS.clear())["wait_mean_s"])


def test_queue_over_time_by_hand():
    q = m.queue_over_time(EVALS, UNFINISHED, points=17)  # every 0.25 s from 0 to 4
    at = dict(zip(np.round(q["time"].to_numpy(), 6), zip(q["waiting"].to_list(), q["running"].to_list())))
    assert at[0.0] == (0, 2)
    assert at[0.75] == (1, 2)  # e2 ready at 0.5, waits for core 1
    assert at[1.0] == (0, 2)  # e1 ended, e2 started
    assert at[2.75] == (1, 1)  # e3 ready at 2.5, starts at 3
    assert at[3.5] == (0, 2)


def test_learner_populations_by_hand():
    rows = [(i, 0, i, 0, 0, 0, 1.0 + i, 2.0, 3.0) for i in range(3)] + [(3 + i, 0, i, 1, 1, 0, 5.0, 6.0, 7.0) for i in range(6)]
    rows += [(9, 7, 0, 0, 0, 0, 6.0, 7.0, 8.0)]
    evals = evals_frame(rows)
    p = m.learner_populations(evals)
    assert p.select("robot_id", "restart", "generation", "t_ready", "size").rows() == [(0, 0, 0, 1.0, 3), (0, 1, 1, 5.0, 6), (7, 0, 0, 6.0, 1)]
    robots = robots_frame([{"robot_id": 0, "learn_end": 9.0}, {"robot_id": 7}])
    assert m.learner_populations(evals, robots)["robot_id"].to_list() == [0, 0]  # robot 7 still learning


def test_offspring_counts_by_hand():
    assert m.offspring_counts(ROBOTS).rows() == [(0, 3), (2, 1)]


def test_evaluation_time_bias_by_hand():
    b = m.evaluation_time_bias(ROBOTS, POOL)
    # children: robot 0 (10 s) three, robot 2 (4 s) one, robot 1 (20 s) none
    assert b["parent_learn_time"] == pytest.approx((3 * 10 + 1 * 4) / 4)
    assert b["entered_learn_time"] == pytest.approx(34 / 3)
    assert b["bias_ratio"] == pytest.approx(8.5 / (34 / 3))
    # ranks of time (2, 1, 3) against children (3, 2, 1): d = (-1, -1, 2), rho = 1 - 6 * 6 / (3 * 8)
    assert b["spearman_rho"] == pytest.approx(-0.5)
    # when the last update came after two robots had entered, only robots 0 and 2 (pool index < 2) had a chance
    b2 = m.evaluation_time_bias(ROBOTS, POOL.filter(pl.col("update") == 0).with_columns(pl.lit(2).alias("entered")))
    assert b2["entered_learn_time"] == pytest.approx(7.0)
    assert math.isnan(m.evaluation_time_bias(ROBOTS, POOL.clear())["bias_ratio"])


def test_morph_value_follows_the_runs_morph_extent():
    from types import SimpleNamespace

    from asyncevo.body.descriptor import morph_variance_value
    from asyncevo.body.encoding import encoding, plan_from_json

    enc = encoding("reference")
    rng = np.random.default_rng(2)
    texts = [enc.to_json(enc.random(rng)) for _ in range(3)]
    plans = [plan_from_json(t, "reference") for t in texts]
    cols = {"width": [p.extent()[0] for p in plans], "depth": [p.extent()[1] for p in plans], "height": [p.extent()[2] for p in plans],
            "n_wheels": [p.n_wheels for p in plans], "n_sensors": [p.n_sensors for p in plans],
            "n_leg_joints": [p.n_leg_joints for p in plans], "n_casters": [p.n_casters for p in plans], "genome": texts}
    robots = pl.DataFrame(cols)
    voxels = m.with_morph_value(robots, SimpleNamespace(morph_extent="voxels", body_encoding="reference"))
    assert voxels["morph_value"].to_list() == pytest.approx([morph_variance_value(p) for p in plans])
    conn = m.with_morph_value(robots, SimpleNamespace(morph_extent="connectors", body_encoding="reference"))
    assert conn["morph_value"].to_list() == pytest.approx([morph_variance_value(p, "connectors") for p in plans])
    assert m.morph_variance(conn) == pytest.approx(float(np.var([morph_variance_value(p, "connectors") for p in plans])))
