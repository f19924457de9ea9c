r"""What the learned code carries: lift and NMI against candidate meanings, and decoders.

Candidates (per sender decision step, from :class:`~empirics.analysis.rollouts.SelfPlayRollouts`):

=============== ====================================================================
``sector``      the sender's private information (the goal sector), as recorded
``bearing``     signed bearing to the goal in 4 equal quarter-turn buckets of [-pi, pi)
``turn_sign``   whether the bearing is positive (a left turn is required)
``range``       distance to the goal in 4 buckets at the pooled quartiles over all seeds
``elapsed``     control step in 4 equal buckets of the horizon
``aligned``     the ``aligned`` feature (vehicle already pointed correctly), 0/1
=============== ====================================================================

For a code :math:`M` and a candidate :math:`Y` with counts :math:`N(m, y)` over :math:`N`
steps of one seed,

.. math::

    \text{lift} = \frac{1}{N}\sum_m \max_y N(m, y) - \frac{1}{N}\max_y N(y), \qquad
    \text{NMI} = \frac{I(M; Y)}{\min(H(M), H(Y))}

(NMI is 0 when either entropy is 0). Lift is the accuracy of the best code-to-candidate
lookup minus the majority-class rate; it is never negative. The table reports the mean over
seeds, a percentile bootstrap interval over seeds, and a p-value against codes shuffled
within each seed (which breaks their link to the candidate while keeping both marginals;
see :func:`semantics_table`), Holm-corrected across the candidates. Because the best lookup
is fitted in sample, lift is biased upwards on finite data; the mean lift of the shuffled
codes (``null_lift``) is reported beside it as the size of that bias.

Every seed is rolled out on the same held-out episodes (cross-play pairs seeds on them), so
the seed bootstrap is conditional on that one set of episodes: with 48 of them, which goals
were drawn moves a lift by more than the seed interval shows. :func:`semantics_table`
therefore also gives a two-level interval, resampling seeds and, in the same draw, the shared
episodes (each seed's steps weighted by how often their episode was drawn).

Decoders: a lookup ``code -> most frequent sector`` fitted within a seed (on half of its
episodes, read on the other half), and the same decoder transferred to every other seed,
unaligned and after relabeling the other seed's code by the global alignment
(:func:`theory.protocol.best_alignment`, group G) onto the decoder's seed.

>>> round(lift(np.array([0, 0, 1, 1]), np.array([0, 0, 1, 2])), 6)  # 3/4 - 2/4
0.25
>>> nmi(np.array([0, 1, 0, 1]), np.array([1, 0, 1, 0]))
1.0
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy import stats as sps

from empirics.analysis.rollouts import SelfPlayRollouts
from empirics.analysis.stats import holm
from theory.protocol import best_alignment, estimate_protocol

__all__ = [
    "CANDIDATES",
    "CandidateResult",
    "DecoderSummary",
    "candidate_labels",
    "range_edges",
    "lift",
    "nmi",
    "semantics_table",
    "fit_decoder",
    "decoders",
]

#: candidate meanings, in table order
CANDIDATES: tuple[str, ...] = ("sector", "bearing", "turn_sign", "range", "elapsed", "aligned")

_NEEDS = {"bearing": "bearing", "turn_sign": "bearing", "range": "range", "aligned": "aligned"}


def _joint(m: np.ndarray, y: np.ndarray) -> np.ndarray:
    m = np.asarray(m, dtype=np.int64)
    y = np.asarray(y, dtype=np.int64)
    if m.shape != y.shape or m.ndim != 1 or m.size == 0:
        raise ValueError(
            f"code and candidate must be equal-length non-empty 1-d, {m.shape} {y.shape}"
        )
    if m.min() < 0 or y.min() < 0:
        raise ValueError("code and candidate labels must be non-negative integers")
    km, ky = int(m.max()) + 1, int(y.max()) + 1
    return np.bincount(m * ky + y, minlength=km * ky).reshape(km, ky).astype(np.float64)


def _lift_of_counts(counts: np.ndarray) -> np.ndarray:
    """Lift of joint counts ``[..., code, candidate]`` (batched over leading axes)."""
    total = counts.sum(axis=(-2, -1))
    return counts.max(axis=-1).sum(axis=-1) / total - counts.sum(axis=-2).max(axis=-1) / total


def lift(m: np.ndarray, y: np.ndarray) -> float:
    """Best code-to-candidate lookup accuracy minus the majority-class rate."""
    return float(_lift_of_counts(_joint(m, y)))


def _entropy(p: np.ndarray) -> float:
    p = p[p > 0]
    return float(-(p * np.log(p)).sum())


def nmi(m: np.ndarray, y: np.ndarray) -> float:
    """Mutual information normalised by the smaller of the two entropies (0 if that is 0)."""
    n = _joint(m, y)
    p = n / n.sum()
    hm, hy = _entropy(p.sum(axis=1)), _entropy(p.sum(axis=0))
    denom = min(hm, hy)
    if denom <= 1e-15:
        return 0.0
    mi = hm + hy - _entropy(p.ravel())
    return float(min(1.0, max(0.0, mi / denom)))


def range_edges(rollouts: Sequence[SelfPlayRollouts]) -> np.ndarray:
    """The three inner quartile edges of the range feature pooled over all seeds."""
    pooled = np.concatenate([r.features["range"] for r in rollouts])
    return np.quantile(pooled, [0.25, 0.5, 0.75])


def candidate_labels(r: SelfPlayRollouts, edges: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Integer labels of every candidate available for ``r`` (those whose features exist)."""
    out = {
        "sector": r.private,
        "elapsed": np.minimum(r.step * 4 // r.horizon, 3),
    }
    f = r.features
    if "bearing" in f:
        b = np.asarray(f["bearing"])
        wrapped = (b + np.pi) % (2 * np.pi)
        out["bearing"] = np.minimum((wrapped // (np.pi / 2)).astype(np.int64), 3)
        out["turn_sign"] = (b > 0).astype(np.int64)
    if "range" in f:
        e = np.quantile(f["range"], [0.25, 0.5, 0.75]) if edges is None else np.asarray(edges)
        out["range"] = np.searchsorted(e, f["range"], side="right").astype(np.int64)
    if "aligned" in f:
        out["aligned"] = (np.asarray(f["aligned"]) > 0.5).astype(np.int64)
    return {k: out[k] for k in CANDIDATES if k in out}


@dataclasses.dataclass(frozen=True)
class CandidateResult:
    """One row of the semantics table."""

    candidate: str
    nmi: float
    lift: float
    low: float
    high: float
    p: float
    p_holm: float
    n_seeds: int
    null_lift: float = math.nan
    low_episodes: float = math.nan
    high_episodes: float = math.nan


def _null_lifts(
    m: np.ndarray, y: np.ndarray, n_perm: int, rng: np.random.Generator, batch: int = 256
) -> np.ndarray:
    """Lift of ``n_perm`` within-seed shuffles of the code (vectorised in batches)."""
    ky = int(y.max()) + 1
    km = int(m.max()) + 1
    out = np.empty(n_perm)
    for start in range(0, n_perm, batch):
        b = min(batch, n_perm - start)
        perm = rng.permuted(np.broadcast_to(m, (b, m.size)), axis=1)
        idx = perm * ky + y[None, :] + (np.arange(b) * km * ky)[:, None]
        counts = np.bincount(idx.ravel(), minlength=b * km * ky).reshape(b, km, ky)
        out[start : start + b] = _lift_of_counts(counts)
    return out


def _episode_weighted_lifts(
    m: np.ndarray, y: np.ndarray, episode: np.ndarray, draws: np.ndarray
) -> np.ndarray:
    """Lift of one seed under each row of ``draws`` (``[B, E]``: times each episode is drawn).

    Each step counts as often as its episode was drawn, so the joint counts of draw ``b``
    are ``draws[b, episode] @ onehot(m, y)``.
    """
    ky = int(y.max()) + 1
    km = int(m.max()) + 1
    onehot = np.zeros((m.size, km * ky))
    onehot[np.arange(m.size), m * ky + y] = 1.0
    counts = (draws[:, episode] @ onehot).reshape(-1, km, ky)
    with np.errstate(invalid="ignore", divide="ignore"):
        return _lift_of_counts(counts)  # NaN where the drawn episodes hold no step


def _seed_episode_interval(
    rollouts: Sequence[SelfPlayRollouts],
    labels: Sequence[np.ndarray],
    n_boot: int,
    level: float,
    rng: np.random.Generator,
) -> tuple[float, float]:
    """Percentile interval of the mean lift, resampling seeds and the shared episodes.

    Episode ``e`` is the same held-out episode for every seed, so one episode draw serves
    all seeds in a bootstrap replicate; seeds whose drawn episodes hold no step are left
    out of that replicate's mean.
    """
    n_episodes = 1 + max(int(r.episode.max()) for r in rollouts)
    picks = rng.integers(0, n_episodes, size=(n_boot, n_episodes))
    draws = np.zeros((n_boot, n_episodes))
    np.add.at(draws, (np.arange(n_boot)[:, None], picks), 1.0)
    per_seed = np.stack(
        [_episode_weighted_lifts(r.message, y, r.episode, draws) for r, y in zip(rollouts, labels)],
        axis=1,
    )  # [B, n_seeds]
    n = len(rollouts)
    chosen = per_seed[np.arange(n_boot)[:, None], rng.integers(0, n, size=(n_boot, n))]
    means = np.nanmean(chosen, axis=1)
    lo, hi = np.nanpercentile(means, [100 * (1 - level) / 2, 100 * (1 + level) / 2])
    return float(lo), float(hi)


def semantics_table(
    rollouts: Sequence[SelfPlayRollouts],
    *,
    n_boot: int = 5_000,
    n_boot_episodes: int = 1_000,
    n_perm: int = 500,
    test: str = "excess_t",
    level: float = 0.95,
    seed: int = 0,
) -> list[CandidateResult]:
    """Lift, NMI, seed-bootstrap interval and a Holm-corrected p-value per candidate.

    ``test``: ``"excess_t"`` (default, needs >= 3 seeds) -- a one-sided one-sample t-test
    over seeds of each seed's *excess lift*, its lift minus the mean lift of ``n_perm``
    within-seed shuffles of its code (so the in-sample bias of the lookup is removed and the
    seed is the unit, as for the intervals); ``"permutation"`` -- the share of joint
    shuffles (every seed's code shuffled) whose mean lift reaches the observed one, whose
    resolution is ``1 / (n_perm + 1)``. With fewer than 3 seeds, or excess lifts of zero
    variance, the permutation p-value is used. ``low``/``high`` resample seeds only;
    ``low_episodes``/``high_episodes`` (``n_boot_episodes`` replicates, 0 to skip) resample
    seeds and the shared episodes together (module docstring).
    """
    if test not in ("excess_t", "permutation"):
        raise ValueError(f"test must be 'excess_t' or 'permutation', got {test!r}")
    if not rollouts:
        raise ValueError("semantics_table needs at least one seed's rollouts")
    rng = np.random.default_rng(seed)
    edges = range_edges(rollouts) if all("range" in r.features for r in rollouts) else None
    labels = [candidate_labels(r, edges) for r in rollouts]
    names = [c for c in CANDIDATES if all(c in lab for lab in labels)]
    n = len(rollouts)
    rows = []
    for name in names:
        lifts = np.array([lift(r.message, lab[name]) for r, lab in zip(rollouts, labels)])
        nmis = np.array([nmi(r.message, lab[name]) for r, lab in zip(rollouts, labels)])
        draws = lifts[rng.integers(0, n, size=(n_boot, n))].mean(axis=1)
        lo, hi = np.percentile(draws, [100 * (1 - level) / 2, 100 * (1 + level) / 2])
        nulls = np.stack(
            [_null_lifts(r.message, lab[name], n_perm, rng) for r, lab in zip(rollouts, labels)]
        )
        obs = float(lifts.mean())
        excess = lifts - nulls.mean(axis=1)
        if test == "excess_t" and n >= 3 and float(excess.std(ddof=1)) > 0:
            p = float(sps.ttest_1samp(excess, 0.0, alternative="greater").pvalue)
        else:
            joint = nulls.mean(axis=0)
            p = (1.0 + float(np.sum(joint >= obs - 1e-12))) / (1.0 + n_perm)
        two_level = (
            _seed_episode_interval(
                rollouts, [lab[name] for lab in labels], n_boot_episodes, level, rng
            )
            if n_boot_episodes > 0
            else (math.nan, math.nan)
        )
        rows.append(
            (name, float(nmis.mean()), obs, float(lo), float(hi), p, float(nulls.mean()))
            + two_level
        )
    adj = holm([r[5] for r in rows])
    return [CandidateResult(*r[:6], float(a), n, *r[6:]) for r, a in zip(rows, adj)]


def fit_decoder(m: np.ndarray, y: np.ndarray, n_messages: int) -> np.ndarray:
    """``table[k]``: the most frequent label under code ``k`` (unseen codes: the majority)."""
    m = np.asarray(m, dtype=np.int64)
    y = np.asarray(y, dtype=np.int64)
    ky = int(y.max()) + 1
    counts = np.zeros((n_messages, ky))
    np.add.at(counts, (m, y), 1.0)
    majority = int(np.argmax(counts.sum(axis=0)))
    table = np.argmax(counts, axis=1)
    table[counts.sum(axis=1) == 0] = majority
    return table


@dataclasses.dataclass(frozen=True)
class DecoderSummary:
    """Code-to-sector decoders: within seeds (held-out episodes) and across seeds."""

    within: float
    majority: float
    cross_unaligned: float
    cross_aligned: float
    n_seeds: int


def decoders(rollouts: Sequence[SelfPlayRollouts]) -> DecoderSummary:
    """Within-seed and cross-seed decoder accuracy of the sector (module docstring)."""
    if len(rollouts) < 2:
        raise ValueError("decoders need at least two seeds")
    within, majority = [], []
    for r in rollouts:
        eps = np.unique(r.episode)
        train, test = r.episodes(eps[::2]), r.episodes(eps[1::2])
        if test.n_steps == 0 or train.n_steps == 0:
            continue
        table = fit_decoder(train.message, train.private, r.n_messages)
        within.append(float(np.mean(table[test.message] == test.private)))
        majority.append(float(np.bincount(test.private).max() / test.n_steps))
    protocols = {
        r.seed: estimate_protocol(
            r.context, r.private, r.message, r.n_contexts, r.n_private, r.n_messages
        )
        for r in rollouts
    }
    tables = {r.seed: fit_decoder(r.message, r.private, r.n_messages) for r in rollouts}
    unaligned, aligned = [], []
    for ri in rollouts:
        for rj in rollouts:
            if ri.seed == rj.seed:
                continue
            t = tables[ri.seed]
            unaligned.append(float(np.mean(t[rj.message] == rj.private)))
            g = best_alignment(protocols[rj.seed], protocols[ri.seed], "G")
            moved = g.perms[rj.context, rj.message]
            aligned.append(float(np.mean(t[moved] == rj.private)))
    return DecoderSummary(
        within=float(np.mean(within)) if within else math.nan,
        majority=float(np.mean(majority)) if majority else math.nan,
        cross_unaligned=float(np.mean(unaligned)),
        cross_aligned=float(np.mean(aligned)),
        n_seeds=len(rollouts),
    )


def table_dict(rows: Sequence[CandidateResult]) -> Mapping[str, CandidateResult]:
    """``{candidate: row}``."""
    return {r.candidate: r for r in rows}
