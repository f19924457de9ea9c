"""Arenas built once per session, with their batched ``reset``/``step`` compiled once."""

from __future__ import annotations

from types import SimpleNamespace

import jax
import pytest

from empirics import arenas

#: environments per batched call in the tests (compile cost does not depend on it much)
BATCH = 2


@pytest.fixture(scope="session")
def built():
    """``built(name)`` -> namespace(env, reset, step): jitted ``vmap`` of reset and step."""
    cache = {}

    def get(name: str):
        if name not in cache:
            env = arenas.load(name)
            cache[name] = SimpleNamespace(
                env=env,
                reset=jax.jit(jax.vmap(env.reset)),
                step=jax.jit(jax.vmap(env.step)),
            )
        return cache[name]

    return get


@pytest.fixture(scope="session")
def batch() -> int:
    return BATCH
