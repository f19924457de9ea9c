"""Arenas built once per session, with their batched ``reset``/``step`` compiled once.

The compiled functions are traced and always called under ``jax.debug_key_reuse(True)``,
so every test that steps an arena also checks that no PRNG key is consumed twice, within
a step or across calls and auto-resets.
"""

from __future__ import annotations

from types import SimpleNamespace

import jax
import pytest

from empirics import arenas

#: environments per batched call in the tests (compile cost does not depend on it much)
BATCH = 2


def _checked(fn):
    def call(*args):
        with jax.debug_key_reuse(True):
            return fn(*args)

    return call


@pytest.fixture(scope="session")
def built():
    """``built(name)`` -> namespace(env, reset, step): jitted ``vmap`` of reset and step."""
    cache = {}

    def get(name: str):
        if name not in cache:
            env = arenas.load(name)
            cache[name] = SimpleNamespace(
                env=env,
                reset=_checked(jax.jit(jax.vmap(env.reset))),
                step=_checked(jax.jit(jax.vmap(env.step))),
            )
        return cache[name]

    return get


@pytest.fixture(scope="session")
def batch() -> int:
    return BATCH
