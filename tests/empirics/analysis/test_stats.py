"""Tests of the seed-level statistics against scipy, statsmodels and hand-computed cases."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats as sps

from empirics.analysis import stats as S


def test_mean_ci_matches_scipy_t_interval():
    """The t-interval equals scipy.stats.t.interval with the sample standard error."""
    x = np.array([0.1, 0.4, 0.35, 0.8, 0.55, 0.2])
    r = S.mean_ci(x)
    lo, hi = sps.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=sps.sem(x))
    assert r.low == pytest.approx(lo) and r.high == pytest.approx(hi)
    assert r.half_width == pytest.approx((hi - lo) / 2)


def test_mean_ci_hand_case_and_degenerate():
    """[1,2,3]: mean 2, half-width t_{2,.975}/sqrt(3) = 2.4841; n=1 has no interval."""
    r = S.mean_ci([1.0, 2.0, 3.0])
    assert r.mean == 2.0 and r.half_width == pytest.approx(4.302652729911275 / math.sqrt(3))
    assert math.isnan(S.mean_ci([0.3]).half_width)
    with pytest.raises(ValueError, match="non-finite"):
        S.mean_ci([1.0, float("nan")])


def test_iqm_is_rliable_trim_mean():
    """IQM equals trim_mean(., 0.25); by hand on 8 values it is the mean of the middle 4."""
    x = [7.0, 0.0, 100.0, 1.0, 2.0, 3.0, 5.0, 6.0]
    assert S.iqm(x) == pytest.approx((2 + 3 + 5 + 6) / 4)
    y = np.random.default_rng(1).random(25)
    assert S.iqm(y) == pytest.approx(sps.trim_mean(y, 0.25))


def test_iqm_bootstrap_agrees_with_scipy_percentile_bootstrap():
    """The seed bootstrap interval of the IQM matches scipy.stats.bootstrap (percentile)."""
    x = np.random.default_rng(2).beta(0.5, 0.5, size=25)
    r = S.iqm_ci(x, n_boot=20_000, seed=3)
    ref = sps.bootstrap(
        (x,),
        lambda a, axis: sps.trim_mean(a, 0.25, axis=axis),
        n_resamples=20_000,
        method="percentile",
        rng=np.random.default_rng(4),
    ).confidence_interval
    assert r.low == pytest.approx(ref.low, abs=0.02)
    assert r.high == pytest.approx(ref.high, abs=0.02)
    assert r.low <= r.iqm <= r.high


def test_paired_contrast_matches_scipy_ttest_rel():
    """t, p, interval and d_z equal scipy's paired test on the same seeds."""
    rng = np.random.default_rng(5)
    a = rng.random(25)
    b = a - 0.1 + 0.2 * rng.standard_normal(25)
    c = S.paired_contrast(a, b)
    ref = sps.ttest_rel(a, b)
    assert c.t == pytest.approx(ref.statistic) and c.p == pytest.approx(ref.pvalue)
    ci = ref.confidence_interval(0.95)
    assert c.low == pytest.approx(ci.low) and c.high == pytest.approx(ci.high)
    d = a - b
    assert c.dz == pytest.approx(d.mean() / d.std(ddof=1))
    assert c.improved + c.worse + c.tied == 25


def test_one_sided_upper_matches_one_sided_interval():
    """The one-sided 95% bound equals the upper end of scipy's 'less' one-sided interval."""
    rng = np.random.default_rng(6)
    d = rng.standard_normal(25) * 0.3 + 0.05
    ref = sps.ttest_1samp(d, 0.0, alternative="less").confidence_interval(0.95).high
    assert S.one_sided_upper(d) == pytest.approx(ref)
    assert S.paired_contrast(d, np.zeros(25)).upper == pytest.approx(ref)


def test_paper_upper_bound_arithmetic():
    """The paper's arithmetic through our functions: 25 seed differences with mean 0.068 and
    95% half-width 0.163 have a one-sided 95% upper bound of about +0.203, both from
    one_sided_upper and from paired_contrast against zeros."""
    z = np.random.default_rng(8).standard_normal(25)
    z = (z - z.mean()) / z.std(ddof=1)
    sd = 0.163 * math.sqrt(25) / sps.t.ppf(0.975, 24)
    d = 0.068 + sd * z
    ci = S.mean_ci(d)
    assert ci.mean == pytest.approx(0.068) and ci.half_width == pytest.approx(0.163)
    assert S.one_sided_upper(d) == pytest.approx(0.203, abs=0.002)
    assert S.paired_contrast(d, np.zeros(25)).upper == pytest.approx(0.203, abs=0.002)


def test_zero_variance_contrasts():
    """Identical seeds: contrast exactly 0 with no test; a constant shift admits none either."""
    x = np.full(5, 0.7)
    z = S.paired_contrast(x, x)
    assert z.mean == 0.0 and z.half_width == 0.0 and math.isnan(z.p) and z.dz == 0.0
    s = S.paired_contrast(x, x - 0.1)
    assert math.isnan(s.p) and not s.testable and math.isnan(s.dz)


def test_holm_matches_statsmodels():
    """holm() equals statsmodels' multipletests(method='holm') on random families."""
    multitest = pytest.importorskip("statsmodels.stats.multitest")
    rng = np.random.default_rng(7)
    for m in (1, 2, 3, 7, 12):
        p = rng.random(m) ** 2
        ref = multitest.multipletests(p, method="holm")[1]
        np.testing.assert_allclose(S.holm(p), ref)


def test_holm_hand_case_and_family():
    """Hand case: p = (.01, .04, .03) -> (.03, .06, .06); NaN members are excluded."""
    np.testing.assert_allclose(S.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    fam = S.holm_family({"a": 0.01, "b": float("nan"), "c": 0.02})
    assert fam["a"] == pytest.approx(0.02) and fam["c"] == pytest.approx(0.02)
    assert math.isnan(fam["b"])
    with pytest.raises(ValueError):
        S.holm([1.5])


def test_cluster_bootstrap_pair_weights_exact_small_case():
    """Three seeds: the bootstrap mean of a pair statistic matches exact enumeration."""
    x = np.array([[0.0, 0.2, 0.4], [0.6, 0.0, 0.8], [0.1, 0.3, 0.0]])

    def stat(counts):
        w = S.pair_weights(counts)
        return float((w * x).sum() / w.sum()) if w.sum() > 0 else math.nan

    exact = []
    for draw in itertools.product(range(3), repeat=3):
        c = np.bincount(draw, minlength=3).astype(float)
        exact.append(stat(c))
    exact = np.array(exact)
    finite = exact[np.isfinite(exact)]
    r = S.cluster_bootstrap(stat, 3, n_boot=12_000, seed=1)
    assert r.estimate == pytest.approx(x[~np.eye(3, dtype=bool)].mean())
    assert np.nanmean(r.samples) == pytest.approx(finite.mean(), abs=0.008)
    assert np.mean(np.isnan(r.samples)) == pytest.approx(3 / 27, abs=0.015)


def test_pair_weights_drop_self_pairs():
    """A seed drawn twice does not pair with itself."""
    w = S.pair_weights(np.array([2.0, 1.0, 0.0]))
    assert w.tolist() == [[0.0, 2.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 0.0]]


def test_seed_bootstrap_constant_data_is_degenerate():
    """Bootstrap of constant data has a zero-width interval at the value."""
    r = S.seed_bootstrap(lambda a: float(a.mean()), np.full(10, 0.4), n_boot=200)
    assert r.low == pytest.approx(0.4) and r.high == pytest.approx(0.4)
    assert r.p_le_zero == 0.0
