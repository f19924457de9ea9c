"""What the ledger holds beyond the tables' numbers: how far each condition has come (the
``n`` reached, the diverged seeds), the records no table uses, and the one-sided upper bound
of every non-significant contrast the other sections computed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from empirics.analysis import stats
from empirics.analysis.report.document import Heading, Paragraph, Section, Table
from empirics.analysis.report.formatting import natural_key, number, p_value, plus_minus
from empirics.analysis.report.seeds import diverged_seeds, nonsignificant
from empirics.experiments.specs import SPECS


def upper_bounds_section(tables: Mapping[str, Any]) -> Section:
    """Every non-significant contrast in ``tables`` (:func:`nonsignificant`) with its bound."""
    rows = [
        [path, str(c["n"]), plus_minus(c["mean"], c["hw"], True), p_value(c["p_holm"]),
         number(c["upper"], sign=True)]
        for path, c in nonsignificant(tables)
    ]  # fmt: skip
    head = Heading("One-sided 95% upper bounds of every non-significant contrast")
    if not rows:
        missing = "No testable contrast is non-significant (or none has data yet)."
        return Section((head, Paragraph(missing)))
    header = ("contrast", "n", "mean", "p (Holm)", "one-sided 95% upper")
    return Section((head, Table.of(header, rows)))


def other_records_section(records) -> Section:
    """Records no table uses (unknown spec, or a step count other than the spec's budget)."""
    groups: dict[tuple, list[float]] = {}
    for r in records:
        spec = SPECS.get(str(r["spec"]))
        if spec is not None and int(r["steps"]) == spec.steps:
            continue
        why = "spec not in the paper's" if spec is None else f"not the {spec.steps:,}-step budget"
        key = (str(r["spec"]), str(r["arena"]), str(r["condition"]), int(r["steps"]), why)
        groups.setdefault(key, []).append(float(r["success"]))
    head = Heading("Records outside the paper's tables")
    if not groups:
        return Section((head, Paragraph("None: every record is used above.")))
    rows = []
    for (spec, arena, cond, steps, why), vals in sorted(
        groups.items(), key=lambda kv: natural_key(kv[0])
    ):
        m = stats.mean_ci(vals)
        rows.append([spec, arena, cond, f"{steps:,}", str(m.n), plus_minus(m.mean, m.half_width),
                     why])  # fmt: skip
    blocks = (
        head,
        Paragraph(
            "Listed so that nothing in the ledger is silently ignored; not used in any table."
        ),  # fmt: skip
        Table.of(
            ("spec", "arena", "condition", "steps", "n", "success", "why not in a table"), rows
        ),  # fmt: skip
    )
    return Section(blocks)


class _RecordKeys:
    """The ledger interface :func:`empirics.experiments.sweep.status_rows` reads, over
    records already in memory."""

    def __init__(self, records) -> None:
        self._records = records

    def keys(self):
        from empirics.experiments.ledger import record_key

        return {record_key(r) for r in self._records}


def seed_list(seeds: Sequence[int]) -> str:
    """``"2 (seeds 3, 7)"``, "—" for none."""
    if not seeds:
        return "—"
    return f"{len(seeds)} (seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, seeds))})"


def progress_section(records) -> Section:
    """Seeds recorded against planned per (spec, arena, condition), and the diverged ones."""
    from empirics.experiments.sweep import status_rows

    diverged = diverged_seeds(records)
    rows = [
        [s, a, c, f"{got}/{want}", seed_list(diverged.get((s, a, c), []))]
        for s, a, c, got, want in status_rows(_RecordKeys(records), list(SPECS))
    ]
    blocks = (
        Heading("The n each condition has reached"),
        Paragraph(
            "A seed counts as diverged when its final parameters are not finite. It stays in "
            "every table with the held-out success its final policy scored (0 when every "
            "episode fails), because leaving it out would bias the means up."
        ),
        Table.of(("spec", "arena", "condition", "seeds recorded / planned", "diverged"), rows),
    )
    return Section(blocks)
