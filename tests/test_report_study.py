"""The study's answer: time to target with censoring, the default targets, and answer tables whose
answer is known by construction (a cluster schedule under which N = 1 must win at large M, and one
under which N = P must)."""

from __future__ import annotations

import heapq
import math

import numpy as np
import polars as pl
import pytest

from asyncevo.report import metrics, study

P, ROBOTS, SEEDS = 6, 60, (1, 2, 3, 4, 5, 6)


def progress_of(entries: np.ndarray, fitness: np.ndarray, n_sync: int) -> pl.DataFrame:
    """The pool after each update when robot k (in entry order) entered at ``entries[k]`` with
    ``fitness[k]``: removal of the oldest, an update once the first P are in, then every N robots."""
    rows = []
    for update, k in enumerate(range(P, ROBOTS + 1, n_sync)):
        pool = fitness[k - P:k]
        rows.append({"update": update, "time": float(entries[k - 1]), "mean_fitness": float(pool.mean()), "max_fitness": float(pool.max()),
                     "cpu_s": float(entries[k - 1]), "evaluations": float(k)})
    end = float(entries[-1])
    rows.append({"update": -1, "time": end, "mean_fitness": None, "max_fitness": None, "cpu_s": end, "evaluations": float(ROBOTS)})
    return pl.DataFrame(rows)


def entry_times(durations: np.ndarray, n_sync: int) -> np.ndarray:
    """P learners at once on enough cores: N = 1 starts a new robot whenever one finishes; N = P
    waits for the whole generation (the barrier)."""
    if n_sync == P:
        ends, t = [], 0.0
        for g in range(0, ROBOTS, P):
            gen = t + durations[g:g + P]
            ends += sorted(gen)
            t = gen.max()
        return np.array(ends)
    slots = [(float(d), i) for i, d in enumerate(durations[:P])]
    heapq.heapify(slots)
    ends, nxt = [], P
    while slots:
        t, _ = heapq.heappop(slots)
        ends.append(t)
        if nxt < ROBOTS:
            heapq.heappush(slots, (t + float(durations[nxt]), nxt))
            nxt += 1
    return np.array(ends)


def study_frames(case: str) -> tuple[pl.DataFrame, pl.DataFrame]:
    per_run, progress = [], []
    for cores in (4, 64):
        for n in (1, P):
            for seed in SEEDS:
                rng = np.random.default_rng(seed)
                if case == "async-wins" and cores == 64:
                    durations = rng.lognormal(0.0, 1.0, ROBOTS)  # heterogeneous learners, no queueing: the barrier costs N = P
                else:
                    durations = np.full(ROBOTS, 1.0)  # equal learners (a saturated cluster serialises both the same way)
                entries = entry_times(durations, n)
                gain = 1.0 if (case == "async-wins" or n == P) else 0.5  # case "sync-wins": evolution per robot half as fast at N = 1
                fitness = gain * np.arange(ROBOTS) / ROBOTS + 0.01 * rng.random(ROBOTS)
                run = f"N{n}-M{cores}-s{seed}"
                per_run.append({"run": run, "variant": f"N={n}, M={cores}", "design": "", "cores": cores, "n_sync": n, "pool_size": P,
                                "final_fitness": float(fitness[-P:].mean())})
                progress.append(progress_of(entries, fitness, n).with_columns(pl.lit(run).alias("run")))
    return pl.DataFrame(per_run), pl.concat(progress)


