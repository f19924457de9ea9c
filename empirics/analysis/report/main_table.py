"""The main table (paper Table 2): success of every condition against silence on each paper
arena, the matched-rate contrast engineered minus ``vq_k4`` across arenas, and what the null
excludes; the same conditions on the earlier construction of the partial arena beside them.

Holm families: the three contrasts against silence within each arena; the matched-rate
contrast across the paper's arenas. The earlier construction's seeds enter none of them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from empirics.analysis import paper_values
from empirics.analysis.report.comparisons import compare, condition_rows
from empirics.analysis.report.document import Heading, Paragraph, Section, Table
from empirics.analysis.report.formatting import (
    EARLIER_LABEL,
    arena_label,
    holm_p,
    interval,
    number,
    p_value,
    paper_plus_minus,
    plus_minus,
    upper_note,
)
from empirics.analysis.report.seeds import contrast, contrast_dict, holm, seed_values
from empirics.experiments.specs import LEGACY_PARTIAL, PARTIAL, SPECS

MAIN_HEADER = ("arena", "condition", "n", "success", "IQM [95% CI]", "vs silence", "p (Holm)")
PAPER_HEADER = ("paper success", "paper IQM", "paper vs silence", "paper p")
MATCHED_HEADER = (
    "arena",
    "n paired",
    "engineered − vq_k4",
    "p (Holm across arenas)",
    "d_z",
    "one-sided 95% upper (if n.s.)",
)


def paper_main(arena: str, condition: str) -> Mapping[str, Any]:
    """The paper's main-table values for the regime ``arena`` builds ({} for none)."""
    regime = paper_values.regime(arena)
    return {} if regime is None else paper_values.MAIN.get((regime, condition), {})


def matched_path(arena: str) -> str:
    """Where in the report's tables the main table's matched-rate contrast of ``arena`` is."""
    return "main/earlier/matched" if arena == LEGACY_PARTIAL else f"main/matched/{arena}"


def main_arena(records, arena: str, n_boot: int, paper: bool) -> dict[str, Any]:
    """One arena of the main table: summaries, contrasts against silence (one Holm family),
    the unadjusted matched-rate contrast, the null bound and the table rows (with the paper's
    columns when ``paper``)."""
    conditions = SPECS["main"].conditions
    vals = {c: seed_values(records, "main", arena, c) for c in conditions}
    against = {c: (vals[c], vals["silence"]) for c in conditions if c != "silence"}
    comparison = compare(vals, {"vs_silence": against}, n_boot)
    vs = comparison.families["vs_silence"]

    def ours(c: str) -> list[str]:
        s, v = comparison.summary[c], vs.get(c, {})
        if c == "silence":
            return [interval(*s["iqm"]), "reference", ""]
        vs_cell = plus_minus(v.get("mean", math.nan), v.get("hw", math.nan), True)
        return [interval(*s["iqm"]), vs_cell, holm_p(v)]

    def paper_cells(c: str) -> list[str]:
        if not paper:
            return []
        pv = paper_main(arena, c)
        return [
            paper_plus_minus((pv["mean"], pv["hw"])) if pv else "—",
            interval(*pv["iqm"]) if pv else "—",
            "reference" if c == "silence" else paper_plus_minus(pv.get("vs"), True),
            "" if c == "silence" else (pv.get("p") or "—"),
        ]

    rows = condition_rows(
        conditions,
        comparison.summary,
        lead=lambda c: [arena_label(arena), c],
        ours=ours,
        n_ours=3,
        paper=paper_cells,
    )
    out: dict[str, Any] = {
        "summary": {(arena, c): comparison.summary[c] for c in conditions},
        "vs_silence": {(arena, c): vs[c] for c in conditions if c != "silence"},
        "rows": rows,
        "null_bound": None,
        "matched": contrast(vals["engineered"], vals["vq_k4"]),
    }
    nb, eng = vs.get("vq_k4", {}), vs.get("engineered", {})
    if nb.get("n", 0) >= 2:
        out["null_bound"] = {
            "vq_k4_upper": nb["upper"],
            "vq_k4_p_holm": nb["p_holm"],
            "engineered_vs_silence": eng.get("mean", math.nan),
        }
    return out


def matched_cells(c: Mapping[str, Any]) -> list[str]:
    """n, mean ± half-width, p, d_z and one-sided upper bound of a matched-rate contrast."""
    if c.get("n", 0) == 0:
        return ["0", "no paired seeds", "—", "—", "—"]
    p = "no test (zero variance)" if not np.isfinite(c["p"]) else p_value(c["p_holm"])
    return [str(c["n"]), plus_minus(c["mean"], c["hw"], True), p, number(c["dz"], 2),
            upper_note(c)]  # fmt: skip


