"""Sweep the synchrony knob N at a fixed core count M (kinematic evaluator), then print the summary.

    python scenarios/sweep_n.py runs/sweep_n [--cores 64] [--jobs 2]
"""

import argparse

import polars as pl

import asyncevo


def main() -> None:
    # the sweep's jobs are spawned processes, which import this script: its work stays under main()
    parser = argparse.ArgumentParser()
    parser.add_argument("out")
    parser.add_argument("--cores", type=int, default=64)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()

    study = asyncevo.sweep(
        "scenarios/paper/ago.toml", args.out, jobs=args.jobs, grid={"evolution.n_sync": [1, 2, 5, 12, 25]}, seeds=[1, 2, 3],
        **{"task.evaluator": "kinematic", "cluster.cores": args.cores, "stop.robots": 150},
    )
    summary = study.summary
    columns = ("final_fitness", "virtual_makespan_s", "mean_core_utilisation")  # means over the seeds
    print(summary.group_by("evolution.n_sync").agg(pl.col(*columns).mean()).sort("evolution.n_sync"))


if __name__ == "__main__":
    main()
