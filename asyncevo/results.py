"""Results as Python objects: a :class:`Run` (one run directory) and a :class:`Study` (a sweep directory).

Both read through :class:`~asyncevo.record.rundir.RunDir`, the one reader of a run directory, so a
damaged directory gives the same one-line error as on the command line. Every table is a polars
frame; times are virtual seconds, fitness is the fraction of the arena's tiles visited (0..1).

A run still being written is read as a consistent snapshot of the segments recorded so far
(:mod:`asyncevo.record.snapshot`), never taking the writer's lock; :attr:`Run.in_progress_at` then
says how many robots had entered the parents' pool.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import polars as pl

from asyncevo.arguments import path_arg
from asyncevo.errors import UserError
from asyncevo.record.lock import writer_of
from asyncevo.record.rundir import is_run_dir
from asyncevo.report.inputs import SUMMARY, Run as ReportRun, check_roster, unfinished_sweep

if TYPE_CHECKING:
    from asyncevo.sweep import Sweep


class Run(ReportRun):
    """One run directory: ``config`` (a :class:`~asyncevo.config.RunConfig`), ``manifest`` (a dict),
    and its tables as polars frames (``evaluations``, ``robots``, ``pool``, ``trajectories``,
    ``unfinished``), read when first asked for. Times are virtual seconds.

    A run that is not complete but being written is read from a snapshot of its segments
    (:attr:`in_progress_at` is then the number of robots in the snapshot's parents' pool); an
    interrupted run that no one writes is refused with the ``asyncevo resume`` command that finishes it.
    """

    def __init__(self, path: str | Path, label: str = "") -> None:
        super().__init__(path_arg(path, "path"), label)
        if not self.complete:
            if writer_of(self.path) is None:
                self.require_complete()  # the UserError naming `asyncevo resume`
            self.in_progress_at = self.load_snapshot()

    def __repr__(self) -> str:
        state = "complete" if self.in_progress_at is None else f"in progress at robot {self.in_progress_at}"
        return f"asyncevo.Run({str(self.path)!r}, {state})"

    @property
    def evaluations(self) -> pl.DataFrame:
        """One row per evaluation: ids, the virtual core, ``t_ready``/``t_start``/``t_end`` (virtual s),
        ``sim_time`` (simulated s), ``fitness``, the learner's ``novelty``/``objective``."""
        return self.table("evaluations")

    @property
    def robots(self) -> pl.DataFrame:
        """One row per robot born: parents, ``born_at``/``learn_start``/``learn_end``/``removed_at``
        (virtual s), ``pool_index`` (-1: never entered), ``fitness``, body counts, genome, best weights."""
        return self.table("robots")

    @property
    def pool(self) -> pl.DataFrame:
        """The parents' pool after each update: ``update``, ``time`` (virtual s), ``entered``, ``robot_id``, ``position``."""
        return self.table("pool")

    @property
    def trajectories(self) -> pl.DataFrame:
        """The best evaluation's path of each robot: ``robot_id``, ``point``, ``x``, ``y`` (metres)."""
        return self.table("trajectories")

    @property
    def unfinished(self) -> pl.DataFrame:
        """Evaluations still on a virtual core when the run stopped: the columns of ``evaluations`` but the
        learner's scores (``novelty``, ``objective``), which an unfinished evaluation never got."""
        return self.table("unfinished")

    def body_figure(self, robot_id: int) -> Any:
        """An interactive 3D picture (a plotly Figure) of robot ``robot_id``'s body, what ``asyncevo show
        body`` draws, to look at in a notebook cell (``Run.body(robot_id)``: its body-plan)."""
        from asyncevo.body.figure import body_figure

        fitness = self.robot(robot_id)["fitness"]
        title = f"{self.name}: robot {robot_id}" + ("" if fitness is None else f", fitness {fitness:.3f}")
        return body_figure(self.body(robot_id), title=title)

    def pool_stats(self) -> pl.DataFrame:
        """The curves: one row per pool update with ``time`` (virtual s), ``robots_entered``,
        ``mean_fitness``, ``min_fitness``, ``max_fitness``, ``morph_variance``, learning times (virtual s)."""
        from asyncevo.report.metrics import pool_stats

        return pool_stats(self.pool, self.robots)

    def summary(self) -> dict[str, Any]:
        """The run's headline numbers as a dict (final and best fitness, robots, evaluations, virtual makespan (s), ...)."""
        from asyncevo.report.metrics import entered, makespan

        stats = self.pool_stats()
        robots = entered(self.robots)
        return {
            "final_fitness": float(stats["mean_fitness"][-1]) if stats.height else None,
            "best_fitness": float(robots["fitness"].max()) if robots.height else None,
            "robots": robots.height,
            "evaluations": self.evaluations.height,
            "virtual_makespan_s": makespan(self.evaluations),
            "real_time_s": self.real_time_s,  # None: not recorded (yet)
        }

    def report(self, path: str | Path | None = None) -> Path:
        """Write the interactive HTML report (default ``RUN/report.html``; of a run in progress,
        ``RUN-report-in-progress.html`` next to it, so the run directory stays the writer's); returns its path."""
        from asyncevo.report.build import write_run_report

        return write_run_report(self.path, None if path is None else path_arg(path, "path"))

    def figures(self, out_dir: str | Path, formats: Sequence[str] = ()) -> list[Path]:
        """Write each figure of the run report into ``out_dir``: one interactive HTML file per figure
        (no ``formats``, sharing one plotly.js), or paper-ready files as ``asyncevo figures`` writes
        them (``formats`` from pdf, svg, png; needs Chromium). Returns the figure files."""
        if formats:
            from asyncevo.report.export import write_figures

            return list(write_figures(self.path, path_arg(out_dir, "out_dir"), formats)["figures"])
        from asyncevo.report.figure_files import run_figure_files

        return run_figure_files(self, path_arg(out_dir, "out_dir"))


