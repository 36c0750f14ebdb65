"""Design warnings: one line each, for a study set up so that it cannot answer its own question.

They are warnings, never errors (a pilot run may be meant to be short). ``asyncevo run`` prints
:func:`config_warnings` of its config beside its closing summary (a bad input stays a one-line error),
``asyncevo sweep`` (and :meth:`asyncevo.sweep.Sweep.run`) :func:`points_warnings` of its points, both
through :func:`print_warnings`, and the reports the same of the runs they read; ``asyncevo.run`` and
``asyncevo.sweep`` (without its progress lines) issue them as :class:`DesignWarning` (:func:`warn_design`). The rules:

- *stop too early for N to matter*: under ``warmup = "fill"`` no robot is removed and none mates until
  all P initial robots entered the pool, so ``stop.robots <= P`` ends every run in the start-up, where N
  plays no part; and a synchronous run (N = P) that would update its pool fewer than
  :data:`MIN_SYNC_UPDATES` times before ``stop.robots`` cannot differ much from an asynchronous one.
- *too few replicates for the planned tests*: fewer than :data:`MIN_REPLICATES`
  runs in a group that is compared with another (a two-sided Mann-Whitney test cannot reach p < 0.05).
- *N compared across different M only*: N varies, but never between two groups that agree on every
  other setting (M in particular), so N's effect cannot be told from the other settings'.
- *the master is the bottleneck*: with ``cluster.update_s > 0``, a group whose master needs at least
  as long for its pool updates (updates x update_s) as its evaluations need on the cores they can use
  (:func:`asyncevo.estimate.estimate_virtual`): its virtual time is then mostly the master's, whatever
  the learning does -- what a study of the master's cost wants, a surprise otherwise.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Mapping, Sequence
from typing import Any, TextIO

from asyncevo.config import RunConfig
from asyncevo.estimate import estimate_virtuals, pool_updates

MIN_SYNC_UPDATES = 3  # pool updates of a synchronous run below which N cannot matter
MIN_REPLICATES = 4  # runs per group below which a two-sided Mann-Whitney test cannot reach p < 0.05 (3 vs 3: p >= 0.1)
N_KEY, M_KEY = "evolution.n_sync", "cluster.cores"


def config_warnings(config: RunConfig) -> list[str]:
    """Warnings about one run's stop (the same for every N: they concern the synchronous variant)."""
    p, robots, warmup = config.evolution.pool_size, config.stop.robots, config.evolution.warmup
    if robots <= 0:
        return []  # stopped by evaluations or time: the number of updates is not known in advance
    if warmup == "fill" and robots <= p:
        return [f"stop.robots = {robots} <= P = {p} under warmup = \"fill\": every run ends in the start-up, where N plays no part; "
                f"raise stop.robots to at least {MIN_SYNC_UPDATES * p}"]
    updates = pool_updates(robots, p, p, warmup)
    if p > 1 and updates < MIN_SYNC_UPDATES:
        need = MIN_SYNC_UPDATES * p
        return [f"stop.robots = {robots} with P = {p}: a synchronous run (N = P) would update its pool only {updates} time(s), "
                f"too few for N to matter; raise stop.robots to at least {need}"]
    return []


def master_warnings(configs: Sequence[RunConfig]) -> list[str]:
    """One warning naming every config (a group's) with ``cluster.update_s > 0`` whose master is the
    bottleneck (:attr:`asyncevo.estimate.VirtualEstimate.master_bound`)."""
    timed = [c for c in configs if c.cluster.update_s > 0.0]
    bound = [(c, e) for c, e in zip(timed, estimate_virtuals(timed)) if e is not None and e.master_bound]
    if not bound:
        return []
    config, est = max(bound, key=lambda ce: ce[1].master_s / max(ce[1].cores_s, 1e-12))
    cases = sorted({(c.evolution.n_sync, c.cluster.cores, c.cluster.update_s) for c, _ in bound})
    named = "; ".join(f"N = {n}, M = {m}, update_s = {u:g}" for n, m, u in cases[:6]) + (" ..." if len(cases) > 6 else "")
    where = f"in {len(bound)} of {len(configs)} group(s) ({named}): e.g. at" if len(configs) > 1 else "at"
    return [f"the master is the bottleneck {where} N = {config.evolution.n_sync}, "
            f"M = {config.cluster.cores}: its {est.updates} pool updates x cluster.update_s = {config.cluster.update_s:g} s take "
            f"{est.master_s:.4g} virtual s, the evaluations at least {est.cores_s:.4g} virtual s on {est.cores} usable cores, so virtual time "
            "measures the master more than learning; if that is not the question, lower cluster.update_s or raise N"]


