"""Sections that vary the learner or the channel on one arena: the published baselines
(paper Table 3), the stronger estimators (§4.2), MAPPO (appendix `app:learner`), the rate
sweep (rates of Table 1) and the open-channel condition (never run in the paper).

Holm families: the baselines against ``vq_k4`` and, separately, against silence; the four
contrasts of the estimator follow-up; the MAPPO contrasts; the rate sweep; the open-channel
contrasts within each arena.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from empirics.analysis import paper_values
from empirics.analysis.report.comparisons import compare, condition_rows
from empirics.analysis.report.document import Heading, Paragraph, Section, Table
from empirics.analysis.report.formatting import (
    EARLIER_LABEL,
    arena_label,
    contrast_cell,
    p_value,
    paper_plus_minus,
    plus_minus,
    success_with_n,
)
from empirics.analysis.report.main_table import matched_path
from empirics.analysis.report.seeds import (
    contrast,
    contrast_dict,
    holm_pairs,
    seed_values,
    summary,
)
from empirics.experiments.specs import LEGACY_PARTIAL, SPECS


def against_silence_and_engineered(records, spec: str, arena: str, conditions, n_boot: int):
    """Each condition against silence and the engineered sender against it, the whole set
    one Holm family ``contrasts`` (keys ``<c>-silence`` and ``engineered-<c>``)."""
    eng = seed_values(records, spec, arena, "engineered")
    sil = seed_values(records, spec, arena, "silence")
    vals = {c: seed_values(records, spec, arena, c) for c in conditions}
    family = {}
    for c in conditions:
        family[f"{c}-silence"] = (vals[c], sil)
        family[f"engineered-{c}"] = (eng, vals[c])
    return compare(vals, {"contrasts": family}, n_boot)


def baselines_section(records, n_boot: int) -> Section:
    """The published learners on the uncoupled arena, paired with our ``vq_k4``."""
    spec = SPECS["baselines"]
    arena = spec.arenas[0]
    order = ("vq_k4",) + spec.conditions
    vals = {c: seed_values(records, "baselines", arena, c) for c in order}
    silence = seed_values(records, "baselines", arena, "silence")
    comparison = compare(
        vals,
        {
            "vs_ours": {c: (vals[c], vals["vq_k4"]) for c in spec.conditions},
            "vs_silence": {c: (vals[c], silence) for c in order},
        },
        n_boot,
    )
    vs, vs_sil = comparison.families["vs_ours"], comparison.families["vs_silence"]

    def paper(c: str) -> list[str]:
        pv = paper_values.BASELINES[c]
        paper_vs = "—" if pv["vs"] is None else f"{paper_plus_minus(pv['vs'], True)} ({pv['p']})"
        return [paper_plus_minus((pv["mean"], pv["hw"])), paper_vs]

    rows = condition_rows(
        order,
        comparison.summary,
        lead=lambda c: [paper_values.BASELINES[c]["label"], c],
        ours=lambda c: [
            contrast_cell(vs.get(c, {})),
            "—" if vs_sil[c].get("n", 0) == 0 else p_value(vs_sil[c]["p_holm"]),
        ],
        n_ours=2,
        paper=paper,
    )
    header = ("method", "condition", "n", "success", "vs ours (p, Holm)", "vs silence p (Holm)",
              "paper success", "paper vs ours (p)")  # fmt: skip
    blocks = (
        Heading("Published learners on the uncoupled arena (paper Table 3, `tab:baselines`)"),
        Paragraph(
            "Paired on seeds with our `vq_k4` (the main table's seeds), Holm-corrected across "
            "the table; the vs-silence column is Holm-corrected across its own family."
        ),
        Table.of(header, rows),
    )
    return Section(blocks, comparison.tables())


def estimator_section(records, n_boot: int, arena: str | None = None) -> Section:
    """The stronger estimators against silence and the engineered sender (one family)."""
    spec = SPECS["estimator"]
    arena = arena or spec.arenas[0]
    comparison = against_silence_and_engineered(records, "estimator", arena, spec.conditions,
                                                n_boot)  # fmt: skip
    h = comparison.families["contrasts"]

    def paper(c: str) -> list[str]:
        pv = paper_values.ESTIMATOR[c]
        return [
            paper_plus_minus((pv["mean"], pv["hw"])),
            f"{paper_plus_minus(pv['vs_silence'], True)} ({pv['p_silence']})",
            f"{paper_plus_minus(pv['engineered_minus'], True)} ({pv['p_engineered']})",
        ]

    rows = condition_rows(
        spec.conditions,
        comparison.summary,
        lead=lambda c: [c],
        ours=lambda c: [contrast_cell(h[f"{c}-silence"]), contrast_cell(h[f"engineered-{c}"])],
        n_ours=2,
        paper=paper,
    )
    header = ("condition", "n", "success", "vs silence (p)", "engineered − it (p)",
              "paper success", "paper vs silence", "paper engineered − it")  # fmt: skip
    blocks = (
        Heading("Stronger estimators on the partially coupled arena (paper §4.2)"),
        Paragraph(
            "Against the main table's silent and engineered seeds; the four contrasts are one "
            "Holm family."
        ),
        Table.of(header, rows),
    )
    return Section(blocks, comparison.tables())


def mean_and_p(c: Mapping[str, Any]) -> list[str]:
    """The mean ± half-width and the Holm p of a contrast dict, two cells ("—" without
    paired seeds)."""
    if c["n"] == 0:
        return ["—", "—"]
    return [plus_minus(c["mean"], c["hw"], True), p_value(c["p_holm"])]


def mappo_section(records, n_boot: int, arena: str | None = None) -> Section:
    """MAPPO's learned code beside IPPO's (the main table's), each against the engineered
    sender; the MAPPO contrasts are one Holm family."""
    arena = arena or SPECS["mappo"].arenas[0]
    learned = seed_values(records, "mappo", arena, "vq_k4")
    eng = seed_values(records, "mappo", arena, "engineered")
    sil = seed_values(records, "mappo", arena, "silence")
    comparison = compare(
        {"mappo": learned},
        {"contrasts": {"engineered-learned": (eng, learned), "learned-silence": (learned, sil)}},
        n_boot,
    )
    h = comparison.families["contrasts"]
    ippo_learned = seed_values(records, "main", arena, "vq_k4")
    ippo_eng = seed_values(records, "main", arena, "engineered")
    ippo = {**contrast_dict(contrast(ippo_eng, ippo_learned)), "same_as": matched_path(arena)}
    out = {
        "learned": comparison.summary["mappo"],
        "contrasts": h,
        "ippo": ippo,
        "ippo_learned": summary(ippo_learned, n_boot),
    }
    versus = {"ippo": ippo, "mappo": h["engineered-learned"]}
    names = {"ippo": "IPPO (main)", "mappo": "MAPPO (centralised critic)"}

    def paper(key: str) -> list[str]:
        pv = paper_values.MAPPO[key]
        return [str(pv["n"]), paper_plus_minus(pv["learned"]),
                paper_plus_minus(pv["engineered_minus"], True)]  # fmt: skip

    rows = condition_rows(
        ("ippo", "mappo"),
        {"ippo": out["ippo_learned"], "mappo": out["learned"]},
        lead=lambda key: [names[key]],
        ours=lambda key: mean_and_p(versus[key]),
        n_ours=2,
        paper=paper,
    )
    header = ("critic", "n", "learned", "engineered − learned", "p", "paper n", "paper learned",
              "paper engineered − learned")  # fmt: skip
    blocks = (
        Heading("A different learner: MAPPO (paper appendix `app:learner`)"),
        Table.of(header, rows),
    )
    return Section(blocks, out)


#: the codebook sizes of the rate sweep, in the table's order
RATE_SWEEP_CONDITIONS = ("vq_k2", "vq_k4", "vq_k8", "vq_k16")


def rate_sweep_section(
    records, n_boot: int, bits: Mapping[str, float | None], arena: str | None = None
) -> Section:
    """Codebooks of 2 to 16 symbols against silence and the engineered sender (one family),
    with each channel's bits per decision (``bits``, :func:`channel_rates`) beside the
    paper's."""
    arena = arena or SPECS["rate_sweep"].arenas[0]
    comparison = against_silence_and_engineered(records, "rate_sweep", arena,
                                                RATE_SWEEP_CONDITIONS, n_boot)  # fmt: skip
    h = comparison.families["contrasts"]

    def lead(c: str) -> list[str]:
        rate = bits.get(c)
        return [c, "—" if rate is None else f"{rate:.3f}", f"{paper_values.RATES[c]:.3f}"]

    rows = condition_rows(
        RATE_SWEEP_CONDITIONS,
        comparison.summary,
        lead=lead,
        ours=lambda c: [contrast_cell(h[f"{c}-silence"]), contrast_cell(h[f"engineered-{c}"])],
        n_ours=2,
    )
    header = ("condition", "bits (ours)", "bits (paper)", "n", "success", "vs silence (p)",
              "engineered − it (p)")  # fmt: skip
    blocks = (
        Heading("Rate sweep on the partially coupled arena (rates of paper Table 1)"),
        Paragraph(
            "The paper lists these rates but reports no success for them; there is no paper "
            "column for success. Bits (ours) come from the channel registry's configuration."
        ),
        Table.of(header, rows),
    )
    return Section(blocks, comparison.tables())


def channel_rates() -> dict[str, float | None]:
    """``{condition: bits}`` from the channel registry (imports JAX).

    A registry that cannot be imported or read is an error, never an empty table: the
    rate-sweep column would silently read "—". Ask for no rates instead (``rates=None`` to
    :func:`~empirics.analysis.report.build_report`, ``ratebound report --no-channel-rates``).
    """
    from empirics.channels.registry import rate_table

    return {k: v["bits"] for k, v in rate_table().items()}


def open_channel_section(records, n_boot: int) -> Section:
    """Each condition with ``partner_blind`` off against the same condition blind (spec
    ``main``), Holm within each arena, the earlier construction paired on its own seeds."""
    spec = SPECS["open_channel"]
    out = {}
    rows = []
    for arena in (*spec.arenas, LEGACY_PARTIAL):
        blind = {c: seed_values(records, "main", arena, c) for c in spec.conditions}
        opened = {c: seed_values(records, "open_channel", arena, c) for c in spec.conditions}
        summaries = {c: (summary(blind[c], n_boot), summary(opened[c], n_boot))
                     for c in spec.conditions}  # fmt: skip
        h = holm_pairs({c: (opened[c], blind[c]) for c in spec.conditions})
        out[arena] = {"summary": summaries, "open_minus_blind": h}
        for c in spec.conditions:
            b, o = summaries[c]
            rows.append([arena_label(arena), c, success_with_n(b), success_with_n(o),
                         contrast_cell(h[c]), "unmeasured"])  # fmt: skip
    blocks = (
        Heading("The open-channel condition (`partner_blind` off; the paper never ran it)"),
        Paragraph(
            f"Holm within each arena. The rows of the {EARLIER_LABEL} (arena "
            f"`{LEGACY_PARTIAL}`) pair its own blind and open seeds only."
        ),
        Table.of(
            ("arena", "condition", "blind (main)", "open", "open − blind (p, Holm)", "paper"), rows
        ),  # fmt: skip
    )
    return Section(blocks, out)
