"""Tests of the rollout containers and their files."""

from __future__ import annotations

import numpy as np
import pytest

from empirics.analysis import rollouts as RO
from empirics.analysis.synthetic import PlantedCode, planted_semantics


def test_selfplay_round_trip(tmp_path):
    """save/load keeps every array and feature; saving the same data again is a no-op."""
    (r,) = planted_semantics(seeds=(3,), episodes=5)
    path = RO.save_selfplay(r, tmp_path)
    RO.save_selfplay(r, tmp_path)
    (back,) = RO.load_selfplay(tmp_path)
    assert back.seed == 3 and path.name == "seed3.npz"
    for f in ("episode", "step", "context", "private", "message", "success"):
        np.testing.assert_array_equal(getattr(back, f), getattr(r, f))
    assert set(back.features) == set(RO.FEATURES)


def test_refuses_to_overwrite_different_file(tmp_path):
    """A different rollout under an existing name is refused, the old file kept."""
    a = PlantedCode(n_seeds=2, seed=0).selfplay(0, 4)
    b = PlantedCode(n_seeds=2, seed=1).selfplay(0, 4)
    RO.save_selfplay(a, tmp_path)
    with pytest.raises(FileExistsError, match="refusing"):
        RO.save_selfplay(b, tmp_path)
    np.testing.assert_array_equal(RO.load_selfplay(tmp_path)[0].message, a.message)


def test_crossplay_round_trip_and_missing(tmp_path):
    """Cross-play outcomes round-trip; a missing file loads as None."""
    s = np.random.default_rng(0).random((2, 3, 3))
    e = np.ones((2, 3, 3), dtype=int)
    o = RO.CrossPlayOutcomes((0, 1, 2), ("none", "global"), s, e)
    p = RO.save_crossplay(o, tmp_path / "x.npz")
    back = RO.load_crossplay(p)
    np.testing.assert_array_equal(back.success, o.success)
    assert back.maps == ("none", "global")
    assert RO.load_crossplay(tmp_path / "absent.npz") is None


def test_validation_names_the_problem():
    """Out-of-range indices, mismatched lengths and bad success are rejected by name."""
    ok = dict(
        seed=0,
        episode=[0, 0],
        step=[0, 1],
        context=[0, 1],
        private=[0, 1],
        message=[1, 0],
        success=[1.0],
        n_contexts=2,
        n_private=2,
        n_messages=2,
        horizon=4,
    )
    RO.SelfPlayRollouts(**ok)
    with pytest.raises(ValueError, match="message"):
        RO.SelfPlayRollouts(**{**ok, "message": [2, 0]})
    with pytest.raises(ValueError, match="context has 1 entries"):
        RO.SelfPlayRollouts(**{**ok, "context": [0]})
    with pytest.raises(ValueError, match="success"):
        RO.SelfPlayRollouts(**{**ok, "success": [1.5]})
    with pytest.raises(ValueError, match="feature 'range'"):
        RO.SelfPlayRollouts(**ok, features={"range": [1.0]})
