"""The README's "results at a glance": a few headline rows computed from the ledger.

``ratebound report`` writes the block between :data:`BEGIN` and :data:`END` in ``README.md``, so
the front page can never disagree with ``results/ledger.jsonl``; a test checks that the committed
README holds exactly what :func:`readme_block` computes. One row per arena of the main
experiment, then one for the earlier construction of the partial arena (its records stay in
the ledger; it is not the paper's arena), one column per condition: held-out success, the mean
over seeds with its 95% t-interval half-width and the number of seeds ``n``, read at the main
budget as the report reads it (:func:`empirics.analysis.report.seed_values`). The last column
is the matched-rate contrast, engineered minus ``vq_k4`` (2 bits each), paired by seed. Tests,
Holm adjustment and the paper's values beside ours are in ``results/REPORT.md``.

>>> block = readme_block([])
>>> block.splitlines()[0] == BEGIN and block.splitlines()[-1] == END
True
>>> replace_block(f"intro\\n{BEGIN}\\nold\\n{END}\\nrest\\n", block).count("no records")
20
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from empirics.analysis import stats
from empirics.atomic import write_text_atomic
from empirics.experiments.specs import ARENA_LABELS, LEGACY_PARTIAL, SPECS

__all__ = [
    "BEGIN",
    "CONDITIONS",
    "END",
    "Cell",
    "HeadlineRow",
    "headline_rows",
    "readme_block",
    "render_block",
    "replace_block",
    "update_readme",
]

BEGIN = "<!-- results:begin (written by `ratebound report` from the ledger; do not edit) -->"
END = "<!-- results:end -->"

#: the main experiment's conditions, in the paper's column order
CONDITIONS: tuple[str, ...] = ("oracle", "engineered", "vq_k4", "silence")


@dataclasses.dataclass(frozen=True)
class Cell:
    """A mean over ``n`` seeds with its 95% t-interval half-width (NaN below two seeds)."""

    mean: float
    half_width: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> Cell:
        if not values:
            return cls(math.nan, math.nan, 0)
        ci = stats.mean_ci(values)
        return cls(ci.mean, ci.half_width, ci.n)

    def render(self, signed: bool = False) -> str:
        if self.n == 0:
            return "no records"
        mean = f"{self.mean:+.3f}" if signed else f"{self.mean:.3f}"
        spread = "" if math.isnan(self.half_width) else f" ± {self.half_width:.3f}"
        return f"{mean}{spread} (n {self.n})"


@dataclasses.dataclass(frozen=True)
class HeadlineRow:
    """One arena: a :class:`Cell` per condition of :data:`CONDITIONS`, and the paired contrast
    engineered minus ``vq_k4``."""

    arena: str
    label: str
    cells: tuple[Cell, ...]
    matched_rate: Cell


def headline_rows(records: Sequence[Mapping[str, Any]]) -> list[HeadlineRow]:
    """The headline rows of ``records`` (ledger records), one per main-experiment arena and,
    last, the earlier construction of the partial arena."""
    from empirics.analysis.report import EARLIER_LABEL, seed_values

    labels = {**ARENA_LABELS, LEGACY_PARTIAL: f"partial, {EARLIER_LABEL}"}
    rows = []
    for arena in (*SPECS["main"].arenas, LEGACY_PARTIAL):
        per = {c: seed_values(records, "main", arena, c) for c in CONDITIONS}
        eng, vq = per["engineered"], per["vq_k4"]
        paired = [eng[s] - vq[s] for s in sorted(set(eng) & set(vq))]
        cells = tuple(Cell.of([per[c][s] for s in sorted(per[c])]) for c in CONDITIONS)
        rows.append(HeadlineRow(arena, labels.get(arena, arena), cells, Cell.of(paired)))
    return rows


def render_block(rows: Sequence[HeadlineRow]) -> str:
    """The markdown block, markers included, ending in a newline."""
    head = ["arena", *CONDITIONS, "engineered − vq_k4"]
    lines = [
        BEGIN,
        "| " + " | ".join(head) + " |",
        "| " + " | ".join("---" for _ in head) + " |",
    ]
    for row in rows:
        cells = [c.render() for c in row.cells] + [row.matched_rate.render(signed=True)]
        lines.append("| " + " | ".join([row.label, *cells]) + " |")
    steps = SPECS["main"].steps
    lines += [
        "",
        f"Held-out success at {steps / 1e6:g} M steps per seed: mean ± 95% t-interval "
        "half-width over seeds (n seeds); the last column pairs the two 2-bit codes by seed.",
        END,
    ]
    return "\n".join(lines) + "\n"


def readme_block(records: Sequence[Mapping[str, Any]]) -> str:
    """:func:`render_block` of :func:`headline_rows`: what ``ratebound report`` writes."""
    return render_block(headline_rows(records))


def replace_block(text: str, block: str) -> str:
    """``text`` with everything from its :data:`BEGIN` line to its :data:`END` line replaced by
    ``block``; ValueError unless each marker starts exactly one line, BEGIN first."""
    lines = text.splitlines(keepends=True)
    begins = [i for i, ln in enumerate(lines) if ln.startswith(BEGIN)]
    ends = [i for i, ln in enumerate(lines) if ln.startswith(END)]
    if len(begins) != 1 or len(ends) != 1 or ends[0] < begins[0]:
        raise ValueError(
            f"expected one {BEGIN!r} line followed by one {END!r} line, found "
            f"{len(begins)} and {len(ends)}"
        )
    return "".join(lines[: begins[0]]) + block + "".join(lines[ends[0] + 1 :])


def update_readme(path: str | os.PathLike[str], records: Sequence[Mapping[str, Any]]) -> bool:
    """Rewrite the block of the README at ``path`` from ``records``; returns whether the file
    changed. ValueError when its markers are missing or out of order."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    new = replace_block(text, readme_block(records))
    if new == text:
        return False
    write_text_atomic(path, new)
    return True
