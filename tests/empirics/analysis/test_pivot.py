"""Tests of the pivot team's measurement (empirics/analysis/pivot.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from empirics import arenas
from empirics.analysis import pivot, silent_ceiling


@pytest.fixture(scope="module")
def paper_arena():
    return arenas.load("bimanual_pc")


def test_candidates_are_the_geometry_of_the_level_bar(paper_arena):
    """Each candidate point reaches, at level, exactly the targets it lists; the sets are
    distinct, the largest first; the largest is the level ceiling's; and a swing is the
    largest turn from the start direction its targets need, in [0, pi]."""
    env = paper_arena
    got = pivot.candidates(env, top=50)
    hands = np.asarray(env.hand_start, np.float64)
    span = float(np.linalg.norm(hands[1] - hands[0]))
    centres = np.asarray(env.targets, np.float64) + np.asarray(env.bar_start[:2])
    tol = float(env.config.tolerance)
    for c in got:
        hit = silent_ceiling.reachable(centres, np.array(c.receiver_xy), span / 2, span / 2, tol)
        assert tuple(np.flatnonzero(hit)) == c.reach
        d = centres[list(c.reach)] - np.array(c.receiver_xy)
        start = math.atan2(*(hands[0, :2] - hands[1, :2])[::-1])
        turn = np.abs(np.mod(np.arctan2(d[:, 1], d[:, 0]) - start + math.pi, 2 * math.pi) - math.pi)
        assert c.swing == pytest.approx(turn.max()) and 0 <= c.swing <= math.pi
    assert len({c.reach for c in got}) == len(got)
    sizes = [len(c.reach) for c in got]
    assert sizes == sorted(sizes, reverse=True)
    assert sizes[0] / 4 == silent_ceiling.for_arena(env, grid=41)["level"].fraction
    assert len(pivot.candidates(env, top=2)) == 2


def test_candidates_and_measure_refuse_bad_arguments(paper_arena):
    """A grid below 2 points, no candidates, no episodes or a non-positive swing rate are
    refused before any rollout."""
    with pytest.raises(ValueError, match="grid >= 2 and top >= 1"):
        pivot.candidates(paper_arena, grid=1)
    with pytest.raises(ValueError, match="grid >= 2 and top >= 1"):
        pivot.candidates(paper_arena, top=0)
    with pytest.raises(ValueError, match=">= 1 episode"):
        pivot.measure(paper_arena, episodes=0)
    with pytest.raises(ValueError, match="swing rate"):
        pivot.measure(paper_arena, swing_rate=float("inf"))


@pytest.mark.slow
def test_the_measured_team_is_the_best_candidate_on_training_episodes(paper_arena):
    """The point kept is a candidate whose training success is the largest; its held-out
    success is its per-target successes weighted by their episodes; it succeeds on no target
    outside its point's geometric reach (the physics does not beat the geometry); its drops
    and successes exclude each other; and the record is JSON."""
    r = pivot.measure(paper_arena, train_episodes=8, episodes=16, top=2)
    best = max(s for *_, s in r.candidates)
    assert [p for p, _, _, s in r.candidates if s == best][0] == r.receiver_xy
    total = sum(s * n for _, s, n in r.per_target)
    assert sum(n for *_, n in r.per_target) == 16 and total == pytest.approx(16 * r.success)
    assert r.success + r.drop <= 1.0 + 1e-9
    assert {t for t, s, _ in r.per_target if s > 0} <= set(r.reach)
    assert r.geometric_ceiling == 0.75
    d = r.to_dict()
    assert json.loads(json.dumps(d))["receiver_xy"] == list(r.receiver_xy)
