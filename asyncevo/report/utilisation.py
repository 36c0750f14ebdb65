"""Core utilisation over virtual time, from a table of evaluations' start and end times (a recorded
run's, a re-timed schedule's or an imported trace's)."""

from __future__ import annotations

import numpy as np
import polars as pl


def utilisation_over_time(jobs: pl.DataFrame, cores: int, bins: int = 200) -> pl.DataFrame:
    """Share of busy cores per time bin: columns t_start_s, t_end_s, utilisation."""
    end = float(jobs.filter(pl.col("completed"))["t_end"].max() or 0.0) if "completed" in jobs.columns else float(jobs["t_end"].max() or 0.0)
    if end <= 0:
        return pl.DataFrame(schema={"t_start_s": pl.Float64, "t_end_s": pl.Float64, "utilisation": pl.Float64})
    edges = np.linspace(0.0, end, bins + 1)
    starts, ends = jobs["t_start"].to_numpy(), jobs["t_end"].to_numpy()
    busy = np.zeros(bins)
    for i in range(bins):
        lo, hi = edges[i], edges[i + 1]
        busy[i] = np.clip(np.minimum(ends, hi) - np.maximum(starts, lo), 0.0, None).sum()
    return pl.DataFrame({"t_start_s": edges[:-1], "t_end_s": edges[1:], "utilisation": busy / (cores * (edges[1] - edges[0]))})
