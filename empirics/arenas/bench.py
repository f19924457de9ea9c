"""Throughput of the arenas: physics-only and full-step control steps per second.

*Physics-only* times ``vmap`` of one control period of raw physics (``substeps`` calls of
``mjx.step`` holding the settled controls); *full-step* times ``vmap(arena.step)`` with
uniform random actions drawn inside the loop (actions, physics, observation, reward,
termination and auto-reset). Both run ``steps`` control steps in one ``lax.scan`` and are
timed after a first, compiling call. Rates are ``envs * steps / seconds``.
"""

from __future__ import annotations

import datetime
import math
import platform
import time
from typing import Any

import jax
import jax.numpy as jnp

from empirics import arenas
from empirics.arenas import _mjx
from empirics.arenas.base import MultiAgentArena


def _timed(fn, *args) -> tuple[float, float]:
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    return compile_s, time.perf_counter() - t0


def measure(name: str, envs: int, *, steps: int = 100, seed: int = 0, **overrides) -> dict:
    """One benchmark record for arena ``name`` at ``envs`` parallel environments."""
    if envs < 1 or steps < 1:
        raise ValueError(f"envs and steps must be >= 1, got {envs}, {steps}")
    env = arenas.load(name, **overrides)
    cfg = env.config
    keys = jax.random.split(jax.random.key(seed), envs)
    states = jax.jit(jax.vmap(env.reset))(keys)

    def physics(data):
        def body(d, _):
            return _mjx.control_step(env.mx, d, d.ctrl, cfg.substeps), None

        return jax.lax.scan(body, data, None, length=steps)[0].qpos

    def full(state, key):
        def body(carry, _):
            s, k = carry
            k, k_act = jax.random.split(k)
            ka = jax.random.split(k_act, len(env.agents))
            acts = {
                a: jax.random.uniform(ka[i], (env.action_size[a],), minval=-1.0, maxval=1.0)
                for i, a in enumerate(env.agents)
            }
            return (env.step(s, acts), k), None

        return jax.lax.scan(body, (state, key), None, length=steps)[0][0].reward

    physics_b = jax.jit(jax.vmap(physics))
    full_b = jax.jit(jax.vmap(full))
    c_phys, t_phys = _timed(physics_b, states.pipeline_state)
    c_full, t_full = _timed(full_b, states, jax.random.split(jax.random.key(seed + 1), envs))
    device = jax.devices()[0]
    return {
        "arena": name,
        "envs": envs,
        "steps": steps,
        "substeps": int(cfg.substeps),
        "physics_ctrl_steps_per_s": envs * steps / t_phys,
        "full_ctrl_steps_per_s": envs * steps / t_full,
        "physics_steps_per_s": envs * steps * cfg.substeps / t_phys,
        "physics_s": t_phys,
        "full_s": t_full,
        "compile_s": {"physics": c_phys, "full": c_full},
        "device": f"{device.platform}:{getattr(device, 'device_kind', '?')}",
        "jax": jax.__version__,
        "mujoco": _mujoco_version(),
        "python": platform.python_version(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }


def _mujoco_version() -> str:
    import mujoco

    return mujoco.__version__


def check_dtypes(state: Any) -> None:
    """Raise if any floating leaf of an arena state is not float32 (a silent x64 slowdown)."""
    for leaf in jax.tree.leaves(state):
        if jnp.issubdtype(leaf.dtype, jnp.floating) and leaf.dtype != jnp.float32:
            raise TypeError(f"arena state holds a {leaf.dtype} leaf; expected float32")


def physics_steps_per_second(
    arena: MultiAgentArena, n_envs: int, n_steps: int, key: jax.Array, repeats: int = 3
) -> float:
    """Physics-only throughput: ``vmap(arena.step)`` of zero actions, ``lax.scan``-ned.

    Returns environment (control) steps per second, compile time excluded (best of
    ``repeats`` timed calls).
    """
    zeros = {ag: jnp.zeros((n_envs, arena.action_size[ag])) for ag in arena.agents}

    @jax.jit
    def roll(state):
        def body(s, _):
            return jax.vmap(arena.step)(s, zeros), None

        return jax.lax.scan(body, state, None, n_steps)[0]

    state = jax.jit(jax.vmap(arena.reset))(jax.random.split(key, n_envs))
    jax.block_until_ready(roll(state))
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        state = roll(state)
        jax.block_until_ready(state)
        best = min(best, time.perf_counter() - t0)
    return n_envs * n_steps / best
