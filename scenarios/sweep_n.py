"""Sweep the synchrony knob N at a fixed core count M (kinematic evaluator), then print the summary.

    python scenarios/sweep_n.py runs/sweep_n [--cores 64] [--jobs 2]
"""

import argparse

from asyncevo.sweep import Sweep

parser = argparse.ArgumentParser()
parser.add_argument("out")
parser.add_argument("--cores", type=int, default=64)
parser.add_argument("--jobs", type=int, default=2)
args = parser.parse_args()

sweep = Sweep.from_base(
    "scenarios/paper/ago.toml",
    sets={"task.evaluator": "kinematic", "cluster.cores": args.cores, "stop.robots": 150},
    grid={"evolution.n_sync": [1, 2, 5, 12, 25]},
    seeds=[1, 2, 3],
)
summary = sweep.run(args.out, jobs=args.jobs)
print(summary.group_by("evolution.n_sync").mean().sort("evolution.n_sync").select("evolution.n_sync", "final_fitness", "virtual_makespan_s", "mean_core_utilisation"))
