"""Per-seed successes and paired contrasts of the MAPPO CPU pilot (bimanual, 1 M steps).

Run from the repository root, optionally naming further ledgers to read beside
`results/ledger.jsonl`:

    .venv/bin/python results/logs/cpu_20261219_mappo_pilot/contrasts.py [LEDGER ...]

Each condition trained with the centralised critic (`cpu_mappo_1M`) is paired by seed with
the same condition trained with independent critics: silence and `vq_k4` from the rate pilot
(`cpu_rate_1M`), engineered from the estimator pilot (`cpu_est_1M`). The first Holm family is
the two MAPPO-minus-IPPO contrasts (declared before the engineered runs existed, so it is kept
as it was); the second is the paper's appendix contrast, engineered minus learned (`vq_k4`),
once per critic. The within-learner matched-rate contrasts (`vq_k4` minus silence) are printed
outside both, unadjusted.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from empirics.analysis.pilot_lines import contrast_line, seed_line
from empirics.analysis.stats import holm_family, paired_contrast

# (spec, condition) -> the critic it trained with
SOURCES = {
    ("cpu_rate_1M", "vq_k4"): "ippo",
    ("cpu_rate_1M", "silence"): "ippo",
    ("cpu_est_1M", "engineered"): "ippo",
    ("cpu_mappo_1M", "vq_k4"): "mappo",
    ("cpu_mappo_1M", "silence"): "mappo",
    ("cpu_mappo_1M", "engineered"): "mappo",
}
CONDITIONS = ("vq_k4", "silence")
CRITICS = ("ippo", "mappo")


def load(path: Path) -> dict[tuple[str, str], dict[int, dict]]:
    """``{(critic, condition): {seed: record}}`` of the three pilots' records in ``path``."""
    out: dict[tuple[str, str], dict[int, dict]] = {}
    for line in path.read_text().splitlines():
        r = json.loads(line)
        critic = SOURCES.get((r["spec"], r["condition"]))
        if r["arena"] == "bimanual" and r["steps"] == 1_000_000 and critic is not None:
            if r["critic"] != critic:
                raise ValueError(f"{r['spec']} record with critic {r['critic']!r}")
            out.setdefault((r["critic"], r["condition"]), {})[r["seed"]] = r
    return out


def main(extra: list[str]) -> None:
    records = load(Path("results/ledger.jsonl"))
    for path in extra:
        records.update(load(Path(path)))
    for key in sorted(records):
        print(seed_line(f"{key[0]:5s} {key[1]:7s}", records[key]))
    success = {k: [v[s]["success"] for s in sorted(v)] for k, v in records.items()}

    family = {
        f"{c}: mappo - ippo": paired_contrast(success["mappo", c], success["ippo", c])
        for c in CONDITIONS
    }
    adjusted = holm_family({name: c.p for name, c in family.items()})
    for name, c in family.items():
        print(contrast_line(f"{name:28s}", c, adjusted[name]))

    print("--- the paper's appendix family: engineered minus learned")
    gap = {
        f"{critic}: engineered - vq_k4": paired_contrast(
            success[critic, "engineered"], success[critic, "vq_k4"]
        )
        for critic in CRITICS
    }
    gap_adjusted = holm_family({name: c.p for name, c in gap.items()})
    for name, c in gap.items():
        print(contrast_line(f"{name:28s}", c, gap_adjusted[name]))

    print("--- outside the families")
    for critic in CRITICS:
        contrast = paired_contrast(success[critic, "vq_k4"], success[critic, "silence"])
        print(contrast_line(f"{critic + ': vq_k4 - silence':28s}", contrast))


if __name__ == "__main__":
    main(sys.argv[1:])
