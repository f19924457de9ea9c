r"""Cross-play of independently trained seeds, with the alignment maps of T3.

Pipeline
--------
1. :func:`estimate_protocols` — each seed's protocol :math:`\hat\mu_i(m \mid c, x)` from its
   self-play rollouts (:func:`theory.protocol.estimate_protocol`, counts kept).
2. :func:`plan_alignments` — for every ordered pair ``(i, j)`` of distinct seeds (sender
   ``i``, receiver ``j``; 600 pairs for 25 seeds) one relabeling per map, applied to the
   sender's messages before the receiver hears them:

   * ``none``: the identity;
   * ``global``: the element of G maximising the agreement of :math:`g\cdot\hat\mu_i` with
     :math:`\hat\mu_j` (:func:`theory.protocol.best_alignment`, group ``"G"``);
   * ``per_context``: the same over Ĝ, one permutation per context cell;
   * ``shuffled``: a uniformly random element of Ĝ, the control that destroys alignment.

   The trainer evaluates each pair under each map on held-out episodes
   (:class:`empirics.analysis.rollouts.RolloutProducer`) and returns
   :class:`~empirics.analysis.rollouts.CrossPlayOutcomes`.
3. :func:`analyse` — self-play :math:`S` (the diagonal of ``none``), cross-play
   :math:`X_g` (the mean over ordered pairs of distinct seeds under map ``g``), the gap
   :math:`S - X_\text{none}`, and the share of it each map recovers,

   .. math:: r_g = \frac{X_g - X_\text{none}}{S - X_\text{none}},

   each with a seed-level cluster-bootstrap interval (one set of seed draws shared by every
   statistic, so contrasts are paired), the per-context minus global contrast
   :math:`r_\text{per\_context} - r_\text{global}` with :math:`P(\le 0)`, and the share of the
   gap that, with 95% confidence, the best map leaves standing, :math:`1 - \max_g
   \text{high}(r_g)`.
4. :func:`occupancy` — steps per context cell (per seed and per pair, and as shares), and
   the number of distinct permutations among each pair's per-context map rows
   (:func:`theory.protocol.distinct_permutations`; 1 where Ĝ's map lies in G).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from empirics.analysis.rollouts import CrossPlayOutcomes, RolloutProducer, SelfPlayRollouts
from empirics.analysis.stats import BootstrapCI, cluster_counts, from_samples
from theory.protocol import (
    Protocol,
    Relabeling,
    best_alignment,
    distinct_permutations,
    estimate_protocol,
    random_relabeling,
)

__all__ = [
    "MAPS",
    "AlignmentPlan",
    "CrossPlayAnalysis",
    "Occupancy",
    "estimate_protocols",
    "plan_alignments",
    "ordered_pairs",
    "analyse",
    "occupancy",
    "relabel_messages",
    "run_crossplay",
]

#: the alignment maps, in panel order
MAPS: tuple[str, ...] = ("none", "global", "per_context", "shuffled")


def ordered_pairs(seeds: Sequence[int]) -> list[tuple[int, int]]:
    """Every ordered pair of distinct seeds (``n (n - 1)`` of them).

    >>> len(ordered_pairs(range(25)))
    600
    """
    s = list(seeds)
    return [(a, b) for a in s for b in s if a != b]


def relabel_messages(context: np.ndarray, message: np.ndarray, g: Relabeling) -> np.ndarray:
    """The messages as delivered under ``g``: ``g.perms[context, message]``."""
    return g.perms[np.asarray(context), np.asarray(message)]


def estimate_protocols(rollouts: Sequence[SelfPlayRollouts]) -> dict[int, Protocol]:
    """``{seed: empirical protocol}`` from each seed's self-play steps."""
    out = {}
    for r in rollouts:
        out[r.seed] = estimate_protocol(
            r.context, r.private, r.message, r.n_contexts, r.n_private, r.n_messages
        )
    shapes = {p.kernel.shape for p in out.values()}
    if len(shapes) > 1:
        raise ValueError(f"seeds' protocols have different shapes {shapes}")
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class AlignmentPlan:
    """``perms[m, i, j]``: the ``[C, K]`` relabeling of sender ``seeds[i]``'s messages for
    receiver ``seeds[j]`` under ``maps[m]`` (diagonal entries: the identity, not run)."""

    seeds: tuple[int, ...]
    maps: tuple[str, ...]
    perms: np.ndarray

    def relabeling(self, name: str, sender: int, receiver: int) -> Relabeling:
        """The relabeling for one pair (given by seed values) under one map."""
        m = self.maps.index(name)
        return Relabeling(self.perms[m, self.seeds.index(sender), self.seeds.index(receiver)])


