"""``asyncevo sweep --dry-run``: a sweep's grid, its number of runs and what they will cost."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from asyncevo.estimate import COSTS, SweepEstimate, duration_text, estimate_sweep, estimate_virtuals, evaluations_per_robot
from asyncevo.record.rundir import RunDir
from asyncevo.errors import UserError


def _values(values: list[Any]) -> str:
    return ", ".join(str(v) for v in values)


def _seeds(seeds: list[int]) -> str:
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]} ({len(seeds)} seeds)"
    return _values(seeds)


def _done(out: Path | None, name: str) -> bool:
    if out is None:
        return False
    try:
        return RunDir(out / name).complete
    except UserError:
        return False


def plan(sweep: Any, jobs: int, out: Path | None = None) -> tuple[list[Any], list[Any], SweepEstimate]:
    """(every point, the points still to run, their estimate on ``jobs`` slots)."""
    points = sweep.points()
    todo = [p for p in points if not _done(out, p.name)]
    return points, todo, estimate_sweep([p.config for p in todo], jobs)


def dry_run_text(path: Path, sweep: Any, jobs: int, out: Path | None = None) -> str:
    """What ``--dry-run`` prints: the sweep's parts, its runs, and the estimate for ``jobs``."""
    points, todo, est = plan(sweep, jobs, out)
    lines = [f"sweep {path}: {len(points)} runs = {len(sweep.variants) or 1} variant(s) x "
             f"{len(points) // max(1, (len(sweep.variants) or 1) * len(sweep.seeds))} grid point(s) x {len(sweep.seeds)} seed(s)"]
    if sweep.variants:
        lines.append(f"  variants: {', '.join(sweep.variants)}")
    for key, values in sweep.grid.items():
        lines.append(f"  grid {key} = {_values(values)}")
    for key, value in sweep.sets.items():
        lines.append(f"  set  {key} = {value}")
    lines.append(f"  seeds {_seeds(list(sweep.seeds))}")
    if out is not None:
        lines.append(f"  {len(points) - len(todo)} already complete in {out}, {len(todo)} to run")
    evaluators = sorted({p.config.task.evaluator for p in todo})
    if est.evaluations is None:
        lines.append("estimate: not possible (a run stops only at stop.virtual_time; set stop.robots or stop.evaluations)")
        return "\n".join(lines)
    per_robot = sorted({round(evaluations_per_robot(p.config)) for p in todo})
    lines.append(f"estimate ({', '.join(evaluators) or 'nothing to run'}; {'/'.join(map(str, per_robot))} evaluations per robot, asyncevo.estimate):")
    lines.append(f"  evaluations  {est.evaluations:,.0f}" + (f" ({est.evaluations / max(1, est.runs):,.0f} per run)" if est.runs else ""))
    lines.append(f"  CPU time     {duration_text(est.cpu_s or 0.0)} ({(est.cpu_s or 0.0) / 3600:.3g} CPU-hours)")
    lines.append(f"  real time    {duration_text(est.real_s or 0.0)} with --jobs {jobs} (on {jobs} free core(s); a loaded machine is slower)")
    lines += _virtual_lines(todo)
    for name in evaluators:
        lines.append(f"  cost of one {name} evaluation: {COSTS.get(name, COSTS['kinematic'])['source']}")
    return "\n".join(lines)


def _virtual_lines(todo: list[Any]) -> list[str]:
    """The runs' virtual time (:func:`asyncevo.estimate.estimate_virtual`: the range over the runs), and the
    master's part when ``cluster.update_s`` is set."""
    known = [e for e in estimate_virtuals([p.config for p in todo]) if e is not None]
    if not known:
        return []
    spans = sorted(e.virtual_s for e in known)
    lines = [f"  virtual time about {spans[0]:.4g} - {spans[-1]:.4g} virtual s per run (the evaluations on the cores they can use"
             + (", and the master's updates; cluster.update_s is virtual time: it changes no real time)" if any(e.master_s for e in known) else ")")]
    master = sorted(e.master_s for e in known if e.master_s > 0)
    if master:
        bottleneck = sum(e.master_bound for e in known)
        lines.append(f"  master       {master[0]:.4g} - {master[-1]:.4g} virtual s per run (pool updates x cluster.update_s, one at a time); "
                     f"the bottleneck in {bottleneck} of {len(known)} runs")
    return lines
