"""The compiled kinematic kernel's CPU time per evaluation, as the minimum of 9 batches (robust to a
noisy, shared machine), for A/B comparisons between commits: run it from each checkout, interleaved.

    OPENBLAS_NUM_THREADS=1 python analysis/kernel_min_time.py

150 random viable bodies (seed 3), random controllers, a 60 s task without the not-moved stop. The
figure `asyncevo bench kinematic` reports is a single timing and moved by up to +-40 % between
identical runs here; the minimum of 9 moved by about 5 %.
"""
import time, numpy as np
from asyncevo.body import decode, random_genome
from asyncevo.control import n_params
from asyncevo.evaluators.protocol import TaskSettings
from asyncevo.evaluators.kinematic_jit import simulate_jit
rng = np.random.default_rng(3)
plans, params, seeds = [], [], []
while len(plans) < 150:
    p = decode(random_genome(rng))
    if p.viable:
        plans.append(p); params.append(rng.uniform(-1, 1, n_params(*p.controller_shape))); seeds.append(len(plans))
task = TaskSettings(stop_if_still_after=60.0)
models = {}
simulate_jit(plans, params, seeds, task, models=models)
best = []
for _ in range(9):
    t = time.process_time(); simulate_jit(plans, params, seeds, task, models=models); best.append(time.process_time() - t)
print(f"{min(best) / len(plans) * 1e6:.1f} us/eval (min of 9), median {sorted(best)[4] / len(plans) * 1e6:.1f}")