def null_sentence(null_bound: Mapping[str, Any] | None, where: str, paper: bool) -> str:
    """What the null excludes on one arena: ``vq_k4``'s one-sided upper bound over silence
    beside the engineered sender's advantage (with the paper's values when ``paper``)."""
    if not null_bound:
        return f"No paired `vq_k4`/silence records on {where} yet."

    def ref(key: str) -> str:
        return f" (paper {paper_values.NULL_BOUND[key]:+.3f})" if paper else ""

    return (
        f"On {where} the one-sided 95% upper bound of `vq_k4` over silence (Holm p "
        f"{p_value(null_bound['vq_k4_p_holm'])}) is "
        f"{number(null_bound['vq_k4_upper'], sign=True)}"
        f"{ref('vq_k4_upper')}; the engineered sender's advantage over silence on the same "
        f"arena is {number(null_bound['engineered_vs_silence'], sign=True)}"
        f"{ref('engineered_vs_silence')}."
    )


def main_section(records, n_boot: int) -> Section:
    """The main table on the paper's arenas (``SPECS["main"].arenas``) beside the paper's
    values, and, in a table of its own, the same conditions on the earlier construction of
    the partial arena. The earlier construction's seeds enter none of the paper arenas'
    statistics: not their rows, not the Holm family of the matched-rate contrast across
    arenas, not the null bound; its tables are under ``tables["earlier"]``."""
    spec = SPECS["main"]
    out: dict[str, Any] = {"summary": {}, "vs_silence": {}, "matched": {}, "null_bound": {}}
    rows = []
    matched = {}
    for arena in spec.arenas:
        a = main_arena(records, arena, n_boot, paper=True)
        out["summary"].update(a["summary"])
        out["vs_silence"].update(a["vs_silence"])
        rows += a["rows"]
        matched[arena] = a["matched"]
        if a["null_bound"] is not None:
            out["null_bound"][arena] = a["null_bound"]
    out["matched"] = holm(matched)
    old = main_arena(records, LEGACY_PARTIAL, n_boot, paper=False)
    out["earlier"] = {
        "summary": old["summary"],
        "vs_silence": old["vs_silence"],
        "matched": contrast_dict(old["matched"]),
        "null_bound": old["null_bound"],
    }
    mrows = []
    for arena in spec.arenas:
        pv = paper_values.MATCHED_RATE.get(paper_values.regime(arena) or "", {})
        paper = (
            [
                paper_plus_minus((pv["mean"], pv["hw"]), True),
                pv["p"] or "no test",
                "—" if pv["dz"] is None else f"{pv['dz']:.2f}",
            ]
            if pv
            else ["—"] * 3
        )
        mrows.append([arena_label(arena)] + matched_cells(out["matched"][arena]) + paper)
    earlier = matched_cells(out["earlier"]["matched"])
    mrows.append(
        [arena_label(LEGACY_PARTIAL)]
        + earlier[:2]
        + ["not in the family: " + p_value(out["earlier"]["matched"].get("p"))]
        + earlier[3:]
        + ["—"] * 3
    )
    blocks = (
        Heading("Success against silence (paper Table 2, `tab:main`)"),
        Paragraph(
            "Mean ± 95% t half-width; IQM with a seed-bootstrap 95% interval; paired contrast "
            "against silence on the seeds both conditions reached, Holm-corrected within each "
            f"arena. The partial row is arena `{PARTIAL}` (non-backdrivable arms: the contact "
            "does not disclose the target, as the paper specifies); the paper's partial values "
            "stand beside it."
        ),
        Table.of(MAIN_HEADER + PAPER_HEADER, rows),
        Heading(f"The same conditions on the {EARLIER_LABEL}", 3),
        Paragraph(
            f"Arena `{LEGACY_PARTIAL}`, spec `main`: the partial arena as first built, whose "
            "arms the bar backdrives so that a receiver following its own hand finds the "
            "target without a channel (see the Disclosure section). Its seeds are reported "
            "here only and enter none of the statistics of the paper's arenas above; the paper "
            "has no values for it."
        ),
        Table.of(MAIN_HEADER, old["rows"]),
        Heading("The matched-rate contrast: engineered minus `vq_k4` (2 bits each)", 3),
        Table.of(MATCHED_HEADER + ("paper", "paper p", "paper d_z"), mrows),
        Paragraph(
            "The last row is the earlier construction's contrast with its unadjusted p; it is "
            "not one of the Holm family across the paper's arenas."
        ),
        Heading("What the null excludes", 3),
        Paragraph(
            null_sentence(out["null_bound"].get(PARTIAL), "the partially coupled arena", True)
        ),  # fmt: skip
        Paragraph(null_sentence(out["earlier"]["null_bound"], f"the {EARLIER_LABEL}", False)),
    )
    return Section(blocks, out)