def plan_alignments(
    protocols: Mapping[int, Protocol],
    *,
    maps: Sequence[str] = MAPS,
    seed: int = 0,
    shuffled_group: str = "Ghat",
) -> AlignmentPlan:
    """One relabeling per ordered seed pair and alignment map (see the module docstring)."""
    unknown = set(maps) - set(MAPS)
    if unknown:
        raise ValueError(f"unknown alignment maps {sorted(unknown)}; known: {MAPS}")
    seeds = tuple(sorted(protocols))
    if len(seeds) < 2:
        raise ValueError("cross-play needs at least two seeds")
    p0 = protocols[seeds[0]]
    n_c, n_k = p0.n_contexts, p0.n_messages
    rng = np.random.default_rng(seed)
    ident = np.tile(np.arange(n_k), (n_c, 1))
    perms = np.broadcast_to(ident, (len(maps), len(seeds), len(seeds), n_c, n_k)).copy()
    for a, i in enumerate(seeds):
        for b, j in enumerate(seeds):
            if i == j:
                continue
            for m, name in enumerate(maps):
                if name == "global":
                    g = best_alignment(protocols[i], protocols[j], "G")
                elif name == "per_context":
                    g = best_alignment(protocols[i], protocols[j], "Ghat")
                elif name == "shuffled":
                    g = random_relabeling(rng, n_c, n_k, shuffled_group)
                else:
                    continue
                perms[m, a, b] = g.perms
    return AlignmentPlan(seeds, tuple(maps), perms)


@dataclasses.dataclass(frozen=True, eq=False)
class CrossPlayAnalysis:
    """Summary of a cross-play experiment; every interval is a seed cluster bootstrap."""

    n_seeds: int
    n_pairs: int
    selfplay: BootstrapCI
    crossplay: Mapping[str, BootstrapCI]
    gap: BootstrapCI
    recovered: Mapping[str, BootstrapCI]
    ghat_minus_global: BootstrapCI | None
    gap_left_at_least: float


