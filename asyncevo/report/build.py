"""Choosing and writing a report from what ``asyncevo report`` is given."""

from __future__ import annotations

from pathlib import Path

from asyncevo.errors import UserError
from asyncevo.record.disk import check_planned_files
from asyncevo.record.rundir import check_file_beside_records, is_run_dir
from asyncevo.report.answer_section import Answer, answer_of
from asyncevo.report.collect import Collected, collect
from asyncevo.report.compare_report import compare_sections
from asyncevo.report.html import Section, write_page
from asyncevo.report.inputs import SUMMARY, Run, classify, is_sweep_dir, load_run, variant_order
from asyncevo.report.run_report import run_sections, run_title
from asyncevo.sweep_record import SWEEP_RECORD


def check_out(out: Path, of: Path | None = None) -> Path:
    """``out`` must name an ``.html`` file in an existing directory, not among a run's records or in a run
    another process is writing (:func:`~asyncevo.record.rundir.check_file_beside_records`), nor in another
    run's or sweep's place (:func:`check_not_anothers`; ``of``: the run or sweep directory it reports)."""
    out = Path(out)
    if out.suffix.lower() not in (".html", ".htm"):
        raise UserError(f"--out {out}: expected a file name ending in .html")
    if out.is_dir():
        raise UserError(f"--out {out} is a directory; give a file name ending in .html")
    if not out.parent.is_dir():  # missing, or a file: a path inside a file is no place to write
        raise UserError(f"--out {out}: " + (f"{out.parent} is a file, not a directory; give a path in a directory"
                                             if out.parent.exists() else f"directory {out.parent} does not exist"))
    check_file_beside_records(out)
    check_not_anothers(out, of)
    return out


def check_not_anothers(out: Path, of: Path | None = None) -> None:
    """A UserError if the file ``out`` would go into a run directory that ``of`` is not (a run's top level
    holds its records and its own report), or replace a sweep directory's own files (its report, summary,
    answer or record) when ``of`` is not that sweep: another picture or report would pass for theirs."""
    home = out.parent.resolve()
    if of is not None and Path(of).resolve() == home:
        return
    if is_run_dir(home):
        raise UserError(f"--out {out}: {home} is a run directory, and this file is not its report; write it next to "
                        f"the run, e.g. {home.parent / (home.name + '-' + out.name)}")
    if is_sweep_dir(home) and out.name in {"report.html", SUMMARY, SWEEP_RECORD, *(p.name for p in answer_files(home))}:
        raise UserError(f"--out {out} would replace the sweep {home}'s own {out.name}; choose another name or place")


def write_run_report(run_dir: Path, out: Path | None = None) -> Path:
    """Write the report of one complete run directory (default ``RUN/report.html``); returns its path."""
    run = load_run(run_dir, live=True)
    out = check_out(Path(out) if out is not None else default_out("run", [Path(run_dir)], run), of=Path(run_dir))
    title, lines = run_title(run)
    return write_page(out, title, lines, run_sections(run))


def default_out(kind: str, paths: list[Path], run: Run | None = None) -> Path:
    """RUN/report.html for a run, SWEEP/report.html for a sweep, ./report.html for several runs; a run
    still being written: RUN-report-in-progress.html next to it (its directory stays the writer's)."""
    if run is not None and run.in_progress_at is not None:
        return paths[0].parent / f"{paths[0].name}-report-in-progress.html"
    return paths[0] / "report.html" if kind in ("run", "sweep") else Path("report.html")


def write_report(paths: list[Path], out: Path | None = None, targets: list[float] | None = None) -> tuple[Path, str]:
    """Write the report fitting ``paths`` (one run, several runs, one sweep); returns (path, kind).
    ``targets``: fitness targets of the time-to-target answer (None: the sweep's, else derived). A
    sweep's answer table is also written into the sweep directory (:func:`write_answer`)."""
    paths = [Path(p) for p in paths]
    kind, runs, sweep = classify(paths)
    target = check_out(Path(out) if out is not None else default_out(kind, paths, runs[0] if kind == "run" else None),
                       of=paths[0] if kind in ("run", "sweep") else None)
    if kind == "run":
        title, lines = run_title(runs[0])
        return write_page(target, title, lines, run_sections(runs[0])), kind
    title, lines, sections = study_page(runs, sweep, paths, targets)
    return write_page(target, title, lines, sections), kind


def study_page(runs: list, sweep, paths: list[Path], targets: list[float] | None, data: Collected | None = None) -> tuple[str, list[str], list[Section]]:
    """Title, header lines and sections of the report on several runs or a sweep (the sweep's answer
    table written into it on the way)."""
    variants = variant_order(runs, sweep)
    data = data if data is not None else collect(runs, sweep)
    chosen = targets if targets is not None else (sweep.targets if sweep is not None else None)
    if sweep is not None:
        write_answer(answer_of(data, chosen), sweep.path)
    if sweep is not None:
        title = f"asyncevo sweep report: {sweep.path.resolve().name}"
        grid = ", ".join(sweep.grid_keys) if sweep.grid_keys else "no grid"
        lines = [str(sweep.path.resolve()), f"{len(runs)} runs, {len(variants)} variants; grid over {grid}"]
    else:
        title = f"asyncevo report: {len(runs)} runs, {len(variants)} variants"
        lines = [", ".join(str(p) for p in paths[:6]) + (" ..." if len(paths) > 6 else "")]
    return title, lines, compare_sections(runs, variants, sweep, data=data, targets=chosen)


def write_sweep_answer(folder: Path) -> list[Path]:
    """Read the sweep directory ``folder`` (its summary and runs) and write its answer table there
    (:func:`write_answer`, the sweep's targets or the default rule's); what ``Sweep.run`` ends with."""
    from asyncevo.report.inputs import load_sweep

    loaded = load_sweep(folder)
    return write_answer(answer_of(collect(loaded.runs, loaded), loaded.targets), Path(folder))


def write_answer(answer: Answer, folder: Path) -> list[Path]:
    """The answer table as ``answer.parquet`` and ``answer.csv`` and the per-run times to target as
    ``time_to_target.parquet`` in ``folder``; returns the paths (none when there is no answer: then
    an older answer there, of other runs or targets, is removed, never left to pass for this one)."""
    folder = Path(folder)
    out = answer_files(folder)
    check_planned_files(folder, out, f"sweep {folder}")  # a folder in the way: refused before any is written
    if answer.table.height == 0:
        _remove(out)
        return []
    try:
        answer.table.write_parquet(out[0])
        answer.table.write_csv(out[1])
        answer.ttt.write_parquet(out[2])
    except OSError:  # a sweep directory we may not write into (read-only copy): the report still has the table
        _remove(out)  # and never some new files beside old ones
        return []
    return out


def _remove(paths: list[Path]) -> None:
    """Remove each of ``paths`` that is there; one that cannot be (a read-only copy) is left as it is."""
    for path in paths:
        try:
            path.unlink(missing_ok=True)
        except OSError:
            pass


def answer_files(folder: Path) -> list[Path]:
    """The files of a sweep's answer in its directory ``folder`` (:func:`write_answer`'s)."""
    return [folder / "answer.parquet", folder / "answer.csv", folder / "time_to_target.parquet"]