def replicate_warnings(counts: Mapping[str, int]) -> list[str]:
    """``counts``: runs per compared group (label -> runs). Warns when a compared group is small."""
    if len(counts) < 2:
        return []
    small = {g: n for g, n in counts.items() if n < MIN_REPLICATES}
    if not small:
        return []
    fewest = min(small.values())
    return [f"{len(small)} of {len(counts)} groups have fewer than {MIN_REPLICATES} runs (fewest: {fewest}): a two-sided Mann-Whitney test "
            f"cannot reach p < 0.05 with so few, so no test is shown; use at least {MIN_REPLICATES} replicates (10 or more to see moderate effects)"]


def confound_warnings(factors: Sequence[Mapping[str, Any]]) -> list[str]:
    """``factors``: one mapping of setting -> value per group. Warns when N varies but no two groups
    differ in N alone."""
    ns = {f.get(N_KEY) for f in factors}
    if len(ns) < 2:
        return []
    for i, a in enumerate(factors):
        for b in factors[i + 1:]:
            keys = set(a) | set(b)
            if a.get(N_KEY) != b.get(N_KEY) and all(a.get(k) == b.get(k) for k in keys if k != N_KEY):
                return []
    ms = sorted({f.get(M_KEY) for f in factors}, key=lambda v: (0, v, "") if isinstance(v, (int, float)) else (1, 0, str(v)))
    return [f"N takes {len(ns)} values but no two groups differ in N alone (M takes {', '.join(map(str, ms))}): the effect of N cannot be told "
            "from that of M or the other settings; run every N at each M (a grid)"]


def group_factors(configs: Sequence[RunConfig], keys: Sequence[str]) -> list[dict[str, Any]]:
    """The values of ``keys`` (dotted config keys) in each config, for :func:`confound_warnings`."""
    out = []
    for config in configs:
        flat = _flatten(config.to_dict())
        out.append({k: flat.get(k) for k in keys})
    return out


def design_warnings(groups: Mapping[str, Sequence[RunConfig]], keys: Sequence[str]) -> list[str]:
    """Every warning about a study: ``groups`` maps a group label to its runs' configs (the
    replicates), ``keys`` the settings in which the groups differ."""
    seen: list[str] = []
    for configs in groups.values():
        for config in configs[:1]:
            for w in config_warnings(config):
                if w not in seen:
                    seen.append(w)
    seen += master_warnings([c[0] for c in groups.values() if c])
    seen += replicate_warnings({g: len(c) for g, c in groups.items()})
    seen += confound_warnings(group_factors([c[0] for c in groups.values() if c], keys))
    return seen


def points_warnings(points: Sequence[Any]) -> list[str]:
    """:func:`design_warnings` of a sweep's points (each with ``variant``, ``values`` and ``config``):
    a group is a variant x grid cell, its replicates the seeds."""
    groups: dict[str, list[RunConfig]] = {}
    keys: list[str] = []
    for point in points:
        label = repr((point.variant, sorted(point.values.items(), key=lambda kv: kv[0])))
        groups.setdefault(label, []).append(point.config)
        keys += [k for k in point.values if k not in keys]
    flats = [_flatten(c[0].to_dict()) for c in groups.values()]
    keys += [k for k in (flats[0] if flats else {}) if k not in keys and k not in ("name", "seed") and len({repr(f.get(k)) for f in flats}) > 1]
    return design_warnings(groups, keys)


def print_warnings(points: Sequence[Any] | RunConfig, command: str, stream: TextIO | None = None) -> list[str]:
    """Print the design warnings of a sweep's ``points`` (:func:`points_warnings`), of one run's
    config (:func:`config_warnings`), or already made (a list of lines, as the reports' are), one
    line each as ``asyncevo COMMAND: warning: ...`` on stderr (or ``stream``); returns them. The one
    place ``run``, ``sweep``, ``report`` and ``figures`` print warnings from."""
    lines = warning_lines(points)
    out = stream if stream is not None else sys.stderr
    for line in lines:
        print(f"asyncevo {command}: warning: {line}", file=out, flush=True)
    return lines


class DesignWarning(UserWarning):
    """A study set up so that it cannot answer its own question: the Python API's form of the command
    line's warning lines (a notebook shows it under the cell; ``warnings`` filters it by this class)."""


def warn_design(points: Sequence[Any] | RunConfig) -> list[str]:
    """:func:`print_warnings`'s lines as :class:`DesignWarning` warnings, attributed to the caller's
    caller (the line of a notebook that called ``asyncevo.run`` or ``asyncevo.sweep``); returns them."""
    lines = warning_lines(points)
    for line in lines:
        warnings.warn(line, DesignWarning, stacklevel=3)
    return lines


def warning_lines(points: Sequence[Any] | RunConfig) -> list[str]:
    """The design warnings of a run's config, of a sweep's points, or the lines themselves if given."""
    if isinstance(points, RunConfig):
        return config_warnings(points) + master_warnings([points])
    if all(isinstance(p, str) for p in points):
        return list(points)
    return points_warnings(points)


def _flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, Mapping):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out
