"""Summarise the CPU warm-start pilot (spec cpu_warm_1M of the ledger): per label the mean
± 95% t half-width, the share of targets solved, and the paired contrasts against the plain
warm start (vq_k4_normal) and against the cold start (vq_k4_cold). Run from the repository root:

    .venv/bin/python results/logs/cpu_20261215_warm_pilot/summarise.py results/ledger.jsonl
"""

import json
import sys

from empirics.analysis import stats
from empirics.analysis.targets import summarise_conditions

path = sys.argv[1]
recs = [r for r in map(json.loads, open(path)) if r["spec"] == "cpu_warm_1M"]
doc = json.load(open("results/held_out_targets.json"))
by = {}
for r in recs:
    by.setdefault(r["condition"], {})[r["seed"]] = r["success"]
targets = {k[2]: v for k, v in summarise_conditions(doc, recs).items()}


def paired(v: dict, ref: dict) -> tuple[str, str]:
    """The paired contrast v - ref over their common seeds, as table cells."""
    common = sorted(set(v) & set(ref))
    if v is ref or len(common) < 2:
        return "—", "—"
    c = stats.paired_contrast([v[s] for s in common], [ref[s] for s in common])
    p = "<0.001" if c.p < 0.001 else f"{c.p:.3f}"
    return f"{c.mean:+.3f} ± {c.half_width:.3f} (n {len(common)})", p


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
    v = by[lab]
    m = stats.mean_ci(list(v.values()))
    warm_diff, warm_p = paired(v, by["vq_k4_normal"])
    cold_diff, cold_p = paired(v, by["vq_k4_cold"])
    t = targets[lab]
    print(
        f"| {lab} | {','.join(map(str, sorted(v)))} | {m.mean:.3f} ± {m.half_width:.3f} | "
        f"{t['solved_share_low']:.3f} | {warm_diff} | {warm_p} | {cold_diff} | {cold_p} |"
    )
