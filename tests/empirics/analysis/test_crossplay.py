"""Tests of cross-play alignment and its analysis on planted protocols."""

from __future__ import annotations

import numpy as np
import pytest

from empirics.analysis import crossplay as X
from empirics.analysis.rollouts import CrossPlayOutcomes
from empirics.analysis.synthetic import PlantedCode, planted_crossplay


def _pipeline(code, episodes=60):
    rollouts = [code.selfplay(s, episodes) for s in range(code.n_seeds)]
    protocols = X.estimate_protocols(rollouts)
    plan = X.plan_alignments(protocols, seed=1)
    return rollouts, plan


def test_ordered_pairs_count():
    """25 seeds give 600 ordered pairs of distinct seeds, none a self-pair."""
    pairs = X.ordered_pairs(range(25))
    assert len(pairs) == 600 == len(set(pairs)) and all(a != b for a, b in pairs)


def test_planted_global_permutation_recovered_exactly():
    """With seeds differing by a planted element of G, the global map is exactly it."""
    code = PlantedCode(n_seeds=5, group="G", seed=3)
    _, plan = _pipeline(code)
    for i in range(5):
        for j in range(5):
            if i != j:
                assert plan.relabeling("global", i, j) == code.true_alignment(i, j)


def test_planted_context_permutation_recovered_exactly_by_ghat_only():
    """With per-context planted relabelings, Ĝ recovers them exactly; G cannot in general."""
    code = PlantedCode(n_seeds=4, group="Ghat", occupancy=(0.4, 0.3, 0.2, 0.1), seed=5)
    _, plan = _pipeline(code, episodes=200)
    exact_g = 0
    for i in range(4):
        for j in range(4):
            if i != j:
                assert plan.relabeling("per_context", i, j) == code.true_alignment(i, j)
                exact_g += plan.relabeling("global", i, j) == code.true_alignment(i, j)
    assert exact_g < 12
    out = planted_crossplay(code, plan)
    res = X.analyse(out, n_boot=300)
    assert res.recovered["per_context"].estimate == pytest.approx(1.0)
    assert res.ghat_minus_global.estimate > 0


def test_full_recovery_and_shuffled_recovers_nothing():
    """Planted G: the global map recovers the whole gap; the shuffled control about none;
    per-context alignment, fitted to nearly empty cells, recovers no more than global."""
    code = PlantedCode(n_seeds=12, group="G", seed=7)
    _, plan = _pipeline(code)
    res = X.analyse(planted_crossplay(code, plan), n_boot=500)
    assert res.selfplay.estimate == pytest.approx(1.0)
    assert res.gap.estimate > 0.3
    assert res.recovered["global"].estimate == pytest.approx(1.0)
    # sparse cells (5% occupancy, 3 episodes) leave Ĝ rows underdetermined: it can only lose
    assert res.recovered["per_context"].estimate <= res.recovered["global"].estimate + 1e-12
    sh = res.recovered["shuffled"]
    assert abs(sh.estimate) < 0.1 and sh.low <= 0.0 <= sh.high
    assert res.n_pairs == 12 * 11
    assert res.gap_left_at_least == pytest.approx(0.0, abs=1e-9)


def test_occupancy_counts_and_distinct_perms():
    """Occupancy sums to the steps of each seed; planted G gives 1 distinct perm where seen."""
    code = PlantedCode(n_seeds=3, group="G", occupancy=(0.7, 0.3, 0.0, 0.0), seed=2)
    rollouts, plan = _pipeline(code, episodes=30)
    occ = X.occupancy(rollouts, plan)
    assert occ.per_seed.shape == (3, 4)
    np.testing.assert_allclose(occ.per_seed.sum(axis=1), [r.n_steps for r in rollouts])
    assert occ.per_seed[:, 2:].sum() == 0
    assert 1.0 <= occ.distinct_perms <= 3.0


def test_outcomes_validation():
    """Outcomes without 'none', or with success outside [0, 1], are rejected."""
    s = np.full((1, 2, 2), 0.5)
    e = np.ones((1, 2, 2), dtype=int)
    with pytest.raises(ValueError, match="none"):
        CrossPlayOutcomes((0, 1), ("global",), s, e)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        CrossPlayOutcomes((0, 1), ("none",), s + 1, e)
    with pytest.raises(ValueError, match="unknown alignment"):
        X.plan_alignments({}, maps=("none", "magic"))


def test_run_crossplay_against_a_producer():
    """The producer-driven pipeline evaluates all 4 maps on every pair and self-play."""
    code = PlantedCode(n_seeds=4, group="G", seed=9)
    rollouts, plan, out = X.run_crossplay(code, range(4), fit_episodes=40, eval_episodes=30)
    assert len(rollouts) == 4 and out.maps == X.MAPS
    assert np.all(out.episodes[0] == 30)
    assert np.all(np.diag(out.episodes[1]) == 0) and np.all(np.isnan(np.diag(out.success[1])))
    res = X.analyse(out, n_boot=200)
    assert res.selfplay.estimate == 1.0
    assert res.recovered["global"].estimate == pytest.approx(1.0)


def test_occupancy_shares_and_distinct_perms_per_pair():
    """Balanced cells give shares near 1/4 (they sum to 1); planted Ĝ relabelings that are
    distinct per cell give every pair 4 distinct per-cell permutations, planted G gives 1,
    and the histogram counts every ordered pair once."""
    balanced = (0.25, 0.25, 0.25, 0.25)
    code = PlantedCode(n_seeds=4, group="Ghat", occupancy=balanced, seed=11)
    rollouts, plan = _pipeline(code, episodes=400)
    occ = X.occupancy(rollouts, plan)
    assert occ.share.sum() == pytest.approx(1.0)
    assert np.all(np.abs(occ.share - 0.25) < 0.05)
    lo, hi = occ.seed_share_range
    assert 0.18 < lo <= hi < 0.32
    for a in range(4):
        for b in range(4):
            if a != b:
                true = code.true_alignment(a, b)
                assert occ.pair_distinct[a, b] == len({r.tobytes() for r in true.perms})
    assert sum(occ.distinct_histogram().values()) == 12
    assert occ.distinct_perms == pytest.approx(np.mean(occ.pair_distinct[~np.eye(4, dtype=bool)]))
    g_code = PlantedCode(n_seeds=3, group="G", occupancy=balanced, seed=2)
    occ_g = X.occupancy(*_pipeline(g_code, episodes=200))
    assert occ_g.distinct_histogram() == {1: 6, 2: 0, 3: 0, 4: 0}
    assert X.occupancy(rollouts).pair_distinct is None
    assert X.occupancy(rollouts).distinct_histogram() == {}


def test_crossplay_command_reports_the_occupancy(tmp_path):
    """`ratebound crossplay`'s closing line gives the saved rollouts' steps per cell (mean
    over ordered pairs) and their shares."""
    from empirics.analysis.crossplay_commands import occupancy_line
    from empirics.analysis.rollouts import save_selfplay

    code = PlantedCode(n_seeds=2, occupancy=(0.5, 0.5, 0.0, 0.0), steps_per_episode=10)
    for s in range(2):
        save_selfplay(code.selfplay(s, 4), tmp_path)
    occ = X.occupancy([code.selfplay(s, 4) for s in range(2)])
    line = occupancy_line(tmp_path)
    assert line.startswith("context-cell occupancy: steps [")
    assert ", ".join(f"{v:.1f}" for v in occ.per_pair) in line
    assert "0.000, 0.000]" in line
