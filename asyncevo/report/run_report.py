"""The report of one run: evolution curves, the virtual cluster, the top robots, the run's records."""

from __future__ import annotations

import dataclasses
import json
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import polars as pl

from asyncevo.report import metrics
from asyncevo.report.figures import ReportFigure, TimeUnit, time_unit
from asyncevo.report.html import Html, Section, pre_block, table_html
from asyncevo.report.inputs import Run
from asyncevo.report.robot_figures import gallery_figure, trajectories_figure
from asyncevo.report.run_figures import (
    bias_figure,
    gantt_figure,
    learner_growth_figure,
    morph_variance_figure,
    pool_fitness_figure,
    pool_fitness_time_figure,
    waiting_figure,
)
from asyncevo.record.inputs import recorded_arena_text
from asyncevo.registry import Registry
from asyncevo.task import Arena, arena_from_dict, load_arena


def run_arena(run: Run) -> Arena | None:
    """The run's arena (a packaged name, or a TOML path as given or relative to the run directory)."""
    text = recorded_arena_text(run.manifest)
    if text is not None:  # the arena as the run used it, whatever became of its file
        return arena_from_dict(tomllib.loads(text), run.config.task.arena)
    name = run.config.task.arena
    for candidate in (name, str(run.path / name)):
        try:
            return load_arena(candidate)
        except (ValueError, OSError):
            continue
    return None


def run_summary_rows(run: Run) -> list[list[object]]:
    """Headline numbers of a run as (what, value) rows."""
    robots, pool, ev, unf, traj = (run.table(t) for t in ("robots", "pool", "evaluations", "unfinished", "trajectories"))
    robots = metrics.with_morph_value(robots, run.config.evolution)
    stats = metrics.pool_stats(pool, robots)
    top = metrics.top_summary(robots, traj)
    wait = metrics.waiting_summary(ev)
    bias = metrics.evaluation_time_bias(robots, pool)
    span = metrics.makespan(ev)
    cfg = run.config
    final = float(stats["mean_fitness"][-1]) if stats.height else float("nan")
    return [
        ["variant", f"P = {cfg.evolution.pool_size}, N = {run.n_sync}, removal {cfg.evolution.removal}, objective {cfg.evolution.objective}"],
        ["cluster", f"M = {run.cores} virtual cores, dispatch {cfg.cluster.dispatch}, cost model {cfg.cost.model}"],
        ["task", f"evaluator {cfg.task.evaluator}, arena {cfg.task.arena}, {cfg.task.duration:g} s per evaluation"],
        ["robots entered the parents' pool", metrics.entered(robots).height],
        ["robots born", robots.height],
        ["evaluations", ev.height],
        ["pool updates", stats.height],
        ["final pool mean fitness", final],
        ["best fitness", float(robots["fitness"].max()) if robots.height and robots["fitness"].max() is not None else float("nan")],
        [f"top {metrics.TOP_K}: mean fitness", top["top_fitness"]],
        [f"top {metrics.TOP_K}: morphological variance", top["top_morph_variance"]],
        [f"top {metrics.TOP_K}: behavioural variance (m)", top["top_behaviour_variance"]],
        ["final pool morphological variance", float(stats["morph_variance"][-1]) if stats.height else float("nan")],
        ["virtual makespan (s)", span],
        ["virtual makespan (h)", span / 3600.0],
        ["mean core utilisation (%)", metrics.mean_utilisation(ev, unf, run.cores) * 100.0],
        ["mean / max waiting time (virtual s)", f"{wait['wait_mean_s']:.3g} / {wait['wait_max_s']:.3g}"],
        ["evaluation-time bias ratio (parents / entrants)", bias["bias_ratio"]],
        ["real wall-clock of the run (s)", _real_time(run)],
    ]


def _real_time(run: Run) -> float | str:
    """The run's real time (s), or what a reader is told where there is none: never a made-up number."""
    value = run.real_time_s
    if value is None:
        return "not recorded" if run.complete else "not recorded yet (the run is being written)"
    return value


def _cell_text(value: object) -> str:
    """A summary value as the tables' CSV writes it: a missing number (nan) is an empty cell."""
    return "" if isinstance(value, float) and value != value else str(value)


def top_table(robots: pl.DataFrame) -> str:
    top = metrics.top_robots(robots).with_columns(metrics.LEARN_TIME, metrics.morph_value(robots))
    rows = [
        [rank, r["robot_id"], r["fitness"], r["pool_index"], r["n_evals"], r["learn_time"], r["n_wheels"], r["n_sensors"], r["n_legs"], r["n_casters"],
         f"{r['width']} x {r['depth']} x {r['height']}", r["n_voxels"], r["morph_value"], r["stop_reason"]]
        for rank, r in enumerate(top.iter_rows(named=True), start=1)
    ]
    cols = ["rank", "robot", "fitness", "pool index", "evaluations", "learning time (virtual s)", "wheels", "sensors", "legs", "casters",
            "chassis w x d x h (voxels)", "voxels", "morph value", "stop"]
    return table_html(cols, rows, text_columns=0)


@dataclass(frozen=True)
class RunView:
    """What a run report's parts read: the run, its tables, the pool statistics and the time unit."""

    run: Run
    robots: pl.DataFrame
    pool: pl.DataFrame
    evaluations: pl.DataFrame
    unfinished: pl.DataFrame
    trajectories: pl.DataFrame
    stats: pl.DataFrame
    unit: TimeUnit

    @classmethod
    def of(cls, run: Run) -> "RunView":
        robots, pool, ev, unf, traj = (run.table(t) for t in ("robots", "pool", "evaluations", "unfinished", "trajectories"))
        robots = metrics.with_morph_value(robots, run.config.evolution)
        stats = metrics.pool_stats(pool, robots)
        unit = time_unit(max(metrics.makespan(ev), float(stats["time"].max() or 0.0) if stats.height else 0.0))
        return cls(run, robots, pool, ev, unf, traj, stats, unit)


