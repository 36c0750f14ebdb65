"""Share of robots that learned nothing among the first robots to enter the parents' pool, per variant.

    python analysis/zero_share.py SWEEP_DIR [--index 25]

For every run of a sweep directory (e.g. ``scenarios/sweeps/reduced_variants.toml``) it takes the
parents' pool after the first update at which at least INDEX robots had entered it (``pool.parquet``;
records older than the ``entered`` column count N robots per update). It prints, per variant (mean
over seeds, with the per-seed values): the share of that pool with fitness 0 (the learner never
scored an evaluation), with fitness <= 1/64 (no tile beyond the start tile: a robot that did not get
anywhere), whose learning stopped as ``not_moved``, and the share of children (born at an update)
rather than initial robots.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import polars as pl


def pool_at(run: Path, index: int) -> list[int]:
    """Robot ids of the parents' pool after the first update with at least ``index`` entrants."""
    pool = pl.read_parquet(run / "pool.parquet")
    if "entered" not in pool.columns:
        import tomllib

        n_sync = tomllib.loads((run / "config.toml").read_text())["evolution"]["n_sync"]
        pool = pool.with_columns(((pl.col("update") + 1) * n_sync).alias("entered"))
    first = pool.filter(pl.col("entered") >= index)["update"].min()
    return pool.filter(pl.col("update") == first)["robot_id"].to_list()


def run_shares(run: Path, index: int) -> dict[str, float]:
    ids = pool_at(run, index)
    robots = pl.read_parquet(run / "robots.parquet").filter(pl.col("robot_id").is_in(ids))
    n = robots.height
    return {
        "fitness_0": robots.filter(pl.col("fitness") == 0).height / n,
        "fitness_le_1_64": robots.filter(pl.col("fitness") <= 1 / 64 + 1e-12).height / n,
        "not_moved_stop": robots.filter(pl.col("stop_reason") == "not_moved").height / n,
        "children": robots.filter(pl.col("born_update") >= 0).height / n,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path)
    parser.add_argument("--index", type=int, default=25)
    args = parser.parse_args(argv)
    rows = []
    for run in sorted(p for p in args.sweep.iterdir() if (p / "robots.parquet").is_file()):
        rows.append({"variant": run.name.split("__")[0], "run": run.name, **run_shares(run, args.index)})
    if not rows:
        print(f"no run directory with robots.parquet under {args.sweep}", file=sys.stderr)
        return 2
    table = pl.DataFrame(rows)
    cols = ["fitness_0", "fitness_le_1_64", "not_moved_stop", "children"]
    summary = table.group_by("variant", maintain_order=True).agg(
        *[pl.col(c).mean().alias(c) for c in cols], *[pl.col(c).round(2).alias(f"{c}_per_seed") for c in cols[:1]])
    with pl.Config(tbl_rows=-1, tbl_cols=-1, fmt_str_lengths=60, tbl_width_chars=250, float_precision=3, fmt_table_cell_list_len=8):
        print(f"the parents' pool once {args.index} robots had entered it: shares per variant (mean over seeds)")
        print(summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
