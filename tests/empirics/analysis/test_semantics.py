"""Tests of code semantics: lift, NMI, the candidate table and the decoders."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from empirics.analysis import semantics as M
from empirics.analysis.synthetic import planted_semantics


def test_lift_hand_cases():
    """Perfect code: lift = 1 - majority; code independent of the label: lift 0."""
    y = np.array([0, 0, 0, 1, 1, 2, 2, 3])
    assert M.lift(y, y) == pytest.approx(1 - 3 / 8)
    assert M.lift(np.zeros(8, dtype=int), y) == 0.0
    # each code sees labels 0 and 1 once each: lookup 2/4 = majority 2/4
    assert M.lift(np.array([0, 0, 1, 1]), np.array([0, 1, 1, 0])) == pytest.approx(0.0)


def test_nmi_matches_mutual_information_by_hand():
    """NMI = I / min(H_m, H_y): a bijection gives 1; a coarsening gives 1 too (min entropy)."""
    y = np.array([0, 1, 2, 3] * 5)
    assert M.nmi(y, (y + 1) % 4) == pytest.approx(1.0)
    assert M.nmi(y // 2, y) == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    m, z = rng.integers(0, 4, 400), rng.integers(0, 3, 400)
    joint = np.histogram2d(m, z, bins=[4, 3])[0] / 400
    pm, pz = joint.sum(1), joint.sum(0)
    mi = sps.entropy(pm) + sps.entropy(pz) - sps.entropy(joint.ravel())
    assert M.nmi(m, z) == pytest.approx(mi / min(sps.entropy(pm), sps.entropy(pz)))


def test_candidate_buckets():
    """Bearing quarters, turn sign and elapsed-time buckets land where defined."""
    rs = planted_semantics(seeds=(0,), episodes=3)
    r = rs[0]
    lab = M.candidate_labels(r)
    b = r.features["bearing"]
    assert set(lab) == set(M.CANDIDATES)
    assert np.all(lab["bearing"][b < -np.pi / 2] == 0) and np.all(
        lab["bearing"][b >= np.pi / 2] == 3
    )
    assert np.array_equal(lab["turn_sign"], (b > 0).astype(int))
    assert lab["elapsed"].max() <= 3 and np.bincount(lab["range"], minlength=4).min() > 0


def test_table_recovers_planted_sector_code():
    """A code carrying only the sector: sector lift significant, the others not."""
    rs = planted_semantics(seeds=tuple(range(6)), episodes=30, carries="sector", reliability=0.8)
    rows = M.table_dict(M.semantics_table(rs, n_boot=500, n_perm=200, seed=1))
    assert rows["sector"].lift > 0.4 and rows["sector"].p_holm < 0.05
    assert rows["sector"].low > 0
    for name in ("bearing", "turn_sign", "range", "aligned"):
        assert rows[name].lift < 0.05 and rows[name].p_holm > 0.05, name
    assert rows["sector"].nmi > rows["bearing"].nmi


def test_table_recovers_planted_bearing_code():
    """A code carrying the bearing: bearing and turn sign significant, sector not."""
    rs = planted_semantics(seeds=tuple(range(5)), episodes=20, carries="bearing", seed=3)
    rows = M.table_dict(M.semantics_table(rs, n_boot=300, n_perm=200, seed=2))
    assert rows["bearing"].p_holm < 0.05 and rows["bearing"].lift > 0.3
    assert rows["turn_sign"].p_holm < 0.05
    assert rows["sector"].p_holm > 0.05


def test_decoders_within_reads_cross_fails_alignment_repairs():
    """Scrambled per-seed codes: within-seed decoding works, transfer fails, alignment fixes."""
    rs = planted_semantics(seeds=tuple(range(5)), episodes=40, reliability=0.9, seed=4)
    d = M.decoders(rs)
    assert d.within > d.majority + 0.4
    assert d.cross_unaligned < d.within - 0.2
    assert d.cross_aligned == pytest.approx(d.within, abs=0.1)


def test_permutation_and_excess_t_agree_on_planted_code():
    """Both tests find the planted sector code and not the unrelated aligned flag."""
    rs = planted_semantics(seeds=tuple(range(5)), episodes=20, seed=8)
    for test in ("permutation", "excess_t"):
        rows = M.table_dict(M.semantics_table(rs, n_boot=200, n_perm=200, test=test, seed=3))
        assert rows["sector"].p_holm < 0.05, test
        assert rows["aligned"].p_holm > 0.05, test
        assert rows["aligned"].null_lift == pytest.approx(rows["aligned"].lift, abs=0.01)
    with pytest.raises(ValueError, match="test must be"):
        M.semantics_table(rs, test="bogus")


def test_episode_weighted_lift_counts_each_drawn_episode_as_often_as_drawn():
    """Drawing every episode once is the plain lift; drawing one episode twice is the lift
    of the steps with that episode's steps duplicated."""
    rng = np.random.default_rng(3)
    episode = np.repeat(np.arange(5), 7)
    m, y = rng.integers(0, 4, episode.size), rng.integers(0, 3, episode.size)
    draws = np.array([[1, 1, 1, 1, 1], [2, 0, 1, 1, 1]], dtype=float)
    got = M._episode_weighted_lifts(m, y, episode, draws)
    assert got[0] == pytest.approx(M.lift(m, y))
    keep = np.concatenate([np.flatnonzero(episode == 0)] * 2 + [np.flatnonzero(episode >= 2)])
    assert got[1] == pytest.approx(M.lift(m[keep], y[keep]))


def test_seed_and_episode_interval_sees_the_shared_episode_sample():
    """Seeds that are copies of one another, on shared episodes: the seed bootstrap has no
    width, but resampling the episodes too does, and it contains the estimate."""
    import dataclasses

    base = planted_semantics(seeds=(0,), episodes=12, carries="bearing", reliability=0.6)[0]
    copies = [dataclasses.replace(base, seed=s) for s in range(5)]
    rows = M.table_dict(M.semantics_table(copies, n_boot=300, n_boot_episodes=300, n_perm=50))
    row = rows["bearing"]
    assert row.high - row.low == pytest.approx(0.0)
    assert row.high_episodes - row.low_episodes > 0.02
    assert row.low_episodes <= row.lift <= row.high_episodes
    skipped = M.semantics_table(copies, n_boot=50, n_boot_episodes=0, n_perm=20)
    assert all(np.isnan(r.low_episodes) and np.isnan(r.high_episodes) for r in skipped)