def _weighted_cross(panel: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Cross-play mean of ``panel`` under seed weights ``counts[b, :]`` (pairs i != j)."""
    ok = np.isfinite(panel)
    ok[np.diag_indices_from(ok)] = False
    x = np.where(ok, panel, 0.0)
    w = counts[:, :, None] * counts[:, None, :] * ok[None]
    tot = w.sum(axis=(1, 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(tot > 0, (w * x[None]).sum(axis=(1, 2)) / tot, np.nan)


def analyse(
    outcomes: CrossPlayOutcomes, *, n_boot: int = 5_000, seed: int = 0, level: float = 0.95
) -> CrossPlayAnalysis:
    """Self-play, cross-play per map, the gap and the share each map recovers (module doc).

    All statistics share one set of seed draws (:func:`empirics.analysis.stats.cluster_counts`),
    the first row of which is the data itself (every seed once).
    """
    n = len(outcomes.seeds)
    none = outcomes.panel("none")
    diag = np.diag(none).copy()
    if not np.all(np.isfinite(diag)):
        raise ValueError("self-play (the diagonal of map 'none') must be run for every seed")
    counts = np.vstack([np.ones((1, n)), cluster_counts(n, n_boot, seed)])
    self_ = counts @ diag / counts.sum(axis=1)
    cross = {m: _weighted_cross(outcomes.panel(m), counts) for m in outcomes.maps}
    gap = self_ - cross["none"]
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = {
            m: np.where(np.abs(gap) > 1e-12, (cross[m] - cross["none"]) / gap, np.nan)
            for m in outcomes.maps
            if m != "none"
        }

    def ci(v: np.ndarray) -> BootstrapCI:
        return from_samples(v[0], v[1:], level)

    contrast = None
    if "per_context" in shares and "global" in shares:
        contrast = ci(shares["per_context"] - shares["global"])
    recovered = {m: ci(v) for m, v in shares.items()}
    real = [recovered[m].high for m in ("global", "per_context") if m in recovered]
    left = 1.0 - max(real) if real else math.nan
    run = outcomes.episodes[outcomes.maps.index("none")] > 0
    n_pairs = int(np.sum(run & ~np.eye(n, dtype=bool)))
    return CrossPlayAnalysis(
        n_seeds=n,
        n_pairs=n_pairs,
        selfplay=ci(self_),
        crossplay={m: ci(v) for m, v in cross.items()},
        gap=ci(gap),
        recovered=recovered,
        ghat_minus_global=contrast,
        gap_left_at_least=left,
    )


@dataclasses.dataclass(frozen=True, eq=False)
class Occupancy:
    """Context-cell occupancy: ``per_seed[s, c]`` steps, ``per_pair[c]`` mean over ordered
    pairs of the two seeds' mean steps in cell ``c``, and ``distinct_perms`` the mean number
    of distinct permutations among a pair's per-context map rows.

    ``pair_distinct[a, b]`` is that number for sender ``seeds[a]`` and receiver ``seeds[b]``
    (0 on the diagonal, and everywhere when no plan was given)."""

    per_seed: np.ndarray
    per_pair: np.ndarray
    distinct_perms: float
    pair_distinct: np.ndarray | None = None

    @property
    def share(self) -> np.ndarray:
        r"""``per_pair`` as shares of the time-paired steps, :math:`N_c / \sum_{c'} N_{c'}`."""
        total = float(self.per_pair.sum())
        return self.per_pair / total if total > 0 else np.full_like(self.per_pair, np.nan)

    @property
    def seed_share_range(self) -> tuple[float, float]:
        """The smallest and largest share any seed's rollouts give any cell."""
        tot = self.per_seed.sum(axis=1, keepdims=True)
        sh = np.divide(self.per_seed, tot, out=np.full_like(self.per_seed, np.nan), where=tot > 0)
        return float(np.nanmin(sh)), float(np.nanmax(sh))

    def distinct_histogram(self) -> dict[int, int]:
        """Ordered pairs by their number of distinct per-cell permutations, ``{d: pairs}``
        for ``d = 1..C`` (``d = 1``: Ĝ's map lies in G). Empty without a plan."""
        if self.pair_distinct is None:
            return {}
        d = self.pair_distinct[~np.eye(self.pair_distinct.shape[0], dtype=bool)]
        return {k: int(np.sum(d == k)) for k in range(1, self.per_seed.shape[1] + 1)}


def occupancy(rollouts: Sequence[SelfPlayRollouts], plan: AlignmentPlan | None = None) -> Occupancy:
    """Steps per context cell, and how many distinct per-cell permutations Ĝ used per pair."""
    if not rollouts:
        raise ValueError("occupancy needs at least one seed's rollouts")
    per_seed = np.stack([r.occupancy() for r in rollouts])
    n = per_seed.shape[0]
    if n >= 2:
        pair = (per_seed[:, None, :] + per_seed[None, :, :]) / 2.0
        mask = ~np.eye(n, dtype=bool)
        per_pair = pair[mask].mean(axis=0)
    else:
        per_pair = per_seed[0]
    distinct = math.nan
    pair_distinct = None
    if plan is not None and "per_context" in plan.maps:
        m = plan.maps.index("per_context")
        k = len(plan.seeds)
        pair_distinct = np.zeros((k, k), dtype=np.int64)
        for a in range(k):
            for b in range(k):
                if a != b:
                    pair_distinct[a, b] = distinct_permutations(Relabeling(plan.perms[m, a, b]))
        distinct = float(pair_distinct[~np.eye(k, dtype=bool)].mean())
    return Occupancy(per_seed, per_pair, distinct, pair_distinct)


def run_crossplay(
    producer: RolloutProducer,
    seeds: Sequence[int],
    *,
    fit_episodes: int,
    eval_episodes: int,
    maps: Sequence[str] = MAPS,
    seed: int = 0,
    pair_chunk: int = 64,
    progress: Callable[[str], None] | None = None,
) -> tuple[list[SelfPlayRollouts], AlignmentPlan, CrossPlayOutcomes]:
    """The whole experiment against a :class:`~empirics.analysis.rollouts.RolloutProducer`.

    Self-play rollouts (``fit_episodes`` per seed) estimate each seed's protocol; the maps
    are planned from them; then every ordered pair is evaluated under every map on
    ``eval_episodes`` fresh episodes (self-play too, under ``none``), so alignment is fitted
    and scored on different episodes. A producer with ``crossplay_pairs`` evaluates a map's
    pairs in batches of ``pair_chunk``; the outcomes equal the pair-by-pair loop's.
    ``progress`` (if given) receives a line after the self-play and after every batch.
    """
    report = progress or (lambda _line: None)
    t0 = time.perf_counter()
    rollouts = [producer.selfplay(int(s), fit_episodes) for s in seeds]
    report(f"self-play: {len(rollouts)} seeds x {fit_episodes} episodes ({_since(t0)})")
    plan = plan_alignments(estimate_protocols(rollouts), maps=maps, seed=seed)
    n = len(plan.seeds)
    success = np.full((len(plan.maps), n, n), np.nan)
    count = np.zeros((len(plan.maps), n, n), dtype=np.int64)
    batched = getattr(producer, "crossplay_pairs", None)
    for m, name in enumerate(plan.maps):
        # self-play cells are scored under "none" only
        cells = [(a, b) for a in range(n) for b in range(n) if a != b or name == "none"]
        perms = np.stack([plan.perms[m, a, b] for a, b in cells])
        if batched is not None:
            # one compiled program serves every pair of this map (chunks of one shape)
            pairs = [(plan.seeds[a], plan.seeds[b]) for a, b in cells]
            size = min(pair_chunk, len(pairs))
            outs = []
            for start in range(0, len(pairs), size):
                # per-pair streams: batching (and so chunking here) never changes an outcome
                part = slice(start, start + size)
                outs.extend(batched(pairs[part], perms[part], eval_episodes, chunk=size))
                report(f"map {name}: {len(outs)}/{len(pairs)} pairs ({_since(t0)})")
        else:
            outs = []
            for (a, b), q in zip(cells, perms):
                outs.append(producer.crossplay(plan.seeds[a], plan.seeds[b], q, eval_episodes))
            report(f"map {name}: {len(outs)}/{len(cells)} pairs ({_since(t0)})")
        for (a, b), out in zip(cells, outs):
            out = np.asarray(out)
            success[m, a, b] = float(out.mean())
            count[m, a, b] = int(out.size)
    return rollouts, plan, CrossPlayOutcomes(plan.seeds, plan.maps, success, count)


def _since(t0: float) -> str:
    return f"{time.perf_counter() - t0:.0f} s"
