"""The skeleton of a section that compares conditions: summarise each condition's seeds, test
paired contrasts in Holm families, and write one table row per condition.

The baselines, estimator, rate-sweep, MAPPO and main tables are all this: they differ only in
which conditions they read, which contrasts form a family and which cells stand beside a
condition's ``n`` and success.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from empirics.analysis.report.formatting import plus_minus
from empirics.analysis.report.seeds import SeedValues, has_no_records, holm_pairs, summary


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Each condition's summary and each family's Holm-adjusted contrast dicts."""

    summary: Mapping[str, dict[str, Any]]
    families: Mapping[str, dict[str, dict[str, Any]]]

    def tables(self) -> dict[str, Any]:
        """``{"summary": ..., <family>: ...}``, as :attr:`Report.tables` holds it."""
        return {"summary": dict(self.summary), **self.families}


def compare(
    values: Mapping[str, SeedValues],
    families: Mapping[str, Mapping[str, tuple[SeedValues, SeedValues]]],
    n_boot: int,
) -> Comparison:
    """Summaries of ``values`` (``{condition: seed values}``) and, per family
    ``{name: {contrast: (a, b)}}``, the paired contrasts ``a - b`` Holm-adjusted together."""
    return Comparison(
        {c: summary(v, n_boot) for c, v in values.items()},
        {name: holm_pairs(pairs) for name, pairs in families.items()},
    )


Cells = Callable[[str], Sequence[str]]


def condition_rows(
    conditions: Sequence[str],
    summaries: Mapping[str, Mapping[str, Any]],
    *,
    lead: Cells,
    ours: Cells,
    n_ours: int,
    paper: Cells = lambda c: (),
) -> list[list[str]]:
    """One row per condition: ``lead(c)``, its ``n`` and success (mean ± half-width), the
    ``n_ours`` cells of ``ours(c)``, then ``paper(c)``. A condition without records reads
    "no records" and "—" in place of its own cells, never a number."""
    rows = []
    for c in conditions:
        s = summaries[c]
        if has_no_records(s):
            own = ["0", "no records"] + ["—"] * n_ours
        else:
            own = [str(s["n"]), plus_minus(s["mean"], s["hw"]), *ours(c)]
        rows.append([*lead(c), *own, *paper(c)])
    return rows
