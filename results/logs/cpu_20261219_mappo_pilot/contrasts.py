"""Per-seed successes and paired contrasts of the MAPPO CPU pilot (bimanual, 1 M steps).

Run from the repository root, optionally naming further ledgers to read beside
`results/ledger.jsonl`:

    .venv/bin/python results/logs/cpu_20261219_mappo_pilot/contrasts.py [LEDGER ...]

Each condition trained with the centralised critic (`cpu_mappo_1M`) is paired by seed with
the same condition trained with independent critics in the rate pilot (`cpu_rate_1M`); the
Holm family is the two MAPPO-minus-IPPO contrasts. The within-learner matched-rate contrasts
(`vq_k4` minus silence) are printed outside it, unadjusted.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from empirics.analysis.stats import PairedContrast, holm_family, iqm, mean_ci, paired_contrast

LEARNERS = {"cpu_rate_1M": "ippo", "cpu_mappo_1M": "mappo"}
CONDITIONS = ("vq_k4", "silence")


def load(path: Path) -> dict[tuple[str, str], dict[int, dict]]:
    """``{(critic, condition): {seed: record}}`` of the two pilots' records in ``path``."""
    out: dict[tuple[str, str], dict[int, dict]] = {}
    for line in path.read_text().splitlines():
        r = json.loads(line)
        if (
            r["arena"] == "bimanual"
            and r["steps"] == 1_000_000
            and r["spec"] in LEARNERS
            and r["condition"] in CONDITIONS
        ):
            if r["critic"] != LEARNERS[r["spec"]]:
                raise ValueError(f"{r['spec']} record with critic {r['critic']!r}")
            out.setdefault((r["critic"], r["condition"]), {})[r["seed"]] = r
    return out


def describe(key: tuple[str, str], by_seed: dict[int, dict]) -> str:
    seeds = sorted(by_seed)
    s = [by_seed[k]["success"] for k in seeds]
    ci = mean_ci(s)
    first = by_seed[seeds[0]]
    perplexity = sum(by_seed[k].get("perplexity_eval", 1.0) for k in seeds) / len(seeds)
    return (
        f"{key[0]:5s} {key[1]:7s} n={len(s)} success={[round(x, 3) for x in s]} "
        f"mean={ci.mean:.3f}±{ci.half_width:.3f} iqm={iqm(s):.3f} wall={first['wall_s']} "
        f"steps/s={first.get('throughput_steps_per_s')} eval perplexity={perplexity:.2f} "
        f"code={first['code_version']}"
    )


def show(name: str, c: PairedContrast, holm_p: float | None = None) -> str:
    holm = "" if holm_p is None else f" Holm={holm_p:.4f}"
    return (
        f"{name:28s} {c.mean:+.3f} ± {c.half_width:.3f} p={c.p:.4f}{holm} d_z={c.dz:.2f} "
        f"upper={c.upper:+.3f} improved/worse/tied={c.improved}/{c.worse}/{c.tied}"
    )


def main(extra: list[str]) -> None:
    records = load(Path("results/ledger.jsonl"))
    for path in extra:
        records.update(load(Path(path)))
    for key in sorted(records):
        print(describe(key, records[key]))
    success = {k: [v[s]["success"] for s in sorted(v)] for k, v in records.items()}

    family = {
        f"{c}: mappo - ippo": paired_contrast(success["mappo", c], success["ippo", c])
        for c in CONDITIONS
    }
    adjusted = holm_family({name: c.p for name, c in family.items()})
    for name, c in family.items():
        print(show(name, c, adjusted[name]))

    print("--- outside the family")
    for critic in LEARNERS.values():
        contrast = paired_contrast(success[critic, "vq_k4"], success[critic, "silence"])
        print(show(f"{critic}: vq_k4 - silence", contrast))


if __name__ == "__main__":
    main(sys.argv[1:])
