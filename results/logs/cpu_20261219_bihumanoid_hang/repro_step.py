"""The smallest reproducer we have of the CPU hang: one vmapped ``mjx.step`` of the
rigidly coupled arena, returning the whole ``mjx.Data``.

    python repro_step.py ENVS        # e.g. 256: usually hangs on two or more cores
    taskset -c 0 python repro_step.py 256   # finishes

Compilation always finishes; the hang is in execution ("dispatched" is printed, "ran" never).
"""

import sys
import time

import jax
from mujoco import mjx

from empirics import arenas

envs = int(sys.argv[1])
env = arenas.load("bihumanoid")
data = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.key(0), envs)).pipeline_state
data = jax.block_until_ready(data)
step = jax.jit(jax.vmap(lambda d: mjx.step(env.mx, d)))
t0 = time.time()
compiled = step.lower(data).compile()
print("compiled", round(time.time() - t0, 2), flush=True)
t0 = time.time()
out = compiled(data)
print("dispatched", round(time.time() - t0, 2), flush=True)
jax.block_until_ready(out)
print("ran", round(time.time() - t0, 2), flush=True)
