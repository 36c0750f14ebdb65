# %% [markdown]
# # A first study in Python
#
# A notebook in percent-cell format (open it in Jupyter with jupytext, VS Code or Spyder, or run it
# as a script: `python docs/examples/first_study.py [OUT_DIR]`). It runs a small asynchronous study on
# the fast kinematic model, reads its results as polars frames, runs a two-point synchrony sweep and
# writes the reports. Times are virtual seconds (the simulated cluster's clock) unless said otherwise;
# fitness is the fraction of the arena's tiles the robot visited (0..1). A test runs it
# (tests/test_examples.py); about 1 minute of real time on 2 cores.

# %%
import sys
from pathlib import Path

import polars as pl

import asyncevo

ROOT = Path(__file__).resolve().parents[2]  # the repository (the scenarios live there)
OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("runs/first_study")
# 24 robots with P = 8: the fewest with which a synchronous run (N = P) updates its pool often enough for N to
# matter (with fewer, asyncevo.run and asyncevo.sweep warn that the design cannot answer its question)
SMALL = {"task.evaluator": "kinematic", "stop.robots": 24, "learning.budget": 20}

# %% [markdown]
# ## One run
# Overrides are dotted config keys, exactly as `--set key=value` on the command line.

# %%
run = asyncevo.run(ROOT / "scenarios" / "quickstart.toml", OUT / "run", **SMALL)
print(run)
print(run.config.evolution.pool_size, run.config.cluster.cores)  # P and M of the run

# %% [markdown]
# ## Its tables
# Every table of the run directory is a polars frame: `evaluations`, `robots`, `pool`,
# `trajectories`, `unfinished`.

# %%
print(run.evaluations.select("eval_id", "robot_id", "core", "t_start", "t_end", "fitness").head())
entered = run.robots.filter(pl.col("pool_index") >= 0)
print(f"{entered.height} robots entered the parents' pool; best fitness {entered['fitness'].max():.3f}")

# %% [markdown]
# ## The curves
# One row per update of the parents' pool: its mean, min and max fitness, morphological variance.

# %%
curves = run.pool_stats()
print(curves.select("update", "time", "robots_entered", "mean_fitness", "max_fitness"))
print(run.summary())

# %% [markdown]
# ## The best robot's body
# A plotly figure: in a notebook the cell shows it in 3D (turn it with the mouse); `run.body(id)` is its body-plan.

# %%
best = entered.sort("fitness", descending=True)["robot_id"][0]
figure = run.body_figure(best)
print(figure.layout.title.text)

# %% [markdown]
# ## A small sweep: fully asynchronous (N = 1) against fully synchronous (N = P)
# Two seeds per variant is enough to see the tool work, not to test a difference: the sweep warns so
# (a `DesignWarning`: at least 4 replicates per group are needed before any test is shown).

# %%
study = asyncevo.sweep(ROOT / "scenarios" / "quickstart.toml", OUT / "sweep", grid={"evolution.n_sync": [1, 8]},
                       seeds="1-2", jobs=1, progress=False, **SMALL)
print(study.summary.select("run", "evolution.n_sync", "seed", "final_fitness", "virtual_makespan_s"))
print(study.variant_table().select("variant", "runs", "final_fitness_median", "makespan_s_median"))
print(study.answer_table())  # per M and target: the N that gets there soonest, its speed-up over N = P

# %% [markdown]
# ## Reports and figures
# The interactive reports (self-contained HTML), and each figure as its own HTML file.

# %%
print(run.report())
print(study.report())
print(len(run.figures(OUT / "figures")), "figures written to", OUT / "figures")