class Study:
    """A sweep directory: ``summary`` (one row per run, from ``summary.parquet``), :meth:`runs`,
    :meth:`answer_table`, :meth:`report`, :meth:`figures` and the :meth:`sweep` it was run with."""

    def __init__(self, path: str | Path) -> None:
        self.path = path_arg(path, "path")
        if (why := unfinished_sweep(self.path)) is not None:
            raise UserError(why)
        if not (self.path / SUMMARY).is_file():
            raise UserError(f"{self.path} is not a sweep directory (no {SUMMARY}); run the sweep first")
        self.summary  # noqa: B018  (read now: a damaged summary, or one that does not match the directory's runs, is refused by load())

    def __repr__(self) -> str:
        return f"asyncevo.Study({str(self.path)!r}, {self.summary.height} runs)"

    @cached_property
    def summary(self) -> pl.DataFrame:
        """One row per run: ``run``, ``variant``, ``seed``, the grid's keys, final/best fitness,
        robots, evaluations, ``virtual_makespan_s``, ``mean_core_utilisation``, ``t_to_<level>`` (virtual s)."""
        from asyncevo.report.inputs import read_parquet

        summary = read_parquet(self.path / SUMMARY, f"{self.path} has no {SUMMARY}")
        if "run" not in summary.columns:
            raise UserError(f"{self.path / SUMMARY} has no 'run' column; is it a sweep summary?")
        check_roster(self.path, summary)
        return summary

    def sweep(self) -> "Sweep | None":
        """The :class:`~asyncevo.sweep.Sweep` this directory was last run with, read from its ``sweep.toml``
        (:mod:`asyncevo.sweep_record`; ``study.sweep().run(study.path)`` runs it again; a UserError if a run
        of the directory is no point of it or has another config), or None for a directory written before
        asyncevo recorded it."""
        from asyncevo.sweep import Sweep
        from asyncevo.sweep_checks import check_out_holds
        from asyncevo.sweep_record import SWEEP_RECORD, is_record

        record = self.path / SWEEP_RECORD
        if not is_record(record):  # none, or someone's own file of that name
            return None
        sweep = Sweep.from_toml(record)
        points = {p.name: p for p in sweep.points()}
        stray = [name for name in self.summary["run"].to_list() if name not in points]
        try:  # the record is of the sweep last started here: every run of the summary a point of it, with its config
            if stray:
                raise UserError(f"its summary's run {stray[0]} is no point of it")
            check_out_holds(self.path, list(points.values()))
        except UserError as exc:
            raise UserError(f"{record} is not the sweep of {self.path} ({exc}; the record edited?); run the sweep's own "
                            f"file into {self.path} again to rewrite it") from None
        return sweep

    def runs(self) -> dict[str, Run]:
        """Every run of the sweep by its directory name, in the summary's order."""
        return {name: Run(self.path / name) for name in self.summary["run"].to_list()}

    def run(self, name: str) -> Run:
        """The run called ``name`` (a value of the summary's ``run`` column)."""
        if name not in self.summary["run"].to_list():
            raise UserError(f"sweep {self.path} has no run {name!r}; its runs are listed in study.summary['run']")
        return Run(self.path / name)

    def answer_table(self, targets: Sequence[float] | None = None) -> pl.DataFrame:
        """The study's answer (:func:`asyncevo.report.answer`): per M and fitness target, the N that
        reaches the target soonest in virtual time (median over replicates), its speed-up over N = P
        with a bootstrap interval, runs per group and how many never reached it. ``targets`` None: the
        sweep's ``targets``, else the default rule (``docs/reading-a-study.md``)."""
        from asyncevo.report import answer

        return answer(self.path, targets)

    def variant_table(self) -> pl.DataFrame:
        """Per variant: runs, median and quartiles of each end-point metric, median virtual time to
        each fitness level (inf: half the runs or more never reached it)."""
        from asyncevo.report.collect import collect
        from asyncevo.report.compare_report import variant_table
        from asyncevo.report.inputs import load_sweep, variant_order

        sweep = load_sweep(self.path)
        data = collect(sweep.runs, sweep)
        return variant_table(data.per_run, variant_order(sweep.runs, sweep), data.levels)

    def report(self, path: str | Path | None = None) -> Path:
        """Write the sweep's interactive HTML report (default ``SWEEP/report.html``); returns its path."""
        from asyncevo.report.build import write_report

        return write_report([self.path], None if path is None else path_arg(path, "path"))[0]

    def figures(self, out_dir: str | Path, formats: Sequence[str] = ()) -> list[Path]:
        """Write each figure of the sweep report into ``out_dir``: one interactive HTML file per figure
        (no ``formats``), or paper-ready files as ``asyncevo figures`` writes them (``formats`` from
        pdf, svg, png: :func:`asyncevo.report.export.write_figures`, which needs Chromium). Returns
        the figure files."""
        if formats:
            from asyncevo.report.export import write_figures

            return list(write_figures(self.path, path_arg(out_dir, "out_dir"), formats)["figures"])
        from asyncevo.report.figure_files import study_figure_files

        return study_figure_files(self.path, path_arg(out_dir, "out_dir"))


def open_results(path: str | Path) -> "Run | Study":
    """A :class:`Study` for a sweep directory, else a :class:`Run`."""
    path = path_arg(path, "path")
    if unfinished_sweep(path) is not None or ((path / SUMMARY).is_file() and not is_run_dir(path)):
        return Study(path)
    return Run(path)
