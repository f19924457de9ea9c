"""Tests of the tour team's measurement (empirics/analysis/tour.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from empirics import arenas, scripted
from empirics.analysis import tour


@pytest.fixture(scope="module")
def paper_arena():
    return arenas.load("bimanual_pc")


def test_candidates_are_the_radii_whose_path_passes_every_target(paper_arena):
    """Each candidate's planned path comes within the tolerance of every target, first at
    the steps it lists, all before the horizon ends; radii are smallest first; a loop so
    tight that it misses the targets is no candidate."""
    env = paper_arena
    got = tour.candidates(env, inward=(0.03, 0.06, 0.15))
    assert [c.radius for c in got] == sorted(c.radius for c in got)
    assert [round(c.radius, 2) for c in got] == [0.16, 0.19]  # 0.07 m misses them
    targets, tol = np.asarray(env.targets), env.config.tolerance
    for c in got:
        gap = np.linalg.norm(
            scripted.tour_path(env, c.radius)[None, :, :2] - targets[:, None], axis=-1
        )
        near = gap <= tol
        assert tuple(int(np.argmax(row)) for row in near) == c.first_pass
        assert near.any(axis=1).all() and max(c.first_pass) <= env.horizon


def test_candidates_and_measure_refuse_bad_arguments(paper_arena):
    """No offsets, an offset beyond the targets' distance, no episodes, or offsets of which
    none qualifies are refused before any rollout."""
    with pytest.raises(ValueError, match="at least one radius offset"):
        tour.candidates(paper_arena, inward=())
    with pytest.raises(ValueError, match="leaves no positive radius"):
        tour.candidates(paper_arena, inward=(0.5,))
    with pytest.raises(ValueError, match=">= 1 episode"):
        tour.measure(paper_arena, episodes=0)
    with pytest.raises(ValueError, match="no radius passes every target"):
        tour.measure(paper_arena, inward=(0.15,))


@pytest.mark.slow  # two bimanual evaluation programs compiled
def test_the_measured_team_is_the_best_candidate_on_training_episodes(paper_arena):
    """The radius kept is the first candidate of the largest training success; its held-out
    success is its per-target successes weighted by their episodes; drops and successes
    exclude each other; the mean length is within the horizon; and the record is JSON."""
    r = tour.measure(paper_arena, train_episodes=8, episodes=16, inward=(0.05, 0.03))
    best = max(s for *_, s in r.candidates)
    assert [x for x, _, s in r.candidates if s == best][0] == r.radius
    total = sum(s * n for _, s, n in r.per_target)
    assert sum(n for *_, n in r.per_target) == 16 and total == pytest.approx(16 * r.success)
    assert r.success + r.drop <= 1.0 + 1e-9 and 1 <= r.length <= paper_arena.horizon
    assert 0 <= r.hold_drop <= 1 and 1 <= r.hold_length <= paper_arena.horizon
    d = json.loads(json.dumps(r.to_dict()))
    assert d["radius"] == r.radius and d["first_pass"] == list(r.first_pass)
