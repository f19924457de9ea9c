"""The paper's four figures and one of ours, drawn with matplotlib's Agg backend from
computed values.

Each ``figN_*`` function takes plain per-seed data (``{condition: {seed: success}}``
mappings, or cross-play outcomes) and returns a :class:`matplotlib.figure.Figure`;
:func:`save` writes it as PNG atomically. Conditions without data are drawn as absent (and
labelled so), never filled in.

1. :func:`fig1_coupling` — each condition's success minus silence per arena with 95%
   t-intervals (paired on seeds), and the matched-rate contrast engineered minus ``vq_k4``.
2. :func:`fig2_bimodal` — per-seed success on the partially coupled arena, mean (bar) and
   IQM (triangle) marked, and a histogram of the learned channel alone.
3. :func:`fig3_crossplay` — the ordered-pair success matrix, one panel per alignment map,
   diagonal cells gray where no self-map was run.
4. :func:`fig4_warmstart` — cold against warm start joined per seed, with the engineered and
   silent means as horizontal lines.

Not in the paper: :func:`warm_controls` — the cold start, the warm start and our controls of
it side by side, each seed joined across them, with per-condition means and 95% t-intervals.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from empirics.analysis import stats  # noqa: E402
from empirics.analysis.rollouts import CrossPlayOutcomes  # noqa: E402
from empirics.atomic import replacing  # noqa: E402

__all__ = [
    "fig1_coupling",
    "fig2_bimodal",
    "fig3_crossplay",
    "fig4_warmstart",
    "warm_controls",
    "save",
    "paired",
]

SeedValues = Mapping[int, float]


def paired(a: SeedValues, b: SeedValues) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Values of the seeds present in both, in seed order."""
    seeds = sorted(set(a) & set(b))
    return (
        np.array([a[s] for s in seeds], dtype=float),
        np.array([b[s] for s in seeds], dtype=float),
        seeds,
    )


def _contrast(a: SeedValues, b: SeedValues) -> tuple[float, float]:
    x, y, _ = paired(a, b)
    if x.size < 2:
        return (float(np.mean(x - y)) if x.size else np.nan), np.nan
    c = stats.paired_contrast(x, y)
    return c.mean, c.half_width


def fig1_coupling(
    data: Mapping[str, Mapping[str, SeedValues]],
    arenas: Sequence[str],
    labels: Mapping[str, str],
    conditions: Sequence[str] = ("oracle", "engineered", "vq_k4"),
) -> Figure:
    """Success minus silence by arena, and engineered minus ``vq_k4``.

    ``data[arena][condition] = {seed: success}``.
    """
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8), width_ratios=(2, 1))
    width = 0.8 / max(1, len(conditions))
    x = np.arange(len(arenas))
    measured = np.zeros(len(arenas), dtype=bool)
    for k, cond in enumerate(conditions):
        means, errs = [], []
        for arena in arenas:
            d = data.get(arena, {})
            if cond in d and "silence" in d:
                m, e = _contrast(d[cond], d["silence"])
            else:
                m, e = np.nan, np.nan
            means.append(m)
            errs.append(e)
        measured |= np.isfinite(means)
        left.bar(
            x + (k - (len(conditions) - 1) / 2) * width,
            means,
            width,
            yerr=errs,
            capsize=3,
            label=cond,
        )
    left.axhline(0, color="k", lw=0.8)
    left.set_xticks(x, [labels.get(a, a) for a in arenas])
    left.set_ylabel("success minus silence")
    left.legend(fontsize=8)
    left.set_title("communication value by coupling")
    means, errs = [], []
    for arena in arenas:
        d = data.get(arena, {})
        if "engineered" in d and "vq_k4" in d:
            m, e = _contrast(d["engineered"], d["vq_k4"])
        else:
            m, e = np.nan, np.nan
        means.append(m)
        errs.append(e)
    right.bar(x, means, 0.6, yerr=errs, capsize=3, color="tab:red")
    right.axhline(0, color="k", lw=0.8)
    right.set_xticks(x, [labels.get(a, a) for a in arenas])
    right.set_ylabel("engineered minus vq_k4 (2 bits each)")
    right.set_title("matched-rate contrast")
    for ax, missing in ((left, ~measured), (right, ~np.isfinite(means))):
        for xi in x[missing]:
            ax.text(xi, 0, "no data", ha="center", va="bottom", fontsize=8)
    fig.tight_layout()
    return fig


