"""Parameter sweeps: a base scenario, a grid over any config keys, named variants, replicate seeds.

```toml
base = "../paper/ago.toml"          # relative to the sweep file
seeds = [1, 2, 3]                   # or: replicates = 3  (seeds 1..3)
levels = [0.1, 0.2]                 # fitness levels for the time-to-reach columns of the summary
targets = [0.2, 0.3]                # targets of the study's answer (time until the pool mean reaches F)
[set]                               # overrides applied to every point
"task.evaluator" = "kinematic"
[grid]                              # the cartesian product of these lists
"evolution.n_sync" = [1, 25]
"cluster.cores" = [8, 64]
[variants.sgo]                      # optional named variants (each a table of overrides)
"evolution.n_sync" = 25
```

Each point (variant x grid cell x seed) is one run directory under the sweep directory, named after
its values; ``summary.parquet`` holds one row per run, ``sweep.toml`` the sweep (:mod:`asyncevo.sweep_record`).
Re-running the same sweep skips complete runs and resumes partial ones (a run resumes from its own records).
In Python: ``Sweep.from_base("scenarios/paper/ago.toml", grid={"evolution.n_sync": [1, 25]}, seeds=[1, 2]).run("runs/n")``.
"""

from __future__ import annotations

import functools
import itertools
import math
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from asyncevo.config import (RunConfig, apply_sets, config_from_dict, overrides_dict, read_scenario, read_toml, scenario_from,
                             toml_value)
from asyncevo.overrides import flat, plain
from asyncevo.errors import UserError
from asyncevo.limits import check_point_count
from asyncevo.record.lock import RunLock
from asyncevo.record.rundir import RunDir, is_run_dir
from asyncevo.report.inputs import SUMMARY
from asyncevo.sweep_checks import check_design, check_fitness_lists, check_out_holds
from asyncevo.sweep_jobs import run_points
from asyncevo.sweep_record import SWEEP_RECORD, check_record_place, is_record, sweep_toml, write_sweep_record



@dataclass(frozen=True)
class Point:
    """One run of a sweep: its directory name, overrides, seed and resolved config."""

    name: str
    variant: str
    values: dict[str, Any]
    seed: int
    config: RunConfig


def _slug(value: Any) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", str(value))


def _assignment(key: str, value: Any) -> str:
    """``key=value`` with the value as TOML (a string escaped, a numpy scalar as its Python value)."""
    try:
        return f"{key}={toml_value(plain(value))}"
    except TypeError:
        return f"{key}={value!r}"  # refused, naming the value, where the config reads it


