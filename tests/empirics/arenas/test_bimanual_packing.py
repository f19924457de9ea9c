"""The bimanual arenas' packable fields (backdrive below 1, proprio_noise): what a packed seed
carries is all that differs between the arenas of two values, and a seed bound to a value
steps as the arena built with that value does (empirics.ppo.packing)."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from empirics import arenas
from empirics.ppo import packing


def _differing_leaves(a, b) -> list[str]:
    pa = jax.tree_util.tree_flatten_with_path(a)[0]
    pb = jax.tree_util.tree_leaves(b)
    return [
        jax.tree_util.keystr(path)
        for (path, x), y in zip(pa, pb, strict=True)
        if not np.array_equal(np.asarray(x), np.asarray(y))
    ]


def test_backdrive_values_differ_only_in_what_a_packed_seed_carries():
    """The arenas at backdrive 0 and 0.2 have MJX models that differ only in the solver's
    hand armature, so carrying dof_armature (with the settled state, loaded inertia and
    contact share) is carrying everything the value changes in the model."""
    a0, a2 = arenas.load("bimanual_pc"), arenas.load("bimanual_pc", backdrive=0.2)
    assert _differing_leaves(a0.mx, a2.mx) == [".dof_armature"]
    d0, d2 = a0.packed_data("backdrive"), a2.packed_data("backdrive")
    assert float(d0["contact_share"]) == 0.0 and float(d2["contact_share"]) == 1.0
    np.testing.assert_array_equal(d2["loaded_inv_mass"], a2._loaded_hands.inv_mass)
    with pytest.raises(ValueError, match="packs with no beta < 1"):
        arenas.load("bimanual").packed_data("backdrive")


def _roll(arena, state, actions):
    def body(s, act):
        s = arena.step(s, {"left": act[:3], "right": act[3:]})
        return s, (s.pipeline_state.qpos, s.obs["right"], s.reward["left"])

    return jax.lax.scan(body, state, actions)[1]


@pytest.mark.slow
def test_a_packed_program_steps_each_value_as_its_own_arena():
    """One vmapped program over seeds bound to backdrive 0, 0.05 and 0.3 (with receiver noise
    0, 1e-4 and 0) on a backdrive-0.3 base arena gives, over 12 control steps of random
    actions, each value's own arena's positions, receiver observations and rewards, to float
    tolerance; the three values' roll-outs differ from one another."""
    values = [(0.0, 0.0), (0.05, 1e-4), (0.3, 0.0)]
    alone = [arenas.load("bimanual_pc", backdrive=b, proprio_noise=n) for b, n in values]
    base = alone[-1]
    fields = ("backdrive", "proprio_noise")
    params = packing.stack_params([packing.arena_params(a, fields) for a in alone], [1, 1, 1])
    key = jax.random.PRNGKey(3)
    actions = jax.random.uniform(key, (12, 6), minval=-1.0, maxval=1.0)

    def packed(p):
        bound = packing.bind(base, p)
        return _roll(bound, bound.reset(jax.random.PRNGKey(0)), actions)

    got = jax.jit(jax.vmap(packed))(params)
    for i, arena in enumerate(alone):
        want = jax.jit(lambda s, a=arena: _roll(a, s, actions))(arena.reset(jax.random.PRNGKey(0)))
        for g, w in zip(got, want, strict=True):
            np.testing.assert_allclose(np.asarray(g[i]), np.asarray(w), rtol=1e-4, atol=1e-5)
    qpos, obs = np.asarray(got[0]), np.asarray(got[1])
    assert not np.allclose(qpos[0], qpos[2], atol=1e-6)  # the contact moves beta 0.3's hands
    assert not np.allclose(obs[0], obs[1], atol=1e-6)  # noise, and beta 0.05
