"""Per variant and profile: final pool fitness and mean pool morphological variance (mean ± sd over seeds).

    python analysis/profiles_summary.py SWEEP_DIR      # e.g. the output of scenarios/sweeps/profiles.toml

A run's *final pool fitness* is the mean fitness of the parents' pool after its last update; its *mean
pool morphological variance* is the mean over its pool updates of the pool's morphological variance
(``asyncevo.report.metrics.pool_stats``), measured both ways for every run, so the profiles are
compared on one measure: the dimensions as the chassis voxel extent / 11 (``voxels``) and as the
reference's organ-connector box / 0.55 m (``connectors``, the genomes re-decoded with the run's body
encoding). Runs are grouped by the variant (the name before ``__``) and
the profile recorded in their ``config.toml``; incomplete runs are skipped.
"""

from __future__ import annotations

import sys
import tomllib
from collections import defaultdict
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import polars as pl

from asyncevo.record.rundir import RunDir
from asyncevo.report.metrics import final_pool, pool_stats, with_morph_value


def run_figures(run: Path) -> tuple[float, float, float]:
    """(final pool fitness, mean pool morphological variance by voxels, by connectors) of one run."""
    rd = RunDir(run)
    pool, robots = rd.table("pool"), rd.table("robots")
    last = final_pool(pool).join(robots.select("robot_id", "fitness"), on="robot_id", how="left")
    variance = []
    for extent in ("voxels", "connectors"):
        how = SimpleNamespace(morph_extent=extent, body_encoding=rd.config.evolution.body_encoding)
        variance.append(float(pool_stats(pool, with_morph_value(robots, how))["morph_variance"].mean()))
    return float(last["fitness"].mean()), variance[0], variance[1]


def main(sweep: Path) -> None:
    groups: dict[tuple[str, str], list[tuple[float, float, float]]] = defaultdict(list)
    for run in sorted(p for p in sweep.iterdir() if (p / "robots.parquet").exists()):
        profile = tomllib.loads((run / "config.toml").read_text()).get("profile", "paper")
        groups[(run.name.split("__")[0], profile)].append(run_figures(run))
    print("| variant | profile | runs | final pool fitness | mean pool morph. variance (voxels) | (connectors) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for (variant, profile), values in sorted(groups.items()):
        a = np.array(values)
        sd = a.std(axis=0, ddof=1) if len(a) > 1 else np.zeros(3)
        m = a.mean(axis=0)
        print(f"| {variant} | {profile} | {len(a)} | {m[0]:.3f} ± {sd[0]:.3f} | {m[1]:.4f} ± {sd[1]:.4f} | {m[2]:.4f} ± {sd[2]:.4f} |")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
