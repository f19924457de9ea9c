"""Writes notebooks/empirics_results.ipynb (unexecuted) with nbformat.

Run from the repository root: ``.venv/bin/python notebooks/build_empirics_results.py``.
The test suite executes the notebook (tests/notebooks/test_empirics_results.py).
"""

from __future__ import annotations

from _builder import write

CELLS = [
    (
        "md",
        """# The GPU results, read from the records

An exploratory companion to `results/REPORT.md`. Every number below is computed here, on the
CPU, from the committed artifacts — nothing is typed in and nothing is retrained:

* `results/ledger.jsonl`, one record per trained seed (held-out success, training curves);
* `results/crossplay/<spec>_<arena>_<condition>.npz`, the held-out success of every ordered
  (sender seed, receiver seed) pair under each alignment map;
* `results/rollouts/<spec>/<arena>/<condition>/seed<N>.npz`, greedy self-play rollouts.

The statistics are the project's own (`empirics.analysis.stats`, `.crossplay`, `.semantics`),
the same functions the report calls; only the bootstrap counts are smaller here so that the
notebook runs in seconds, which moves interval ends in the third decimal. The paper's values
are not shown; the report prints them beside ours as a labelled reference.""",
    ),
    (
        "code",
        """from collections import Counter

import matplotlib.pyplot as plt
import numpy as np

from empirics.analysis import crossplay as X
from empirics.analysis import figures as F
from empirics.analysis import semantics as M
from empirics.analysis import stats
from empirics.analysis.report import curve_at, seed_values
from empirics.analysis.rollouts import crossplay_path, load_crossplay, load_selfplay, selfplay_dir
from empirics.experiments.ledger import Ledger, default_ledger_path
from empirics.experiments.specs import ARENA_LABELS, EVAL_SPECS, SPECS

# after the imports: empirics.analysis.figures selects Agg when it is first imported
%matplotlib inline

N_BOOT = 2_000  # bootstrap draws (the report uses 5,000-10,000)
records = Ledger(default_ledger_path()).records()
print(f"{len(records)} records in {default_ledger_path().name}")
print("per spec:", dict(sorted(Counter(r["spec"] for r in records).items())))
print("devices:", sorted({r["device"] for r in records}))
print("code versions:", sorted({r["code_version"] for r in records}))""",
    ),
    (
        "md",
        """## Held-out success of the main spec

One row per arena and condition of spec `main`, counting only records at the spec's own step
budget (`empirics.analysis.report.seed_values`, as the report does). Success is the greedy
policy's on held-out evaluation episodes, one value per seed. Columns: the number of seeds
`n`; the mean with its 95% t half-width (`stats.mean_ci`); the interquartile mean with a
seed-bootstrap 95% interval (`stats.iqm_ci`); and the paired contrast against silence on the
seeds both conditions have (`stats.paired_contrast`), Holm-corrected within each arena
(`stats.holm_family`). A condition without records says so.""",
    ),
    (
        "code",
        """def ci(est, lo, hi):
    return f"{est:.3f} [{lo:.3f}, {hi:.3f}]"


def paired_with(a, b):
    seeds = sorted(set(a) & set(b))
    return np.array([a[s] for s in seeds]), np.array([b[s] for s in seeds])


spec = SPECS["main"]
print(f"spec main: {spec.steps:,} environment steps per seed, {len(spec.seeds)} seeds planned\\n")
print(
    f"{'arena':<10} {'condition':<11} {'n':>3}  {'mean ± t95':<15} {'IQM [95% CI]':<22} "
    f"{'vs silence':<16} p (Holm)"
)
values = {}
for arena in spec.arenas:
    vals = {c: seed_values(records, "main", arena, c) for c in spec.conditions}
    values[arena] = {c: v for c, v in vals.items() if v}
    contrasts = {}
    for c in spec.conditions:
        a, b = paired_with(vals[c], vals["silence"])
        if c != "silence" and a.size >= 2:
            contrasts[c] = stats.paired_contrast(a, b)
    holm = stats.holm_family({c: k.p for c, k in contrasts.items() if k.testable})
    for c in spec.conditions:
        x = np.array([vals[c][s] for s in sorted(vals[c])])
        if x.size == 0:
            print(f"{arena:<10} {c:<11} {0:>3}  no records")
            continue
        m = stats.mean_ci(x)
        q = stats.iqm_ci(x, n_boot=N_BOOT) if x.size >= 2 else None
        iqm = ci(q.iqm, q.low, q.high) if q else f"{stats.iqm(x):.3f}"
        if c == "silence":
            vs, p = "reference", ""
        elif c in contrasts:
            k = contrasts[c]
            vs = f"{k.mean:+.3f} ± {k.half_width:.3f}"
            p = f"{holm[c]:.2g}" if c in holm else "no test"
        else:
            vs, p = "no silence", ""
        mean = f"{m.mean:.3f} ± {m.half_width:.3f}"
        print(f"{arena:<10} {c:<11} {x.size:>3}  {mean:<15} {iqm:<22} {vs:<16} {p}")
others = Counter((r["spec"], r["arena"], r["condition"]) for r in records if r["spec"] != "main")
print("\\nother specs in the ledger (not tabled):", dict(sorted(others.items())))""",
    ),
    (
        "md",
        """## Per-seed success

Every seed's held-out success, for each arena and condition of spec `main` that has records
(points jittered horizontally; bar = mean, triangle = IQM). Arenas without any record are not
drawn. The spread is where means and IQMs part company: a single failed seed moves the mean
but not the IQM.""",
    ),
    (
        "code",
        """drawn = [a for a in spec.arenas if values[a]]
widths = [len(values[a]) + 1 for a in drawn]
fig, axes = plt.subplots(
    1, len(drawn), figsize=(1.6 * sum(widths), 3.6), width_ratios=widths, squeeze=False
)
rng = np.random.default_rng(0)
for ax, arena in zip(axes[0], drawn):
    conds = [c for c in spec.conditions if c in values[arena]]
    for k, c in enumerate(conds):
        x = np.array(list(values[arena][c].values()))
        ax.scatter(k + rng.uniform(-0.15, 0.15, x.size), x, s=14, alpha=0.7)
        ax.hlines(x.mean(), k - 0.3, k + 0.3, color="k", lw=2)
        ax.scatter([k + 0.35], [stats.iqm(x)], marker="^", color="tab:red", zorder=3)
    ax.set_xticks(range(len(conds)), conds)
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"{arena} ({ARENA_LABELS[arena]})")
axes[0][0].set_ylabel("held-out success per seed")
fig.tight_layout()
print("drawn:", {a: list(values[a]) for a in drawn})""",
    ),
    (
        "md",
        """## Learning curves

Each record carries `train_success_curve` — the stochastic policy's success with the channel
in training mode, over the episodes that ended in each update (a progress signal, not the
held-out score) — and, for channels that send symbols, `perplexity_curve`, exp H(k) of the
symbols sent (4 is the most a 4-symbol code can reach, 1 is a constant). Below: the mean over
the seeds of each main run, read at every logged step with `report.curve_at` (the last
reading at or before that step). The oracle records carry no perplexity curve.""",
    ),
    (
        "code",
        """runs = {}
for r in records:
    if r["spec"] == "main" and int(r["steps"]) == spec.steps:
        runs.setdefault((r["arena"], r["condition"]), []).append(r)

fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
for (arena, cond), rs in sorted(runs.items()):
    for ax, field in zip(axes, ("train_success_curve", "perplexity_curve")):
        curves = [r[field] for r in rs if r.get(field)]
        if not curves:
            continue
        grid = sorted({int(s) for c in curves for s, _ in c})
        mean = [np.mean([v for c in curves if (v := curve_at(c, s)) is not None]) for s in grid]
        ax.plot(np.array(grid) / 1e6, mean, marker=".", label=f"{arena}/{cond} (n={len(curves)})")
        first, last = f"{mean[0]:.2f} at {grid[0]:,}", f"{mean[-1]:.2f} at {grid[-1]:,}"
        print(f"{field:<20} {arena}/{cond}: {first} -> {last}")
axes[0].set_ylabel("training success (mean over seeds)")
axes[1].set_ylabel("codebook perplexity exp H(k)")
for ax in axes:
    ax.set_xlabel("environment steps (millions)")
    ax.legend(fontsize=8)
fig.tight_layout()""",
    ),
    (
        "md",
        """## Cross-play on the uncoupled arena

Twenty-five independently trained `vq_k4` seeds; every ordered pair of distinct seeds is
evaluated with seed *i*'s sender and seed *j*'s receiver, under four alignment maps applied to
the sender's symbols: `none` (identity), `global` (the best single relabeling, group G),
`per_context` (one relabeling per context cell, group Ĝ) and `shuffled` (a random element of
Ĝ, the control). Self-play S is the diagonal of `none`; cross-play X_g is the mean over the
off-diagonal pairs; the share of the self-play gap a map recovers is
r_g = (X_g − X_none) / (S − X_none). All of it comes from `empirics.analysis.crossplay.analyse`,
with seed-level cluster-bootstrap 95% intervals sharing one set of seed draws. The heatmaps are
`empirics.analysis.figures.fig3_crossplay` (sender rows, receiver columns; gray = not run).""",
    ),
    (
        "code",
        """ev = EVAL_SPECS["crossplay"]
run = (ev.source_spec, ev.arena, ev.condition)
path = crossplay_path(*run)
outcomes = load_crossplay(path)
rollouts = load_selfplay(selfplay_dir(*run))
if outcomes is None:
    print(f"no cross-play outcomes yet ({path.name})")
else:
    res = X.analyse(outcomes, n_boot=N_BOOT)
    print(f"{path.name}: {res.n_seeds} seeds, {res.n_pairs} ordered pairs of distinct seeds")
    print(f"{'self-play':<34} {ci(res.selfplay.estimate, res.selfplay.low, res.selfplay.high)}")
    for m, b in res.crossplay.items():
        print(f"{'cross-play, ' + m:<34} {ci(b.estimate, b.low, b.high)}")
    print(f"{'gap S - X_none':<34} {ci(res.gap.estimate, res.gap.low, res.gap.high)}")
    for m, b in res.recovered.items():
        print(f"{'share recovered, ' + m:<34} {ci(b.estimate, b.low, b.high)}")
    g = res.ghat_minus_global
    if g is not None:
        print(f"{'per_context - global':<34} {ci(g.estimate, g.low, g.high)}")
        print(f"{'P(per_context - global <= 0)':<34} {g.p_le_zero:.3f}")
    print(f"{'gap left standing (95%), at least':<34} {res.gap_left_at_least:.3f}")
    fig = F.fig3_crossplay(outcomes, {m: b.estimate for m, b in res.recovered.items()})
if rollouts:
    plan = X.plan_alignments(X.estimate_protocols(rollouts)) if len(rollouts) >= 2 else None
    occ = X.occupancy(rollouts, plan)
    print("steps per context cell, mean over ordered pairs:", np.round(occ.per_pair, 1).tolist())
    print(f"distinct per-cell permutations per pair (Ĝ map): {occ.distinct_perms:.2f}")""",
    ),
    (
        "md",
        """## What the code carries

The same self-play rollouts, read by `empirics.analysis.semantics`: for each candidate meaning
(the goal sector, bearing, turn sign, range, elapsed time, alignment) the lift — accuracy of
the best code-to-candidate lookup minus the majority rate — and NMI, with a seed-bootstrap
interval and a Holm-corrected one-sided test of the lift in excess of within-seed shuffled
codes (whose mean lift, the in-sample bias of the lookup, is shown). Then the code-to-sector
decoders: within a seed on held-out episodes, and transferred across seeds before and after
the global alignment. This is cheap (seconds); the report runs it with 500 shuffles per seed,
here 200, so the p-values may differ in their last digits.""",
    ),
    (
        "code",
        """sem = EVAL_SPECS["semantics"]
sem_run = (sem.source_spec, sem.arena, sem.condition)
sem_rollouts = load_selfplay(selfplay_dir(*sem_run))
if not sem_rollouts:
    print("no self-play rollouts yet")
else:
    eps = int(np.mean([np.unique(r.episode).size for r in sem_rollouts]))
    print(f"{'/'.join(sem_run)}: {len(sem_rollouts)} seeds, about {eps} episodes each\\n")
    rows = M.semantics_table(sem_rollouts, n_boot=N_BOOT, n_perm=200)
    print(f"{'candidate':<10} {'NMI':>6} {'lift':>7}  {'95% CI':<17} {'shuffled':>8}  p (Holm)")
    for r in rows:
        print(
            f"{r.candidate:<10} {r.nmi:>6.3f} {r.lift:>+7.3f}  [{r.low:+.3f}, {r.high:+.3f}] "
            f"{r.null_lift:>+8.3f}  {r.p_holm:.2g}"
        )
    if len(sem_rollouts) >= 2:
        d = M.decoders(sem_rollouts)
        print(f"\\ndecoder code -> sector: within seed {d.within:.3f} (majority {d.majority:.3f}),")
        print(f"across seeds unaligned {d.cross_unaligned:.3f}, aligned {d.cross_aligned:.3f}")""",
    ),
    (
        "md",
        """## Where to go next

`ratebound report` regenerates `results/REPORT.md` and `results/figures/` from the same files
with the full bootstrap counts, every table of the paper (baselines, warm start, rate sweep,
...) and the paper's values beside ours.""",
    ),
]


if __name__ == "__main__":
    write(CELLS, "empirics_results.ipynb")
