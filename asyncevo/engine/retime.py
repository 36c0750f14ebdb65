"""Re-timing a recorded run's evaluation dependency graph on other clusters.

The recorded *work* is kept fixed: the same robots, each learner's generations with the same
evaluations and their recorded virtual durations, and the same pool updates. Dependencies: a
learner's generation becomes ready when its previous generation has completed; a robot is born at the
pool update that made it; update k waits for the N robots whose finishing triggered it in the records
(and for update k - 1), and its children start when the master has finished it (``cluster.update_s``,
:mod:`asyncevo.engine.master`). The schedule is simulated with the engine's own virtual cluster, ready queue and
event structure (each learner runs :func:`~asyncevo.engine.cluster.generations`, the engine's own
generation wait, on its recorded generations), and dispatch orders
see the same job attributes as in the run (eval id, robot, ready time and the cost model's expected
duration, which the caller recomputes from the run's config and bodies), so on the recorded core count
and dispatch order it reproduces the recorded schedule exactly, whichever order that is (``random``
draws from the same dispatch stream the run used).

For a synchronous run (N = P) this answers exactly "what would this run have cost on that cluster",
since its outcome does not depend on timing. For an asynchronous run the real outcome on another
cluster would differ (other robots would finish first and mate); re-timing shows the cost of the same
work.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl
import simpy

from asyncevo.engine.cluster import Job, VirtualCluster, generations
from asyncevo.engine.master import Master
from asyncevo.engine.queue import ReadyQueue
from asyncevo.protocols import EvalResult
from asyncevo.seeding import SeedTree


class RecordedDurations:
    """The :class:`~asyncevo.protocols.Durations` of a recorded run: each evaluation's recorded one."""

    def __init__(self, durations: dict[int, float]) -> None:
        self.durations = durations

    def duration(self, eval_id: int, body: Any, result: EvalResult, cpu_s: float) -> float:
        return self.durations[eval_id]


_NO_RESULT = EvalResult(0.0, np.zeros((0, 0), dtype=bool), np.zeros((0, 2)), True, 0.0, 0)


class _Recorded:
    """The handle of a recorded evaluation: its result is not needed (the duration is recorded)."""

    __slots__ = ()

    def result(self) -> tuple[EvalResult, float]:
        return _NO_RESULT, 0.0


_RECORDED = _Recorded()


def _told(jobs: list[Job]) -> None:
    """A recorded generation needs no learner told: its successors are recorded too."""


@dataclass(frozen=True)
class _Cand:
    """A recorded candidate (a :class:`~asyncevo.protocols.Candidate`; its parameters are not needed)."""

    id: int
    generation: int
    restart: int

    @property
    def params(self) -> np.ndarray:
        return _NO_PARAMS


_NO_PARAMS = np.zeros(0)


@dataclass
class Schedule:
    """A re-timed schedule: one row per evaluation (core, t_ready, t_start, t_end) and its summary."""

    cores: int
    dispatch: str
    jobs: pl.DataFrame
    makespan_s: float
    utilisation: float
    mean_wait_s: float
    max_wait_s: float

    def summary(self) -> dict[str, float | int | str]:
        return {
            "cores": self.cores,
            "dispatch": self.dispatch,
            "evaluations": self.jobs.height,
            "makespan_s": self.makespan_s,
            "mean_utilisation": self.utilisation,
            "mean_wait_s": self.mean_wait_s,
            "max_wait_s": self.max_wait_s,
        }


@dataclass(frozen=True)
class WorkGraph:
    """What re-timing needs of a run: evaluations by robot and generation, births, update triggers."""

    seed: int
    evaluations: pl.DataFrame  # eval_id, robot_id, candidate, generation, restart, duration_s, expected_s, completed
    robots: pl.DataFrame  # robot_id, born_update, pool_index
    entered: tuple[int, ...]  # per pool update: robots that had entered the pool when it happened
    update_s: float = 0.0  # the master's virtual seconds per pool update (cluster.update_s)

    @classmethod
    def from_tables(cls, seed: int, evaluations: pl.DataFrame, unfinished: pl.DataFrame, robots: pl.DataFrame,
                    pool: pl.DataFrame, expected_s: dict[int, float], update_s: float = 0.0) -> "WorkGraph":
        """``expected_s``: eval id -> the expected duration (s) the run's dispatch order saw."""
        cols = ["eval_id", "robot_id", "candidate", "generation", "restart"]
        done = evaluations.select(*cols, (pl.col("t_end") - pl.col("t_start")).alias("duration_s"), pl.lit(True).alias("completed"))
        busy = unfinished.select(*cols, (pl.col("t_end") - pl.col("t_start")).alias("duration_s"), pl.lit(False).alias("completed"))
        work = pl.concat([done, busy]).sort("eval_id")
        work = work.with_columns(pl.Series("expected_s", [expected_s[e] for e in work["eval_id"].to_list()], dtype=pl.Float64))
        entered = pool.group_by("update").agg(pl.col("entered").first()).sort("update")["entered"].to_list()
        return cls(seed, work, robots.select("robot_id", "born_update", "pool_index").sort("robot_id"), tuple(int(e) for e in entered), update_s)


