"""Sweep the core count M at a fixed synchrony N (kinematic evaluator), then print the summary.

    python scenarios/sweep_cores.py runs/sweep_m [--n-sync 25] [--jobs 2]
"""

import argparse

from asyncevo.sweep import Sweep

parser = argparse.ArgumentParser()
parser.add_argument("out")
parser.add_argument("--n-sync", type=int, default=25)
parser.add_argument("--jobs", type=int, default=2)
args = parser.parse_args()

sweep = Sweep.from_base(
    "scenarios/paper/sgo.toml",
    sets={"task.evaluator": "kinematic", "evolution.n_sync": args.n_sync, "stop.robots": 150},
    grid={"cluster.cores": [8, 16, 32, 64, 128, 256]},
    seeds=[1, 2, 3],
)
summary = sweep.run(args.out, jobs=args.jobs)
print(summary.group_by("cluster.cores").mean().sort("cluster.cores").select("cluster.cores", "final_fitness", "virtual_makespan_s", "mean_core_utilisation"))
