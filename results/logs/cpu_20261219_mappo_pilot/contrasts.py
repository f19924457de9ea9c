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

from empirics.analysis.pilot_lines import contrast_line, seed_line
from empirics.analysis.stats import holm_family, paired_contrast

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

    print("--- outside the family")
    for critic in LEARNERS.values():
        contrast = paired_contrast(success[critic, "vq_k4"], success[critic, "silence"])
        print(contrast_line(f"{critic + ': vq_k4 - silence':28s}", contrast))


if __name__ == "__main__":
    main(sys.argv[1:])
