"""Per variant and profile: final pool fitness and mean pool morphological variance (mean ± sd over seeds).

    python analysis/profiles_summary.py SWEEP_DIR      # e.g. the output of scenarios/sweeps/profiles.toml

A run's *final pool fitness* is the mean fitness of the parents' pool after its last update; its *mean
pool morphological variance* is the mean over its pool updates of the pool's morphological variance
(``asyncevo.report.metrics.pool_stats``). Runs are grouped by the variant (the name before ``__``) and
the profile recorded in their ``config.toml``; incomplete runs are skipped.
"""

from __future__ import annotations

import sys
import tomllib
from collections import defaultdict
from pathlib import Path

import numpy as np
import polars as pl

from asyncevo.report.metrics import final_pool, pool_stats


def run_figures(run: Path) -> tuple[float, float]:
    """(final pool fitness, mean pool morphological variance) of one run directory."""
    pool, robots = pl.read_parquet(run / "pool.parquet"), pl.read_parquet(run / "robots.parquet")
    last = final_pool(pool).join(robots.select("robot_id", "fitness"), on="robot_id", how="left")
    return float(last["fitness"].mean()), float(pool_stats(pool, robots)["morph_variance"].mean())


def main(sweep: Path) -> None:
    groups: dict[tuple[str, str], list[tuple[float, float]]] = defaultdict(list)
    for run in sorted(p for p in sweep.iterdir() if (p / "robots.parquet").exists()):
        profile = tomllib.loads((run / "config.toml").read_text()).get("profile", "paper")
        groups[(run.name.split("__")[0], profile)].append(run_figures(run))
    print("| variant | profile | runs | final pool fitness | mean pool morph. variance |")
    print("| --- | --- | --- | --- | --- |")
    for (variant, profile), values in sorted(groups.items()):
        a = np.array(values)
        print(f"| {variant} | {profile} | {len(a)} | {a[:, 0].mean():.3f} ± {a[:, 0].std(ddof=1) if len(a) > 1 else 0:.3f} "
              f"| {a[:, 1].mean():.4f} ± {a[:, 1].std(ddof=1) if len(a) > 1 else 0:.4f} |")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
