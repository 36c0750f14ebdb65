"""Sweep the core count M at a fixed synchrony N (kinematic evaluator), then print the summary.

    python scenarios/sweep_cores.py runs/sweep_m [--n-sync 25] [--jobs 2]
"""

import argparse

import polars as pl

import asyncevo


def main() -> None:
    # the sweep's jobs are spawned processes, which import this script: its work stays under main()
    parser = argparse.ArgumentParser()
    parser.add_argument("out")
    parser.add_argument("--n-sync", type=int, default=25)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()

    study = asyncevo.sweep(
        "scenarios/paper/sgo.toml", args.out, jobs=args.jobs, grid={"cluster.cores": [8, 16, 32, 64, 128, 256]}, seeds=[1, 2, 3],
        **{"task.evaluator": "kinematic", "evolution.n_sync": args.n_sync, "stop.robots": 150},
    )
    summary = study.summary
    columns = ("final_fitness", "virtual_makespan_s", "mean_core_utilisation")  # means over the seeds
    print(summary.group_by("cluster.cores").agg(pl.col(*columns).mean()).sort("cluster.cores"))


if __name__ == "__main__":
    main()