Part = Callable[[RunView], ReportFigure | Html]

# The run report's parts, section by section: each section a registry of named functions of a RunView
# giving a figure (or HTML), or of "module:function" strings naming one (imported when the report is
# built). A part's name is its figure's key: the page's div id and the figure's file names
# (``asyncevo figures``: figures/NAME.pdf). A new figure is one module with such a function plus one
# line: ``RUN_PARTS["SECTION"].add("name", function)`` (a name taken already, in any section, is an
# error at import: two figures of one name would write one file).
_PART_NAMES: dict[str, Registry] = {}  # every section's part names, one namespace
RUN_PARTS: dict[str, Registry] = {
    "evolution": Registry("run report part (section 'evolution')", namespace=_PART_NAMES, entries={
        "pool-fitness": lambda v: pool_fitness_figure(v.stats, v.run.n_sync, v.run.config.evolution.pool_size),
        "pool-fitness-time": lambda v: pool_fitness_time_figure(v.stats, v.unit),
        "morph-variance": lambda v: morph_variance_figure(v.stats),
    }),
    "cluster": Registry("run report part (section 'cluster')", namespace=_PART_NAMES, entries={
        "gantt": lambda v: gantt_figure(v.evaluations, v.unfinished, v.run.cores, v.unit),
        "learner-growth": lambda v: learner_growth_figure(v.evaluations, v.unfinished, v.robots, v.run.cores, v.unit),
        "waiting": lambda v: waiting_figure(v.evaluations, v.unit),
    }),
    "robots": Registry("run report part (section 'robots')", namespace=_PART_NAMES, entries={
        "top-robots": lambda v: Html(top_table(v.robots)),
        "trajectories": lambda v: trajectories_figure(v.robots, v.trajectories, run_arena(v.run)),
        "gallery": lambda v: gallery_figure(v.robots, cppn_sums=v.run.config.evolution.cppn_sums),
    }),
    "bias": Registry("run report part (section 'bias')", namespace=_PART_NAMES, entries={
        "bias": lambda v: bias_figure(v.robots, v.stats, v.pool),
    }),
    "records": Registry("run report part (section 'records')", namespace=_PART_NAMES, entries={
        "summary": lambda v: Html(table_html(["what", "value"], run_summary_rows(v.run), text_columns=2)),
        "config": lambda v: Html(pre_block("config.toml (resolved)", v.run.config_text, open_=False)),
        "manifest": lambda v: Html(pre_block("manifest.json", json.dumps(v.run.manifest, indent=2, sort_keys=True), open_=False)),
    }),
}
SECTION_TITLES = {
    "evolution": ("Evolution", "How the parents' pool improves and diversifies as robots finish learning and the pool is updated."),
    "cluster": ("Virtual cluster", "Where the virtual cores spent their time: each evaluation's place on the cluster, the demand the learners created and how long it waited."),
    "robots": (f"Top {metrics.TOP_K} robots", f"The {metrics.TOP_K} fittest robots that entered the parents' pool during the run."),
    "bias": ("Evaluation-time bias", "In an asynchronous EA, individuals that are evaluated faster can reproduce more often; here the question is asked of learning time."),
    "records": ("Run records", ""),
}


def run_part(parts: Registry, name: str, view: RunView) -> ReportFigure | Html:
    """The part registered as ``name`` in ``parts``, made for ``view``; a figure is keyed by ``name``."""
    made = parts.load(name)(view)
    if isinstance(made, ReportFigure) and made.key != name:
        made = dataclasses.replace(made, key=name)
    return made


def run_sections(run: Run) -> list[Section]:
    """Every section of a one-run report, in :data:`RUN_PARTS` order."""
    view = RunView.of(run)
    sections = []
    for key, parts in RUN_PARTS.items():
        title, intro = SECTION_TITLES[key]
        sections.append(Section(key, title, [run_part(parts, name, view) for name in parts], intro=intro))
    return sections


def run_tables(run: Run) -> dict[str, pl.DataFrame]:
    """The run report's tables as data: headline numbers, the top robots, the pool after each update."""
    view = RunView.of(run)
    rows = run_summary_rows(run)
    summary = pl.DataFrame({"what": [str(r[0]) for r in rows], "value": [_cell_text(r[1]) for r in rows]})
    top = metrics.top_robots(view.robots).with_columns(metrics.LEARN_TIME, metrics.morph_value(view.robots)).drop("genome", "voxels", "best_params", strict=False)
    return {"summary": summary, "top_robots": top, "pool": view.stats}


def run_title(run: Run) -> tuple[str, list[str]]:
    cfg = run.config
    title = f"asyncevo run report: {cfg.name or run.name} (seed {cfg.seed})"
    if run.in_progress_at is not None:
        title += f", in progress at robot {run.in_progress_at}"
    lines = [f"{Path(run.path).resolve()}",
             f"P = {cfg.evolution.pool_size}, N = {run.n_sync}, removal {cfg.evolution.removal}, objective {cfg.evolution.objective}; "
             f"M = {run.cores} virtual cores; evaluator {cfg.task.evaluator}"]
    return title, lines