def test_time_to_target_and_censoring_by_hand():
    curve = pl.DataFrame({"update": [0, 1, 2, -1], "time": [10.0, 20.0, 30.0, 35.0], "mean_fitness": [0.1, 0.3, 0.2, None],
                          "max_fitness": [0.4, 0.5, 0.6, None], "cpu_s": [40.0, 80.0, 120.0, 140.0], "evaluations": [10.0, 20.0, 30.0, 35.0]})
    t = metrics.time_to_target(curve, [0.25, 0.5, 0.9]).sort(["signal", "target"])
    mean = t.filter(pl.col("signal") == "mean")
    assert mean["reached"].to_list() == [True, False, False]
    assert mean.select("time_s", "cpu_s", "evaluations").row(0) == (20.0, 80.0, 20.0)
    assert mean["time_s"][1] == math.inf and mean["end_time_s"][1] == 35.0 and mean["end_cpu_s"][1] == 140.0  # censored, its end kept
    best = t.filter(pl.col("signal") == "best")
    assert best["time_s"].to_list() == [10.0, 20.0, math.inf]
    # the median counts a censored run as not reached; the ECDF never counts it
    assert study.censored_quantile([5.0, 7.0, math.inf], 0.5) == 7.0
    assert study.censored_quantile([5.0, math.inf, math.inf], 0.5) == math.inf
    assert study.censored_quantile([1.0, 2.0, 3.0, math.inf], 0.25) == pytest.approx(1.75)
    assert metrics.reached_fraction([5.0, 7.0, math.inf, math.inf], np.array([0.0, 5.0, 6.0, 100.0, 1e9])).tolist() == [0.0, 0.25, 0.25, 0.5, 0.5]


def test_spent_by_counts_the_part_of_a_running_evaluation():
    ev = pl.DataFrame({"t_start": [0.0, 1.0], "t_end": [2.0, 5.0]})
    unfinished = pl.DataFrame({"t_start": [3.0, None], "t_end": [None, None]}, schema={"t_start": pl.Float64, "t_end": pl.Float64})
    cpu, done = metrics.spent_by(ev, unfinished, np.array([0.0, 2.0, 4.0, 10.0]))
    assert cpu.tolist() == pytest.approx([0.0, 3.0, 2.0 + 3.0 + 1.0, 2.0 + 4.0 + 7.0])
    assert done.tolist() == [0.0, 1.0, 1.0, 2.0]


def test_a_censored_group_and_its_answer():
    per_run, progress = study_frames("async-wins")
    # two of the six N = 1 runs at M = 4 never reach the target: their curves stop below it
    cut = [f"N1-M4-s{s}" for s in (1, 2)]
    progress = progress.with_columns(pl.when(pl.col("run").is_in(cut)).then(pl.col("mean_fitness") * 0.0).otherwise(pl.col("mean_fitness")).alias("mean_fitness"))
    ttt = study.ttt_frame(progress, per_run, [0.5])
    groups = study.group_costs(ttt).filter((pl.col("cores") == 4) & (pl.col("n_sync") == 1))
    assert groups["censored"].to_list() == [2] and groups["n"].to_list() == [6]
    assert math.isfinite(groups["q25"][0]) and math.isfinite(groups["median"][0]) and groups["q75"][0] == math.inf  # 4 reached, 2 not
    answer = study.answer_table(ttt).filter(pl.col("cores") == 4)
    assert answer["censored"].to_list() == [2] and answer["runs"].to_list() == [12]


def test_n1_wins_at_large_m_under_heterogeneous_learning_times():
    per_run, progress = study_frames("async-wins")
    targets = study.default_targets(per_run, progress)["mean"]
    assert len(targets) == 2 and 0 < targets[0] < targets[1]
    ttt = study.ttt_frame(progress, per_run, targets)
    answer = study.answer_table(ttt)
    big = answer.filter(pl.col("cores") == 64)
    assert big["best_n"].to_list() == [1, 1]
    assert (big["speedup"] > 1.3).all() and (big["n_best"] == len(SEEDS)).all()
    first = big.row(0, named=True)  # the halfway target: every run reached it, and the interval excludes "no speed-up"
    assert first["censored"] == 0 and first["speedup_lo"] > 1.0, first
    small = answer.filter(pl.col("cores") == 4)
    assert small["speedup"].to_list() == pytest.approx([1.0, 1.0], abs=0.05)  # equal learners: the barrier costs nothing
    assert study.answer_table(ttt).equals(answer)  # the seeded bootstrap gives the same interval again
    tests = study.time_tests(ttt)
    big_tests = tests.filter(pl.col("cores") == 64)
    halfway = big_tests.filter(pl.col("target") == targets[0]).row(0, named=True)
    assert halfway["p_holm"] < 0.05 and halfway["a12"] == 0.0 and halfway["note"] == ""  # every N = 1 run faster than every N = P run
    assert set(tests["family"].str.contains("each N against N = P within its M").to_list()) == {True}