@dataclass
class Sweep:
    base: dict[str, Any]
    grid: dict[str, list[Any]] = field(default_factory=dict)
    variants: dict[str, dict[str, Any]] = field(default_factory=dict)
    seeds: list[int] = field(default_factory=lambda: [1])
    sets: dict[str, Any] = field(default_factory=dict)  # dotted keys (a list of "key=value" strings also works)
    levels: list[float] = field(default_factory=lambda: [0.1, 0.2, 0.3])
    targets: list[float] | None = None  # None: the reports derive them (asyncevo.report.study.default_targets)

    def __post_init__(self) -> None:
        for name, table in (("grid", self.grid), ("variants", self.variants)):
            if not isinstance(table, dict):
                raise UserError(f"Sweep: {name} must be a dict, not {table!r}")
        self.grid = dict(flat(list(self.grid.items())))  # a file's unquoted dotted keys: nested tables
        check_design("Sweep", self.seeds, self.grid, self.variants)
        check_fitness_lists("Sweep", "=", self.levels, self.targets)  # from_toml checked its file's raw values
        # one form however given (nested tables, "key=value" strings, ranges): equal sweeps, the same record
        self.sets = overrides_dict(self.sets)
        self.variants = {name: overrides_dict(o) for name, o in self.variants.items()}
        self.grid = {k: list(v) for k, v in self.grid.items()}
        self.seeds = list(self.seeds)
        self.levels = [float(v) for v in self.levels]
        self.targets = sorted({float(v) for v in self.targets}) if self.targets is not None else None

    @classmethod
    def from_base(cls, base: str | Path, **kwargs: Any) -> "Sweep":
        return cls(base=read_scenario(Path(base)), **kwargs)

    @classmethod
    def from_toml(cls, path: str | Path) -> "Sweep":
        """The sweep of a sweep file (``base`` a scenario's path, or the scenario inline as ``[base]``)."""
        try:
            return cls._from_toml(Path(path))
        except UserError as exc:
            if not is_record(Path(path)):
                raise
            raise UserError(f"{exc} ({path} is a sweep directory's record, damaged or edited: running the sweep's own "
                            "file into that directory again rewrites it)") from None

    @classmethod
    def _from_toml(cls, path: Path) -> "Sweep":
        data = read_toml(path)
        known = {"base", "seeds", "replicates", "levels", "targets", "set", "grid", "variants"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise UserError(f"sweep {path}: unknown key {unknown[0]}; known keys: {', '.join(sorted(known))}")
        if not isinstance(data.get("base"), (str, dict)):
            raise UserError(f"sweep {path}: needs base = \"path/to/scenario.toml\" (relative to the sweep file), "
                            "or the scenario itself as a [base] table")
        if "seeds" in data and "replicates" in data:
            raise UserError(f"sweep {path}: give seeds or replicates, not both")
        if "replicates" in data:
            n = data["replicates"]
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise UserError(f"sweep {path}: replicates = {n!r} must be a positive integer")
            seeds = list(range(1, n + 1))
        else:
            seeds = data.get("seeds", [1])
        for table in ("grid", "set", "variants"):
            if table in data and not isinstance(data[table], dict):
                raise UserError(f"sweep {path}: {table} must be a table ([{table}] with key = value lines)")
        grid, variants = data.get("grid", {}), data.get("variants", {})
        check_design(f"sweep {path}", seeds, grid, variants)
        levels, targets = data.get("levels", [0.1, 0.2, 0.3]), data.get("targets")
        check_fitness_lists(f"sweep {path}", " = ", levels, targets)
        if isinstance(data["base"], dict):  # the scenario inline (a sweep directory's sweep.toml: sweep_record)
            base = scenario_from(data["base"], f"sweep {path}: [base]", path.parent, empty_ok=True)
        else:
            base = read_scenario((path.parent / data["base"]).resolve())
        return cls(
            base=base,
            grid=grid,
            variants=variants,
            seeds=seeds,
            sets=data.get("set", {}),
            levels=levels,
            targets=targets,
        )

    def points(self) -> list[Point]:
        """Every run of the sweep, validated (a bad grid value is a UserError naming the point)."""
        keys = list(self.grid)
        variants = self.variants or {"": {}}
        for name in self.variants:
            if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,63}", name):
                raise UserError(f"sweep: variant name {name!r} must be a plain name (letters, digits, . _ + -, "
                                "at most 64, not starting with a dot): it names a run directory")
        for where, keys_of in (("grid", list(self.grid)), ("set", list(self.sets)),
                               *((f"variants.{name}", list(o)) for name, o in self.variants.items())):
            if "seed" in keys_of:
                raise UserError(f"sweep: seed in [{where}] would label runs with seeds they do not use; "
                                "give the replicate seeds as seeds = [...] or replicates = N instead")
        count = math.prod(len(v) for v in self.grid.values()) * len(variants) * len(self.seeds)
        check_point_count(count, lambda: config_from_dict(apply_sets(self.base, [_assignment(k, v) for k, v in self.sets.items()])))
        out = []
        for variant, overrides in variants.items():
            for combo in itertools.product(*(self.grid[k] for k in keys)):
                values = dict(zip(keys, combo))
                assignments = [_assignment(k, v) for k, v in {**self.sets, **overrides, **values}.items()]
                for seed in self.seeds:
                    data = apply_sets(self.base, assignments)
                    data["seed"] = seed
                    parts = ([variant] if variant else []) + [f"{k.split('.')[-1]}={_slug(v)}" for k, v in values.items()] + [f"s{seed}"]
                    name = "__".join(parts)
                    try:
                        config = config_from_dict(data)
                    except UserError as exc:
                        raise UserError(f"sweep point {name}: {exc}") from None
                    out.append(Point(name, variant, values, seed, config))
        twice = next((n for n, count in Counter(p.name for p in out).items() if count > 1), None)
        if twice is not None:
            raise UserError(f"sweep: two points get the same directory name {twice}; make the grid values and the seeds distinct")
        return out

    def run(self, out: str | Path, jobs: int = 1, progress: bool = True, executor: str = "local", ray_address: str | None = None,
            progress_every_s: float | None = None) -> pl.DataFrame:
        """Run every point, skipping complete runs; returns and writes the summary (``summary.parquet``)
        and the study's answer table (``answer.parquet``, ``answer.csv``, ``time_to_target.parquet``:
        :func:`asyncevo.report.build.write_sweep_answer`).

        ``executor="local"``: ``jobs`` runs at a time in local processes; ``"ray"``: every run is a Ray
        task (one CPU each) on a local Ray or the cluster at ``ray_address``. ``progress``: the progress
        lines on stdout (:mod:`asyncevo.sweep_progress`; live lines with the local executor), live ones at
        most every ``progress_every_s`` real seconds (None: ``LIVE_EVERY_S``)."""
        out = Path(out)
        if out.exists() and not out.is_dir():
            raise UserError(f"sweep output {out} exists and is not a directory")
        if is_run_dir(out):  # its runs would go inside a run: refused before anything is planned
            raise UserError(f"sweep output {out} is a run directory, not a sweep's; choose a new or sweep directory")
        if jobs < 1:
            raise UserError(f"--jobs {jobs}: need at least one job")
        points = self.points()
        from asyncevo.config_tables import check_plugins
        from asyncevo.limits import check_fits
        from asyncevo.runner import check_arena, check_out_path

        check_out_path(out)
        _check_summary_files(out)  # found now, not after its runs
        check_record_place(out)
        record = sweep_toml(self)  # a value its record cannot hold is refused now, not once the sweep starts
        for p in points:
            check_fits(p.config, jobs if jobs > 1 else 0, flag="--jobs")
            check_plugins(p.config)  # every point's plug-ins (a cost trace, the physics step) before any starts
            try:
                check_arena(p.config)  # and its arena (a grid over arena files)
            except UserError as exc:
                raise UserError(f"sweep point {p.name}: {exc}") from None
        try:
            with RunLock(out):  # one writer per sweep directory: a second sweep into it is refused at once
                return self._run_locked(out, points, record, jobs, progress, executor, ray_address, progress_every_s)
        except KeyboardInterrupt as exc:  # the command line prints the note: how to go on
            from asyncevo.interrupts import as_interrupted

            stop = as_interrupted(exc)
            stop.note = stop.note or (f"the runs finished so far are kept in {out}; run the same sweep again to finish "
                                      "it (its interrupted runs resume)")
            raise stop from None

    def _run_locked(self, out: Path, points: list[Point], record: str, jobs: int, progress: bool, executor: str,
                    ray_address: str | None, every_s: float | None = None) -> pl.DataFrame:
        check_out_holds(out, points)
        check_record_place(out)  # (again, under the lock)
        todo = [p for p in points if not _complete(out / p.name)]
        skipped = len(points) - len(todo)
        from asyncevo.estimate import estimate_sweep
        from asyncevo.sweep_progress import LIVE_EVERY_S, SweepProgress, point_plans

        plans = point_plans({p.name: p.config for p in todo}) if progress else None
        tracker = SweepProgress(len(todo), jobs, estimate_sweep([p.config for p in todo], jobs).real_s, show=progress, plans=plans,
                                every_s=LIVE_EVERY_S if every_s is None else every_s)
        if progress:
            from asyncevo.design import print_warnings

            print_warnings(points, "sweep")  # once the sweep may start: after every input check
            print(f"sweep: {len(points)} runs, {skipped} already complete, {len(todo)} to run with {jobs} job(s)", flush=True)
        if executor not in ("local", "ray"):
            raise UserError(f"unknown sweep executor {executor!r}; choose local or ray")
        ray = None
        if executor == "ray":
            from asyncevo.executors.ray_actors import init_ray

            ray = init_ray(ray_address, None if ray_address else jobs)
        write_sweep_record(out, record)  # what this directory holds a sweep of: once it can start, before any run
        if ray is not None:
            from asyncevo.plugins import plugins_for_workers

            remote = ray.remote(num_cpus=1)(_run_ray_point)
            plugins = plugins_for_workers()  # Ray's workers do not inherit $ASYNCEVO_PLUGINS
            refs = {remote.remote(plugins, ray.cloudpickle.dumps(p.config), str((out / p.name).resolve())): p for p in todo}
            while refs:
                ready, _ = ray.wait(list(refs), num_returns=1)
                for ref in ready:
                    _settle(tracker, refs.pop(ref).name, lambda: _ray_result(ray, ref))
        elif jobs == 1:
            with tracker.ticking():  # the live lines of runs in this process
                for p in todo:
                    tracker.started(p.name)
                    report = functools.partial(tracker.update, p.name) if progress else None
                    _settle(tracker, p.name, lambda: _run_point(p.config, str(out / p.name), report))
        else:
            run_points(todo, out, jobs, lambda point: tracker.finished(point.name),
                       lambda point, message: tracker.failed(point.name, RuntimeError(message)), watch=tracker if progress else None)
        if tracker.failures:
            name, why = tracker.failures[0]
            rest = "the others are complete: " if len(tracker.failures) < len(todo) else ""
            raise UserError(f"sweep {out}: {len(tracker.failures)} of {len(todo)} runs failed ({name}: {why}); "
                            f"{rest}fix the cause and run the sweep again to finish them")
        summary = summarise(out, points, self.levels, self.targets)
        from asyncevo.report.build import write_sweep_answer

        _check_summary_files(out)  # again: the runs took their time; before the summary is written
        summary.write_parquet(out / SUMMARY)
        answer = write_sweep_answer(out)  # answer.parquet / answer.csv: which N reaches each target soonest, per M
        if progress:
            print(f"summary of {summary.height} runs written to {out / SUMMARY}", flush=True)
            if answer:
                print(f"answer table (which N reaches each target soonest, per M) written to {answer[1]}; asyncevo report {out} draws it", flush=True)
            else:
                print("no answer table: no target given, and no run's pool rose above the best start-up pool (the default targets' rule); "
                      "give targets = [...] in the sweep file, or --targets to asyncevo report", flush=True)
        return summary