def retime(graph: WorkGraph, cores: int, dispatch: str = "fifo") -> Schedule:
    """Simulate the recorded work on ``cores`` virtual cores with the given dispatch order."""
    env = simpy.Environment()
    tree = SeedTree(graph.seed)
    durations = dict(zip(graph.evaluations["eval_id"].to_list(), graph.evaluations["duration_s"].to_list()))
    cluster = VirtualCluster(env, cores, ReadyQueue(dispatch, tree.rng("dispatch")), RecordedDurations(durations))
    by_robot: dict[int, list[list[tuple[int, _Cand, float]]]] = {}  # robot -> its generations' evaluations
    columns = ("eval_id", "robot_id", "candidate", "generation", "restart", "expected_s")
    for eid, rid, cand, gen, restart, expected in graph.evaluations.select(*columns).iter_rows():
        gens = by_robot.setdefault(rid, [])
        if not gens or gens[-1][0][1].generation != gen:
            gens.append([])
        gens[-1].append((eid, _Cand(cand, gen, restart), expected))
    finished_ids = set(graph.robots.filter(pl.col("pool_index") >= 0)["robot_id"].to_list())
    # update k waits for the robots that entered the pool since update k - 1 (as recorded: the start-up
    # update waits for the whole initial population, later ones for N robots)
    by_index = dict(graph.robots.filter(pl.col("pool_index") >= 0).select("pool_index", "robot_id").iter_rows())
    trigger = {k: {by_index[i] for i in range(graph.entered[k - 1] if k else 0, graph.entered[k])}
               for k in range(len(graph.entered))}
    children: dict[int, list[int]] = {}
    for rid, upd in graph.robots.select("robot_id", "born_update").iter_rows():
        children.setdefault(upd, []).append(rid)
    done_robots: set[int] = set()
    state = {"next_update": 0}
    records: list[Job] = []

    def start(rid: int) -> None:
        env.process(learn(rid))

    master = Master(graph.update_s)

    def start_after(rids: list[int], delay_s: float) -> Generator[simpy.Event, Any, None]:
        yield env.timeout(delay_s)
        for rid in rids:
            start(rid)

    def learn(rid: int) -> Generator[simpy.Event, Any, None]:
        recorded = iter(by_robot.get(rid, []))

        def ask() -> list[Job] | None:
            gen = next(recorded, None)
            if gen is None:
                return None
            jobs = [cluster.job(eid, rid, cand, _RECORDED, expected) for eid, cand, expected in gen]
            records.extend(jobs)
            return jobs

        yield from generations(cluster, ask, _told)
        if rid in finished_ids:
            done_robots.add(rid)
            while state["next_update"] in trigger and trigger[state["next_update"]] <= done_robots:
                at = master.children_start(env.now)  # the master takes update_s per update, one at a time
                born = children.get(state["next_update"], [])
                if at > env.now and born:
                    env.process(start_after(born, at - env.now))
                else:
                    for child in born:
                        start(child)
                state["next_update"] += 1

    for rid in children.get(-1, []):
        start(rid)
    env.run()
    return _schedule(graph, records, cores, dispatch)


def _schedule(graph: WorkGraph, records: list[Job], cores: int, dispatch: str) -> Schedule:
    """The re-timed jobs as a table, with the makespan, utilisation and waits of the completed ones."""
    completed = set(graph.evaluations.filter(pl.col("completed"))["eval_id"].to_list())
    frame = pl.DataFrame(
        {
            "eval_id": [j.eval_id for j in records],
            "robot_id": [j.robot_id for j in records],
            "core": [j.core for j in records],
            "t_ready": [j.t_ready for j in records],
            "t_start": [j.t_start for j in records],
            "t_end": [j.t_end for j in records],
        },
        schema={"eval_id": pl.Int64, "robot_id": pl.Int64, "core": pl.Int64, "t_ready": pl.Float64, "t_start": pl.Float64, "t_end": pl.Float64},
    ).sort("eval_id")
    frame = frame.with_columns(pl.col("eval_id").is_in(list(completed)).alias("completed"))
    done = frame.filter(pl.col("completed"))
    makespan = float(done["t_end"].max()) if done.height else 0.0
    # busy core-seconds within [0, makespan]
    busy = float((frame["t_end"].clip(upper_bound=makespan) - frame["t_start"].clip(upper_bound=makespan)).sum())
    wait = (done["t_start"] - done["t_ready"]).to_numpy() if done.height else np.zeros(1)
    return Schedule(
        cores=cores,
        dispatch=dispatch,
        jobs=frame,
        makespan_s=makespan,
        utilisation=busy / (cores * makespan) if makespan > 0 else 0.0,
        mean_wait_s=float(wait.mean()),
        max_wait_s=float(wait.max()),
    )