def test_np_wins_when_asynchronous_evolution_is_slower_per_robot():
    per_run, progress = study_frames("sync-wins")
    ttt = study.ttt_frame(progress, per_run, [0.4])
    answer = study.answer_table(ttt)
    assert answer["best_n"].to_list() == [P, P]
    assert answer["speedup"].to_list() == [1.0, 1.0]  # the best is the reference itself
    groups = study.group_costs(ttt).filter(pl.col("n_sync") == 1)
    assert (groups["speedup"] < 0.8).all()


def test_targets_parsing():
    assert study.parse_targets("0.3, 0.2,0.3") == [0.2, 0.3]
    assert study.parse_targets(None) is None
    from asyncevo.errors import UserError

    with pytest.raises(UserError, match="separated by commas"):
        study.parse_targets("0.2;x")
    with pytest.raises(UserError, match="finite"):
        study.parse_targets("inf")


def hand_curves(rows: dict[str, list[tuple[float, float]]]) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Runs of one group each named ``N<n>-...``: ``rows[run]`` the (pool mean, pool best) after each
    update (one virtual second apart)."""
    per_run, progress = [], []
    for run, values in rows.items():
        n = int(run.split("-")[0][1:])
        per_run.append({"run": run, "variant": run, "design": "", "cores": 8, "n_sync": n, "pool_size": 4, "final_fitness": values[-1][0]})
        curve = [{"update": u, "time": float(u + 1), "mean_fitness": m, "max_fitness": b, "cpu_s": float(u + 1), "evaluations": float(u + 1)}
                 for u, (m, b) in enumerate(values)]
        curve.append({"update": -1, "time": float(len(values) + 1), "mean_fitness": None, "max_fitness": None, "cpu_s": 0.0, "evaluations": 0.0})
        progress.append(pl.DataFrame(curve).with_columns(pl.lit(run).alias("run")))
    return pl.DataFrame(per_run), pl.concat(progress)


def test_default_targets_lie_above_every_start_up_pool_for_each_signal():
    # the pool mean climbs from 0.1 to about 0.5; one lucky start-up robot puts the pool best at 0.9 at once
    per_run, progress = hand_curves({
        "N1-a": [(0.1, 0.9), (0.3, 0.9), (0.5, 0.95)], "N1-b": [(0.12, 0.6), (0.35, 0.8), (0.52, 0.99)],
        "N4-a": [(0.1, 0.5), (0.2, 0.7), (0.48, 0.96)], "N4-b": [(0.11, 0.4), (0.25, 0.6), (0.5, 0.97)]})
    targets = study.default_targets(per_run, progress)
    # mean: S = 0.12 (the highest start-up mean), L = 0.48 (the N = 4 group's lower median end): halfway and L
    assert targets["mean"] == [0.3, 0.48]
    # best: S = 0.9 (the lucky start-up), L = 0.95 (N = 1's lower median end): both above 0.9, where a rule taken
    # from the pool mean (0.3, 0.48) would be passed by every run's first update and measure nothing
    assert targets["best"] == [0.925, 0.95]
    ttt = study.ttt_frame(progress, per_run, targets)
    assert (ttt["time_s"] > 1.0).all()  # no run reaches a default target at its first update
    for signal in ("mean", "best"):
        groups = study.group_costs(ttt, signal)
        assert groups["median"].is_finite().all(), signal  # every group's median run reaches every default target
    # a signal that makes no progress beyond its start-up gets no default target (the report says so)
    flat_runs, flat = hand_curves({"N1-a": [(0.1, 0.9), (0.3, 0.9)], "N4-a": [(0.1, 0.9), (0.2, 0.9)]})
    flat_targets = study.default_targets(flat_runs, flat)
    assert flat_targets["best"] == [] and flat_targets["mean"] == [0.15, 0.2]
    assert study.default_targets(flat_runs, None) == {"mean": [], "best": []}
    # the user's targets apply to both signals
    assert set(study.ttt_frame(progress, per_run, [0.5]).select("signal", "target").unique().iter_rows()) == {("mean", 0.5), ("best", 0.5)}
