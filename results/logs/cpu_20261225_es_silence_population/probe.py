"""ES on the uncoupled arena under silence, one seed on the CPU: the training curve of the
search mean's population at a given population size, for as many generations as a step
budget buys (``steps = generations * population * (horizon + 1)``, the ES budget rule).

    python results/logs/cpu_20261225_es_silence_population/probe.py POPULATION STEPS [CONDITION]

Prints, every 50 generations, the mean and best training return of the last 5 generations,
their mean training success (greedy episodes of the perturbed members) and the norm of the
search mean. Everything else is ESConfig's default (sigma 0.02, lr 0.01, weight decay 0.005,
1 episode per member), so the population is the only change from the recorded runs.
"""

import sys
import time

import jax
import numpy as np

from empirics.es.config import ESConfig
from empirics.es.train import ESTrainer
from empirics.ppo.train import seed_keys

population, steps = int(sys.argv[1]), int(float(sys.argv[2]))
condition = sys.argv[3] if len(sys.argv) > 3 else "silence"
cfg = ESConfig(arena="uav_ugv", condition=condition, population=population, total_steps=steps)
trainer = ESTrainer(cfg)
state = trainer.init(seed_keys([0]))
every = 50
print(
    f"{condition} population {population}: {cfg.generations} generations "
    f"({cfg.steps_per_generation:,} steps each) for {steps:,} steps",
    flush=True,
)
t0 = time.time()
done = 0
while done < cfg.generations:
    n = min(every, cfg.generations - done)
    state, m = trainer.run(state, n)
    done += n
    m = jax.device_get(m)
    tail = slice(-min(5, n), None)
    print(
        f"gen {done:5d} steps {done * cfg.steps_per_generation / 1e6:6.2f} M  "
        f"return {np.mean(m['train/reward'][:, tail]):+.3f} "
        f"best {np.max(m['train/return_max'][:, tail]):+.3f} "
        f"success {np.mean(m['train/success'][:, tail]):.3f} "
        f"|mean| {np.mean(m['es/mean_norm'][:, -1]):.2f}  {time.time() - t0:.0f} s",
        flush=True,
    )
held = jax.device_get(trainer.evaluate(state))
print(f"held-out greedy success of the mean: {float(np.mean(held['success'])):.3f}", flush=True)
