"""Per-seed successes and paired contrasts of the estimator CPU pilot (bimanual, 1 M steps).

Run from the repository root, optionally naming further ledgers to read beside
`results/ledger.jsonl`:

    .venv/bin/python results/logs/cpu_20261219_estimator_pilot/contrasts.py [LEDGER ...]

The Holm family is the paper's four estimator contrasts (each estimator against silence,
engineered against each estimator); the other contrasts are printed outside it, unadjusted.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from empirics.analysis.pilot_lines import contrast_line, seed_line
from empirics.analysis.stats import PairedContrast, holm_family, paired_contrast

PILOT_SPECS = ("cpu_rate_1M", "cpu_est_1M")  # silence and vq_k4 come from the rate pilot
ESTIMATORS = ("rial", "stdru_b2")


def load(path: Path) -> dict[str, dict[int, dict]]:
    """``{condition: {seed: record}}`` of the pilots' 1 M-step bimanual records in ``path``."""
    out: dict[str, dict[int, dict]] = {}
    for line in path.read_text().splitlines():
        r = json.loads(line)
        if r["arena"] == "bimanual" and r["steps"] == 1_000_000 and r["spec"] in PILOT_SPECS:
            out.setdefault(r["condition"], {})[r["seed"]] = r
    return out


def main(extra: list[str]) -> None:
    records = load(Path("results/ledger.jsonl"))
    for path in extra:
        records.update(load(Path(path)))
    for condition in sorted(records):
        spec = next(iter(records[condition].values()))["spec"]
        print(seed_line(f"{spec:12s} {condition:11s}", records[condition]))
    success = {c: [records[c][k]["success"] for k in sorted(records[c])] for c in records}

    family: dict[str, PairedContrast] = {}
    for e in ESTIMATORS:
        family[f"{e} - silence"] = paired_contrast(success[e], success["silence"])
        family[f"engineered - {e}"] = paired_contrast(success["engineered"], success[e])
    adjusted = holm_family({name: c.p for name, c in family.items()})
    for name, c in family.items():
        print(contrast_line(f"{name:24s}", c, adjusted[name]))

    print("--- outside the family")
    others = [("vq_k4", e) for e in (*ESTIMATORS, "engineered")]
    others += [("engineered", "silence"), ("rial", "stdru_b2")]
    for a, b in others:
        print(contrast_line(f"{a + ' - ' + b:24s}", paired_contrast(success[a], success[b])))


if __name__ == "__main__":
    main(sys.argv[1:])
