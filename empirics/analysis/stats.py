r"""Seed-level statistics of the paper: intervals, interquartile means, paired tests, Holm.

Every function takes one value per seed (paired functions take two arrays aligned by seed)
and returns a frozen result object. Conventions:

* **mean and t-interval.** :math:`\bar x \pm t_{n-1,\,1-\alpha/2}\, s/\sqrt n` with the
  sample standard deviation :math:`s` (``ddof=1``); the paper's "``0.983 ± 0.010``" is the
  mean and this half-width.
* **IQM.** The interquartile mean as rliable computes it: ``scipy.stats.trim_mean(x, 0.25)``
  (the mean of the middle half after cutting ``floor(0.25 n)`` values from each end), with a
  percentile bootstrap interval that resamples seeds.
* **Paired contrasts.** ``d_i = a_i - b_i`` per seed; a two-sided paired t-test, its 95%
  interval, Cohen's :math:`d_z = \bar d / s_d`, and the one-sided 95% upper bound
  :math:`\bar d + t_{n-1,\,0.95}\, s_d/\sqrt n`. A contrast with zero variance admits no
  test (its ``p`` is NaN) unless ``d`` is identically zero too, which is reported as such.
* **Holm.** Step-down adjustment within one named family: sort ``p`` ascending,
  :math:`\tilde p_{(i)} = \max_{j \le i} \min(1, (m - j + 1) p_{(j)})`; NaN p-values are not
  members of the family.
* **Cluster bootstrap.** For statistics over ordered seed pairs (cross-play) the seeds are
  the clusters: a bootstrap draw resamples seeds with replacement and weighs pair
  :math:`(i, j)`, :math:`i \ne j`, by :math:`c_i c_j` where :math:`c` counts how often each
  seed was drawn; self-pairs created by drawing a seed twice are not cross-play and carry no
  weight.

>>> round(mean_ci([1.0, 2.0, 3.0]).half_width, 6)
2.484138
>>> holm([0.01, 0.04, 0.03]).tolist()
[0.03, 0.06, 0.06]
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy import stats as sps

__all__ = [
    "MeanCI",
    "IQM",
    "PairedContrast",
    "BootstrapCI",
    "mean_ci",
    "iqm",
    "iqm_ci",
    "paired_contrast",
    "holm",
    "holm_family",
    "cohens_dz",
    "one_sided_upper",
    "seed_bootstrap",
    "cluster_bootstrap",
    "cluster_counts",
    "from_samples",
    "pair_weights",
]


def _vector(x: Sequence[float] | np.ndarray, name: str = "x", min_n: int = 1) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{name} must be one value per seed (1-d), got shape {a.shape}")
    if a.size < min_n:
        raise ValueError(f"{name} needs at least {min_n} value(s), got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} holds non-finite values")
    return a


@dataclasses.dataclass(frozen=True)
class MeanCI:
    """Mean with a two-sided t-interval (``half_width`` is NaN for n = 1)."""

    mean: float
    half_width: float
    low: float
    high: float
    n: int
    level: float = 0.95


def mean_ci(x: Sequence[float] | np.ndarray, level: float = 0.95) -> MeanCI:
    """Mean of ``x`` with the two-sided ``level`` t-interval.

    >>> r = mean_ci([0.5, 0.5, 0.5])
    >>> r.mean, r.half_width
    (0.5, 0.0)
    """
    a = _vector(x)
    n = a.size
    m = float(a.mean())
    if n < 2:
        return MeanCI(m, math.nan, math.nan, math.nan, n, level)
    se = float(a.std(ddof=1)) / math.sqrt(n)
    hw = float(sps.t.ppf(0.5 + level / 2, n - 1)) * se
    return MeanCI(m, hw, m - hw, m + hw, n, level)


@dataclasses.dataclass(frozen=True)
class BootstrapCI:
    """A bootstrap estimate: the statistic on the data and a percentile interval."""

    estimate: float
    low: float
    high: float
    samples: np.ndarray = dataclasses.field(repr=False, compare=False)
    level: float = 0.95

    @property
    def p_le_zero(self) -> float:
        """Share of bootstrap draws at or below zero."""
        s = self.samples[np.isfinite(self.samples)]
        return float(np.mean(s <= 0.0)) if s.size else math.nan


@dataclasses.dataclass(frozen=True)
class IQM:
    """Interquartile mean with a seed-level percentile bootstrap interval."""

    iqm: float
    low: float
    high: float
    n: int
    level: float = 0.95


def iqm(x: Sequence[float] | np.ndarray) -> float:
    """The interquartile mean (rliable): ``scipy.stats.trim_mean(x, 0.25)``.

    >>> iqm([0.0, 1.0, 2.0, 3.0, 100.0, 5.0, 6.0, 7.0])  # mean of 2, 3, 5, 6
    4.0
    """
    return float(sps.trim_mean(_vector(x), 0.25))


def _percentile(samples: np.ndarray, level: float) -> tuple[float, float]:
    s = samples[np.isfinite(samples)]
    if s.size == 0:
        return math.nan, math.nan
    lo, hi = np.percentile(s, [100 * (1 - level) / 2, 100 * (1 + level) / 2])
    return float(lo), float(hi)


def seed_bootstrap(
    statistic: Callable[[np.ndarray], float],
    data: np.ndarray,
    *,
    n_boot: int = 10_000,
    level: float = 0.95,
    seed: int = 0,
) -> BootstrapCI:
    """Percentile bootstrap of ``statistic`` over the rows (seeds) of ``data``.

    ``statistic`` receives an array of resampled rows (same leading length as ``data``).
    """
    data = np.asarray(data)
    if data.shape[0] < 1:
        raise ValueError("seed_bootstrap needs at least one seed")
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot}")
    rng = np.random.default_rng(seed)
    n = data.shape[0]
    idx = rng.integers(0, n, size=(n_boot, n))
    samples = np.array([statistic(data[i]) for i in idx], dtype=np.float64)
    lo, hi = _percentile(samples, level)
    return BootstrapCI(float(statistic(data)), lo, hi, samples, level)


def iqm_ci(
    x: Sequence[float] | np.ndarray, *, n_boot: int = 10_000, level: float = 0.95, seed: int = 0
) -> IQM:
    """IQM of ``x`` with a percentile bootstrap interval over seeds (vectorised)."""
    a = _vector(x)
    rng = np.random.default_rng(seed)
    draws = a[rng.integers(0, a.size, size=(n_boot, a.size))]
    samples = sps.trim_mean(draws, 0.25, axis=1)
    lo, hi = _percentile(np.asarray(samples, dtype=np.float64), level)
    return IQM(iqm(a), lo, hi, a.size, level)


def cohens_dz(a: Sequence[float], b: Sequence[float] | None = None) -> float:
    r"""Cohen's :math:`d_z = \bar d / s_d` of paired differences ``d = a - b``.

    NaN when :math:`s_d = 0` (and ``d`` not identically 0), 0.0 when ``d`` is identically 0.

    >>> cohens_dz([1.0, 2.0, 3.0], [0.0, 0.0, 0.0])
    2.0
    """
    d = _vector(a, "a", 2) - (0.0 if b is None else _vector(b, "b", 2))
    sd = float(np.std(d, ddof=1))
    if sd == 0.0:
        return 0.0 if np.all(d == 0) else math.nan
    return float(d.mean()) / sd


def one_sided_upper(d: Sequence[float], level: float = 0.95) -> float:
    r"""One-sided upper confidence bound :math:`\bar d + t_{n-1,\,level}\, s_d/\sqrt n`."""
    a = _vector(d, "d", 2)
    se = float(a.std(ddof=1)) / math.sqrt(a.size)
    return float(a.mean()) + float(sps.t.ppf(level, a.size - 1)) * se


@dataclasses.dataclass(frozen=True)
class PairedContrast:
    """A paired contrast ``a - b`` on seeds.

    ``p`` is the two-sided paired t-test p-value (NaN when the differences have zero
    variance: no test is defined); ``upper`` is the one-sided 95% upper bound,
    kept for every contrast and reported for the non-significant ones.
    """

    mean: float
    half_width: float
    low: float
    high: float
    t: float
    p: float
    dz: float
    upper: float
    n: int
    improved: int
    worse: int
    tied: int

    @property
    def testable(self) -> bool:
        """Whether a paired t-test is defined (non-zero variance of differences)."""
        return math.isfinite(self.p)


def paired_contrast(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    *,
    level: float = 0.95,
    upper_level: float = 0.95,
    tie_tol: float = 1e-12,
) -> PairedContrast:
    """The paired contrast of ``a`` minus ``b`` (aligned by seed): t-test, d_z, bounds.

    Differences with zero variance (identical inputs, or a constant shift) admit no t-test:
    ``p`` and ``t`` are NaN and the contrast is left out of any Holm family; the mean and a
    zero-width interval are still reported.
    """
    x = _vector(a, "a", 2)
    y = _vector(b, "b", 2)
    if x.shape != y.shape:
        raise ValueError(f"paired arrays differ in length: {x.size} vs {y.size}")
    d = x - y
    ci = mean_ci(d, level)
    sd = float(d.std(ddof=1))
    if sd == 0.0:
        t, p = math.nan, math.nan
    else:
        res = sps.ttest_rel(x, y)
        t, p = float(res.statistic), float(res.pvalue)
    return PairedContrast(
        mean=ci.mean,
        half_width=ci.half_width,
        low=ci.low,
        high=ci.high,
        t=t,
        p=p,
        dz=cohens_dz(x, y),
        upper=one_sided_upper(d, upper_level),
        n=int(d.size),
        improved=int(np.sum(d > tie_tol)),
        worse=int(np.sum(d < -tie_tol)),
        tied=int(np.sum(np.abs(d) <= tie_tol)),
    )


def holm(p: Sequence[float] | np.ndarray) -> np.ndarray:
    """Holm step-down adjusted p-values of one family; NaN entries stay NaN, not counted.

    >>> holm([0.2, float("nan"), 0.01]).tolist()
    [0.2, nan, 0.02]
    """
    a = np.asarray(p, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"p must be 1-d, got shape {a.shape}")
    ok = np.isfinite(a)
    if np.any((a[ok] < 0) | (a[ok] > 1)):
        raise ValueError("p-values must lie in [0, 1]")
    out = np.full(a.shape, np.nan)
    vals = a[ok]
    m = vals.size
    if m == 0:
        return out
    order = np.argsort(vals, kind="stable")
    adj = np.minimum(1.0, (m - np.arange(m)) * vals[order])
    adj = np.maximum.accumulate(adj)
    res = np.empty(m)
    res[order] = adj
    out[ok] = res
    return out


def holm_family(family: Mapping[str, float]) -> dict[str, float]:
    """Holm-adjust a named family ``{contrast name: p}``; returns ``{name: adjusted p}``."""
    names = list(family)
    adj = holm([family[n] for n in names])
    return {n: float(v) for n, v in zip(names, adj, strict=True)}


def pair_weights(counts: np.ndarray) -> np.ndarray:
    """``W[i, j] = c_i c_j`` for ``i != j`` and 0 on the diagonal (seed draw counts ``c``)."""
    c = np.asarray(counts, dtype=np.float64)
    w = np.outer(c, c)
    np.fill_diagonal(w, 0.0)
    return w


def cluster_counts(n_seeds: int, n_boot: int, seed: int = 0) -> np.ndarray:
    """``counts[b, i]``: how often seed ``i`` is drawn in bootstrap draw ``b`` (rows sum to n)."""
    if n_seeds < 2:
        raise ValueError(f"a cluster bootstrap needs at least 2 seeds, got {n_seeds}")
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot}")
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, n_seeds, size=(n_boot, n_seeds))
    counts = np.zeros((n_boot, n_seeds))
    np.add.at(counts, (np.repeat(np.arange(n_boot), n_seeds), draws.ravel()), 1.0)
    return counts


def from_samples(estimate: float, samples: np.ndarray, level: float = 0.95) -> BootstrapCI:
    """A :class:`BootstrapCI` from an estimate and its bootstrap draws (NaN draws ignored)."""
    samples = np.asarray(samples, dtype=np.float64)
    lo, hi = _percentile(samples, level)
    return BootstrapCI(float(estimate), lo, hi, samples, level)


def cluster_bootstrap(
    statistic: Callable[[np.ndarray], float],
    n_seeds: int,
    *,
    n_boot: int = 5_000,
    level: float = 0.95,
    seed: int = 0,
) -> BootstrapCI:
    """Cluster (seed-level) bootstrap of a statistic of seed draw counts.

    ``statistic(counts)`` receives ``counts[i]``, how many times seed ``i`` was drawn (all
    ones for the estimate on the data), and computes its value with those seed weights, e.g.
    a cross-play mean ``sum(W * X) / sum(W)`` with ``W = pair_weights(counts)``. Draws whose
    statistic is undefined (NaN, e.g. a single distinct seed drawn) are left out of the
    interval. Calls with the same ``seed`` and ``n_seeds`` use the same draws, so intervals
    of several statistics computed that way are paired.
    """
    counts = cluster_counts(n_seeds, n_boot, seed)
    with np.errstate(invalid="ignore", divide="ignore"):
        samples = np.array([statistic(c) for c in counts], dtype=np.float64)
        estimate = float(statistic(np.ones(n_seeds)))
    return from_samples(estimate, samples, level)
