"""The measurement helpers of uav_ugv_balanced's properties (occupancy bookkeeping)."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from empirics import arenas
from empirics.arenas.balanced_properties import cell_occupancy, episode_cells, episode_contexts


def test_turning_heading_fills_every_cell_of_every_episode():
    """With a quarter turn per step, every episode of L >= 15 steps gives each cell at least
    a fifth of its steps, for any start headings and lengths; held, the start heading's
    cell takes the whole episode."""
    rng = np.random.default_rng(0)
    start = rng.integers(0, 4, 200)
    length = rng.integers(15, 161, 200)
    occ = cell_occupancy(start, length, 1)
    assert occ["min_episode_share"] >= 0.2
    assert sum(occ["steps"]) == int(length.sum())
    assert max(occ["steps"]) - min(occ["steps"]) <= 200
    held = cell_occupancy(start, length, 0)
    assert held["min_episode_share"] == 0.0
    np.testing.assert_array_equal(
        held["steps"], np.bincount(start, weights=length, minlength=4).astype(int)
    )
    assert occ["start_heading_episodes"] == np.bincount(start, minlength=4).tolist()


def test_bad_input_is_refused():
    """Mismatched shapes and negative lengths are ValueErrors."""
    with pytest.raises(ValueError, match="one length"):
        episode_cells(np.array([0, 1]), np.array([3]), 1)
    with pytest.raises(ValueError, match=">= 0"):
        episode_cells(np.array([0]), np.array([-1]), 1)


def test_episode_contexts_follow_evaluates_key_layout():
    """The start headings episode_contexts reports are those of the episodes
    scripted.evaluate resets (episode e from split(split(key, E)[e])[0])."""
    env = arenas.load("uav_ugv_balanced")
    key = jax.random.key(3)
    got = episode_contexts(env, key, 6)
    keys = jax.random.split(key, 6)
    want = [int(env.reset(jax.random.split(k)[0]).info["context"]) for k in keys]
    assert got.tolist() == want


def test_module_doctests_run():
    """The docstring examples of the measurement helpers and of the arena module hold."""
    import doctest

    import empirics.arenas.balanced_properties as props
    import empirics.arenas.uav_ugv_balanced as arena

    for mod in (props, arena):
        result = doctest.testmod(mod)
        assert result.attempted > 0 and result.failed == 0, mod.__name__