def _settle(tracker: Any, name: str, result: Any) -> None:
    """Wait for one run's ``result()`` and count it done, or failed (its error kept, the sweep going on)."""
    try:
        result()
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # noqa: BLE001  (a run's failure is reported, the other runs go on)
        tracker.failed(name, exc)
    else:
        tracker.finished(name)


def _ray_result(ray: Any, ref: Any) -> Any:
    """A Ray task's result; its failure as the error the point itself raised (not Ray's wrapper)."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as exc:
        cause = getattr(exc, "cause", None)
        if isinstance(cause, Exception):
            raise cause from None
        raise


def _check_summary_files(out: Path) -> None:
    """A UserError if a folder stands where the sweep writes its record, summary or answer (nothing written)."""
    from asyncevo.record.disk import check_planned_files
    from asyncevo.report.build import answer_files

    check_planned_files(out, [out / SWEEP_RECORD, out / SUMMARY, *answer_files(out)], f"sweep {out}")


def _complete(run_dir: Path) -> bool:
    try:
        return RunDir(run_dir).complete
    except UserError:
        return False


def _run_point(config: RunConfig, out: str, progress: Any = None) -> dict[str, Any]:
    from asyncevo.runner import run

    return run(config, out, executor="inline", progress=progress)


def _run_ray_point(plugins: str, config: bytes, out: str) -> dict[str, Any]:
    """A point on a Ray worker: the driver's plug-ins loaded before its pickled config (which may name
    a plug-in's settings classes) is read."""
    import pickle

    from asyncevo.plugins import load_worker_plugins

    load_worker_plugins(plugins)
    return _run_point(pickle.loads(config), out)


