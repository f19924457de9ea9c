"""Summarise the CPU warm-start pilot (spec cpu_warm_1M of the ledger). Run from the
repository root:

    .venv/bin/python results/logs/cpu_20261215_warm_pilot/summarise.py results/ledger.jsonl

Table 1, per label: the mean held-out success ± 95% t half-width, the share of targets
solved, and the paired contrasts against the plain warm start (vq_k4_normal) and against
the cold start (vq_k4_cold), with the one-sided 95% upper bound where a contrast is not
significant at 0.05.

Table 2, the speed of discovery: a warm start could find the code sooner and still end where
the cold start ends. Each record's training-success curve (one point per logged update) is
reduced to its mean over the run, the normalised area under the curve,
``AUC = (1/K) sum_k s_k`` for the K logged points, and to the first logged step at which
training success reaches 0.9 (None if never; the median is over the seeds that reach it).
The AUC is paired against the cold start.
"""

import json
import statistics
import sys

from empirics.analysis import stats
from empirics.analysis.targets import summarise_conditions

path = sys.argv[1]
recs = [r for r in map(json.loads, open(path)) if r["spec"] == "cpu_warm_1M"]
doc = json.load(open("results/held_out_targets.json"))
success: dict[str, dict[int, float]] = {}
auc: dict[str, dict[int, float]] = {}
first_90: dict[str, dict[int, int | None]] = {}
for r in recs:
    lab, s, curve = r["condition"], r["seed"], r["train_success_curve"]
    success.setdefault(lab, {})[s] = r["success"]
    auc.setdefault(lab, {})[s] = sum(v for _, v in curve) / len(curve)
    first_90.setdefault(lab, {})[s] = next((t for t, v in curve if v >= 0.9), None)
targets = {k[2]: v for k, v in summarise_conditions(doc, recs).items()}


def paired(v: dict, ref: dict) -> tuple[str, str]:
    """The paired contrast v - ref over their common seeds, as table cells; a contrast that
    is not significant at 0.05 carries its one-sided 95% upper bound."""
    common = sorted(set(v) & set(ref))
    if v is ref or len(common) < 2:
        return "—", "—"
    c = stats.paired_contrast([v[s] for s in common], [ref[s] for s in common])
    p = "<0.001" if c.p < 0.001 else f"{c.p:.3f}"
    upper = f", upper {c.upper:+.3f}" if c.p >= 0.05 else ""
    return f"{c.mean:+.3f} ± {c.half_width:.3f} (n {len(common)}{upper})", p


def seeds(v: dict) -> str:
    """Seed set as ranges, e.g. 0-15."""
    ss, runs = sorted(v), []
    for s in ss:
        if runs and s == runs[-1][1] + 1:
            runs[-1][1] = s
        else:
            runs.append([s, s])
    return ",".join(f"{a}" if a == b else f"{a}-{b}" for a, b in runs)


order = [
    "vq_k4_cold",
    "vq_k4_normal",
    "vq_k4_letters",
    "vq_k4_fresh_log_std",
    "vq_k4_fresh_critics",
    "vq_k4_fresh_sender",
    "vq_k4_fresh_receiver",
]
print(
    "| label | seeds | held-out success | targets solved "
    "| minus plain warm start (paired) | p | minus cold start (paired) | p |"
)
print("|---|---|---|---|---|---|---|---|")
for lab in order:
    v = success[lab]
    m = stats.mean_ci(list(v.values()))
    warm_diff, warm_p = paired(v, success["vq_k4_normal"])
    cold_diff, cold_p = paired(v, success["vq_k4_cold"])
    t = targets[lab]
    print(
        f"| {lab} | {seeds(v)} | {m.mean:.3f} ± {m.half_width:.3f} | "
        f"{t['solved_share_low']:.3f} | {warm_diff} | {warm_p} | {cold_diff} | {cold_p} |"
    )

print()
print(
    "| label | seeds | mean training success over the run (AUC) | minus cold start (paired) "
    "| p | seeds reaching 0.9 | median first step at 0.9 |"
)
print("|---|---|---|---|---|---|---|")
for lab in order:
    a = auc[lab]
    m = stats.mean_ci(list(a.values()))
    diff, p = paired(a, auc["vq_k4_cold"])
    hits = [t for t in first_90[lab].values() if t is not None]
    median = f"{statistics.median(hits):,.0f}" if hits else "—"
    print(
        f"| {lab} | {seeds(a)} | {m.mean:.3f} ± {m.half_width:.3f} | {diff} | {p} | "
        f"{len(hits)} / {len(a)} | {median} |"
    )
