"""The report's answer to the study's question: the answer table, time to target against N, the
ECDFs and the speed-up heatmaps, the tests of N against N = P; and the design warnings of the runs read."""

from __future__ import annotations

import math
from dataclasses import dataclass
from html import escape

import polars as pl

from asyncevo import design
from asyncevo.report import study
from asyncevo.report.collect import Collected, factors_of
from asyncevo.report.html import Html, Section, table_html
from asyncevo.report.inputs import Run
from asyncevo.report.statistics import MIN_N_TEST
from asyncevo.report.study_figures import ecdf_figure, speedup_heatmap, ttt_vs_n_figure


@dataclass
class Answer:
    """The answer's data: the targets used per signal (``{"mean": [...], "best": [...]}``; and whether
    they are the default rule's), one row per (run, signal, target) (``ttt``), the per-N groups of the
    pool mean and the answer table (both signals)."""

    targets: dict[str, list[float]]
    derived: bool
    ttt: pl.DataFrame
    groups: pl.DataFrame
    table: pl.DataFrame


def answer_of(data: Collected, targets: list[float] | None = None) -> Answer:
    """The answer for ``targets`` (both signals; None: each signal's
    :func:`~asyncevo.report.study.default_targets`)."""
    derived = targets is None
    chosen = study.targets_by_signal(targets) if targets is not None else study.default_targets(data.per_run, data.progress)
    ttt = study.ttt_frame(data.progress, data.per_run, chosen)
    tables = [study.answer_table(ttt, signal) for signal in study.SIGNAL_TITLES if chosen.get(signal)]
    table = pl.concat([t for t in tables if t.height], how="diagonal_relaxed") if any(t.height for t in tables) else pl.DataFrame()
    return Answer(chosen, derived, ttt, study.group_costs(ttt, "mean", "time_s"), table)


def _fmt(value: float | None) -> str:
    if value is None or value != value:
        return "&ndash;"
    return "not reached" if math.isinf(value) else f"{value:.4g}"


def answer_table_html(table: pl.DataFrame) -> str:
    """The answer table as HTML (one row per design, M, signal and target)."""
    heads = ["design", "M (cores)", "pool", "target", "best N", "median time to target (virtual s) [IQR]", "runs (censored) at best N", "reference N",
             "median at reference", "runs (censored) at reference", "speed-up over reference [95% CI]"]
    rows = []
    for r in table.iter_rows(named=True):
        best = "none reached" if r["best_n"] is None else str(r["best_n"])
        spread = f"{_fmt(r['best_median'])} [{_fmt(r['best_q25'])}, {_fmt(r['best_q75'])}]"
        ci = "" if r["speedup_lo"] != r["speedup_lo"] else f" [{_fmt(r['speedup_lo'])}, {_fmt(r['speedup_hi'])}]"
        rows.append([r["design"] or "all", str(r["cores"]), study.SIGNAL_TITLES[r["signal"]], f"{r['target']:g}", best, spread,
                     f"{r['n_best']} ({r['censored_best']})", str(r["reference_n"]), _fmt(r["reference_median"]),
                     f"{r['n_reference']} ({r['censored_reference']})", f"{_fmt(r['speedup'])}{ci}"])
    body = "".join("<tr>" + "".join(f'<td class="{"text" if i < 3 else ""}">{c}</td>' for i, c in enumerate(row)) + "</tr>" for row in rows)
    head = "".join(f'<th class="{"text" if i < 3 else ""}">{escape(h)}</th>' for i, h in enumerate(heads))
    return f'<div class="scroll"><table class="data" id="answer-table"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'


def time_tests_html(tests: pl.DataFrame) -> str:
    cols = ["family", "M (cores)", "N", "reference N", "runs", "median N", "median reference", "p", "p (Holm)", "A12", "A12 95% CI", "effect"]
    rows = []
    for r in tests.iter_rows(named=True):
        untested = bool(r["note"])
        rows.append([r["family"], r["cores"], r["a"], r["b"], f"{r['n_a']} / {r['n_b']}", r["median_a"], r["median_b"], r["note"] if untested else r["p"],
                     "" if untested else r["p_holm"], r["a12"], f"[{r['a12_lo']:.2f}, {r['a12_hi']:.2f}]" if r["a12_lo"] == r["a12_lo"] else "", r["magnitude"]])
    return table_html(cols, rows, text_columns=1)


def answer_sections(data: Collected, targets: list[float] | None) -> list[Section]:
    """The answer section (where N varies), with the targets' rule said."""
    if data.per_run["n_sync"].n_unique() < 2:
        return []
    answer = answer_of(data, targets)
    mean_targets, best_targets = answer.targets.get("mean", []), answer.targets.get("best", [])
    if not mean_targets and not best_targets:
        return [Section("answer", "Time to target", [Html('<p class="note">No target: no run&#39;s pool fitness rose above what the start-up pools '
                                                          'already reached (or no run updated its pool); choose targets with --targets.</p>')])]
    rule = ("derived from the data for each signal: halfway from S to L, and L, where S is the highest signal of any run at its first pool update and "
            "L the lowest group median of the signal at the runs' last update (so every group's median run reached both, and no run reached either "
            "at its first update); choose your own with --targets" if answer.derived else "as given")
    said = ", ".join(f"{t:g}" for t in mean_targets) if mean_targets == best_targets else "; ".join(f"{study.SIGNAL_TITLES[s]}: {', '.join(f'{t:g}' for t in ts) if ts else 'none (the start-up already reaches what the runs end with)'}"
                     for s, ts in answer.targets.items())
    intro = (f"Which synchrony N reaches a fitness target soonest on each core count M. Targets {said} ({rule}). "
             "Time to target: the virtual time until the parents' pool mean (or its best member) first reached the target; a run that never did is censored: "
             "it counts as not reached, never as missing. The speed-up is the median at N = P (synchronous) over the median at N, in the same M, with a "
             "95% bootstrap interval.")
    items: list = [Html(answer_table_html(answer.table))]
    items.append(ttt_vs_n_figure(answer.groups, "mean", "time_s"))
    items.append(ttt_vs_n_figure(study.group_costs(answer.ttt, "best", "time_s"), "best", "time_s"))
    if mean_targets:
        for cost in ("time_s", "cpu_s", "evaluations"):
            items.append(ecdf_figure(answer.ttt, "mean", cost, max(mean_targets)))
        items += [speedup_heatmap(answer.groups, t) for t in mean_targets]
    tests = study.time_tests(answer.ttt, "mean", "time_s")
    if tests.height:
        items.append(Html(f'<p class="note">Tests of each N against N = P within its M, on the time to target (a censored run ranks after every run that '
                          f'reached it); no test with fewer than {MIN_N_TEST} runs in a group.</p>' + time_tests_html(tests)))
    return [Section("answer", "The answer: time to target per N and M", items, intro=intro)]


def study_warnings(runs: list[Run]) -> list[str]:
    """The design warnings of the runs read (:mod:`asyncevo.design`), grouped into their variants
    (one run: its config's warnings)."""
    if len(runs) == 1:
        return design.config_warnings(runs[0].config)
    groups: dict[str, list] = {}
    for run in runs:
        groups.setdefault(run.label, []).append(run.config)
    factors, _ = factors_of(runs)
    return design.design_warnings(groups, sorted({k for f in factors.values() for k in f}))