def run_summary(run_dir: Path, levels: list[float], targets: list[float] | None = None) -> dict[str, Any]:
    """One summary row of a complete run directory (``t_mean_to_F``: virtual s until the pool mean
    first reached each target F, None when it never did)."""
    from asyncevo.report.metrics import time_to_levels

    run = RunDir(run_dir).require_complete()
    robots = run.table("robots")
    pool = run.table("pool")
    final = None
    if pool.height:
        last = pool.filter(pl.col("update") == pool["update"].max()).join(robots.select("robot_id", "fitness"), on="robot_id")
        final = float(last["fitness"].mean())
    entered = robots.filter(pl.col("pool_index") >= 0)
    return {
        "final_fitness": final,
        "best_fitness": float(entered["fitness"].max()) if entered.height else None,
        "robots": int(_or(run.recorded("robots_finished", "counts"), entered.height)),  # not recorded: the tables' count
        "evaluations": int(_or(run.recorded("evaluations", "counts"), run.table("evaluations").height)),
        "virtual_makespan_s": run.recorded("virtual_makespan_s", "counts"),  # None: not recorded
        "mean_core_utilisation": run.recorded("mean_core_utilisation", "counts"),
        "wall_clock_s": run.real_time_s,
        **time_to_levels(robots, pool, levels),
        **_targets_reached(run, robots, pool, targets or []),
    }


def _or(recorded: float | None, counted: int) -> float:
    return counted if recorded is None else recorded


def _targets_reached(run: RunDir, robots: pl.DataFrame, pool: pl.DataFrame, targets: list[float]) -> dict[str, float | None]:
    if not targets:
        return {}
    from asyncevo.report.metrics import pool_stats, progress_curve, time_to_target

    curve = progress_curve(pool_stats(pool, robots), run.table("evaluations"), run.table("unfinished"))
    ttt = time_to_target(curve, targets).filter(pl.col("signal") == "mean")
    return {f"t_mean_to_{t:g}": (v if v != float("inf") else None) for t, v in ttt.select("target", "time_s").iter_rows()}


def summarise(out: Path, points: list[Point], levels: list[float], targets: list[float] | None = None) -> pl.DataFrame:
    rows = []
    for p in points:
        row: dict[str, Any] = {"run": p.name, "variant": p.variant, "seed": p.seed}
        row.update({k: (v if not isinstance(v, bool) else int(v)) for k, v in p.values.items()})
        row.update(run_summary(out / p.name, levels, targets))
        rows.append(row)
    recorded = ("virtual_makespan_s", "mean_core_utilisation", "wall_clock_s")  # floats, null where not recorded
    return pl.DataFrame(rows, infer_schema_length=None).with_columns(pl.col(recorded).cast(pl.Float64))