def fig2_bimodal(
    data: Mapping[str, SeedValues],
    conditions: Sequence[str] = ("oracle", "engineered", "vq_k4", "silence"),
    learned: str = "vq_k4",
    arena: str = "partially coupled arena",
) -> Figure:
    """Per-seed success with mean (bar) and IQM (triangle); histogram of ``learned``.

    ``arena`` names, in the title, the arena the seeds come from."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8), width_ratios=(2, 1))
    rng = np.random.default_rng(0)
    for k, cond in enumerate(conditions):
        vals = np.array(list(data.get(cond, {}).values()), dtype=float)
        if vals.size == 0:
            left.text(k, 0.5, "no data", ha="center", fontsize=8)
            continue
        left.scatter(k + rng.uniform(-0.15, 0.15, vals.size), vals, s=14, alpha=0.7)
        left.hlines(vals.mean(), k - 0.3, k + 0.3, color="k", lw=2)
        left.scatter([k + 0.35], [stats.iqm(vals)], marker="^", color="tab:red", zorder=3)
    left.set_xticks(range(len(conditions)), list(conditions))
    left.set_ylim(-0.05, 1.05)
    left.set_ylabel("evaluation success per seed")
    left.set_title(f"{arena}: bar = mean, triangle = IQM", fontsize=9)
    vals = np.array(list(data.get(learned, {}).values()), dtype=float)
    if vals.size:
        right.hist(vals, bins=np.linspace(0, 1, 11), color="tab:blue")
    else:
        right.text(0.5, 0.5, "no data", ha="center")
    right.set_xlabel(f"{learned} success")
    right.set_ylabel("seeds")
    fig.tight_layout()
    return fig


def fig3_crossplay(
    outcomes: CrossPlayOutcomes, recovered: Mapping[str, float] | None = None
) -> Figure:
    """One success-matrix panel per alignment map (sender rows, receiver columns)."""
    n_maps = len(outcomes.maps)
    fig, axes = plt.subplots(
        1, n_maps, figsize=(3.0 * n_maps + 1.0, 3.6), squeeze=False, layout="constrained"
    )
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.6")
    n = len(outcomes.seeds)
    off = ~np.eye(n, dtype=bool)
    ticks = np.arange(0, n, max(1, n // 5))
    for k, (ax, name) in enumerate(zip(axes[0], outcomes.maps)):
        panel = np.array(outcomes.panel(name), dtype=float)
        im = ax.imshow(np.ma.masked_invalid(panel), vmin=0, vmax=1, cmap=cmap)
        cross = np.nanmean(np.where(off, panel, np.nan))
        title = f"{name}\ncross-play {cross:.3f}"
        if recovered and name in recovered and np.isfinite(recovered[name]):
            title += f", recovers {recovered[name]:.3f}"
        ax.set_title(title, fontsize=9)
        ax.set_xticks(ticks, [str(outcomes.seeds[t]) for t in ticks])
        ax.set_yticks(ticks, [str(outcomes.seeds[t]) for t in ticks])
        ax.set_xlabel("receiver seed")
        if k == 0:
            ax.set_ylabel("sender seed")
    fig.colorbar(im, ax=list(axes[0]), shrink=0.8, label="success")
    return fig


def fig4_warmstart(
    cold: SeedValues,
    warm: SeedValues,
    engineered: SeedValues | None = None,
    silence: SeedValues | None = None,
) -> Figure:
    """Cold- and warm-started success joined per seed, references as horizontal lines."""
    fig, ax = plt.subplots(figsize=(5.5, 4))
    c, w, seeds = paired(cold, warm)
    for a, b in zip(c, w):
        colour = "tab:green" if b > a else ("tab:red" if b < a else "0.5")
        ax.plot([0, 1], [a, b], color=colour, alpha=0.7, marker="o", ms=3)
    if not seeds:
        ax.text(0.5, 0.5, "no paired seeds", ha="center")
    for ref, name, style in ((engineered, "engineered", "--"), (silence, "silence", ":")):
        if ref:
            ax.axhline(float(np.mean(list(ref.values()))), color="k", ls=style, label=name)
    ax.set_xticks([0, 1], ["cold start", "warm start"])
    ax.set_xlim(-0.2, 1.2)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("success per seed")
    ax.set_title(f"warm vs cold start, {len(seeds)} paired seeds")
    if engineered or silence:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def warm_controls(
    columns: Mapping[str, SeedValues],
    references: Mapping[str, SeedValues] | None = None,
) -> Figure:
    """Success per seed for each named start, in the given order, one grey line per seed
    through the columns it appears in; a black bar marks each column's mean with its 95%
    t-interval (``stats.mean_ci``) and reference conditions (e.g. engineered, silence) are
    horizontal lines. A column without records is labelled so and left empty."""
    names = list(columns)
    references = references or {}
    fig, ax = plt.subplots(figsize=(1.4 * max(len(names), 2) + 1.5, 4))
    seeds = sorted({s for values in columns.values() for s in values})
    for s in seeds:
        xs = [i for i, n in enumerate(names) if s in columns[n]]
        ax.plot(xs, [columns[names[i]][s] for i in xs], color="0.6", alpha=0.45, lw=0.8)
        ax.scatter(xs, [columns[names[i]][s] for i in xs], color="tab:blue", s=9, zorder=3)
    labels = []
    for i, name in enumerate(names):
        values = np.array(list(columns[name].values()), dtype=float)
        labels.append(f"{name}\n(n={values.size})" if values.size else f"{name}\n(no records)")
        if values.size:
            ci = stats.mean_ci(values)
            err = ci.half_width if values.size >= 2 else None  # no interval from one seed
            ax.errorbar(i + 0.18, ci.mean, yerr=err, color="k", marker="_", ms=14, capsize=3,
                        zorder=4)  # fmt: skip
    for (name, ref), style in zip(references.items(), ("--", ":", "-.")):
        if ref:
            ax.axhline(float(np.mean(list(ref.values()))), color="k", ls=style, lw=1, label=name)
    ax.set_xticks(range(len(names)), labels, fontsize=8)
    ax.set_xlim(-0.4, len(names) - 0.4)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("success per seed")
    ax.set_title("warm start and our controls of it (not in the paper)")
    if any(references.values()):
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig


def save(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` as PNG to ``path`` atomically (:mod:`empirics.atomic`) and close it."""
    try:
        with replacing(path, "wb") as fh:
            fig.savefig(fh, format="png", dpi=110, metadata={"Software": None})
    finally:
        plt.close(fig)
    return Path(path)
