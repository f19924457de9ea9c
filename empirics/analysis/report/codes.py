"""What the learned codes are: cross-play of independently trained seeds (paper §4.5,
Figure 3) and what the code carries (appendix `app:semantics`), from the cross-play outcomes
under ``results/crossplay/`` and the self-play rollouts under ``results/rollouts/``.

The paper's run comes first; every other run with files on disk follows as a subsection of
its own, never mixed into the paper's numbers.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from empirics.analysis import paper_values
from empirics.analysis.report.document import Block, Heading, Paragraph, Section, Table
from empirics.analysis.report.formatting import interval, number, p_value
from empirics.experiments.specs import ARENA_LABELS, EVAL_SPECS

Run = tuple[str, str, str]


def other_runs(results_root: Path, main: Run) -> list[Run]:
    """Runs (spec, arena, condition) with rollout files on disk besides the paper's ``main``."""
    from empirics.analysis.rollouts import saved_runs

    return [run for run in saved_runs(list(ARENA_LABELS), results_root) if run != main]


def other_run_heading(title: str, run: Run, paper: str) -> list[Block]:
    """The subsection heading of a run that is not a paper configuration."""
    return [
        Heading(f"{title}: {' / '.join(run)}", 3),
        Paragraph(f"Not a paper configuration; the paper {paper} its main-run values."),
    ]


def crossplay_section(results_root: Path, n_boot: int) -> tuple[Section, Any]:
    """The cross-play section and the paper run's outcomes (for figure 3; None without)."""
    from empirics.analysis.rollouts import crossplay_path

    ev = EVAL_SPECS["crossplay"]
    main = (ev.source_spec, ev.arena, ev.condition)
    blocks: list[Block] = [
        Heading(f"Cross-play on the {ARENA_LABELS[ev.arena]} arena (paper §4.5, Figure 3)")
    ]
    body, out, outcomes = crossplay_run(results_root, *main, n_boot)
    blocks += body
    for run in other_runs(results_root, main):
        if not crossplay_path(*run, results_root).exists():
            continue
        blocks += other_run_heading("Cross-play of another run", run, "column repeats")
        body, other, _ = crossplay_run(results_root, *run, n_boot)
        blocks += body
        out.setdefault("other", {})["_".join(run)] = other
    return Section(tuple(blocks), out), outcomes


def crossplay_run(
    results_root: Path, spec: str, arena: str, condition: str, n_boot: int
) -> tuple[list[Block], dict, Any]:
    """The cross-play table and occupancy sentence of one run's files, their numbers and the
    run's outcomes."""
    from empirics.analysis import crossplay
    from empirics.analysis.rollouts import (
        crossplay_path,
        load_crossplay,
        load_selfplay,
        selfplay_dir,
    )

    blocks: list[Block] = []
    outcomes = load_crossplay(crossplay_path(spec, arena, condition, results_root))
    rollouts = load_selfplay(selfplay_dir(spec, arena, condition, results_root))
    out: dict[str, Any] = {}
    if outcomes is None:
        blocks.append(Paragraph("No cross-play records (`results/crossplay/`): nothing to report."))
    else:
        res = crossplay.analyse(outcomes, n_boot=n_boot)
        out["analysis"] = res
        pc = paper_values.CROSSPLAY
        none = res.crossplay["none"]
        rows = [
            ["self-play", interval(res.selfplay.estimate, res.selfplay.low, res.selfplay.high),
             interval(*pc["selfplay"])],
            ["cross-play, no alignment", interval(none.estimate, none.low, none.high),
             interval(*pc["cross_none"])],
            ["gap", interval(res.gap.estimate, res.gap.low, res.gap.high), interval(*pc["gap"])],
        ]  # fmt: skip
        for m in ("global", "per_context", "shuffled"):
            if m in res.recovered:
                r = res.recovered[m]
                rows.append([f"share recovered: {m}", interval(r.estimate, r.low, r.high),
                             interval(*pc[f"recovered_{m}"])])  # fmt: skip
        if res.ghat_minus_global is not None:
            g = res.ghat_minus_global
            rows.append(["per-context − global", interval(g.estimate, g.low, g.high, True),
                         interval(*pc["ghat_minus_global"], sign=True)])  # fmt: skip
            rows.append(["P(per-context − global ≤ 0)", number(g.p_le_zero),
                         number(pc["p_le_zero"])])  # fmt: skip
        rows.append(["gap left standing (95%), at least", number(res.gap_left_at_least),
                     number(pc["gap_left_at_least"])])  # fmt: skip
        blocks.append(
            Paragraph(
                f"{res.n_seeds} seeds, {res.n_pairs} ordered pairs of distinct seeds; "
                "seed-level cluster-bootstrap 95% intervals."
            )
        )
        blocks.append(Table.of(("statistic", "ours", "paper"), rows))
    if rollouts:
        plans = (
            crossplay.plan_alignments(crossplay.estimate_protocols(rollouts))
            if len(rollouts) >= 2
            else None
        )
        occ = crossplay.occupancy(rollouts, plans)
        out["occupancy"] = occ
        blocks.append(
            Paragraph(
                "Context-cell occupancy (mean steps per cell over ordered pairs): "
                f"[{', '.join(f'{v:.1f}' for v in occ.per_pair)}] (paper "
                f"[{', '.join(f'{v:.1f}' for v in paper_values.OCCUPANCY)}]); distinct "
                f"per-cell permutations per pair {number(occ.distinct_perms, 2)} "
                f"(paper {paper_values.CROSSPLAY['distinct_perms_per_pair']})."
            )
        )
    elif outcomes is not None:
        blocks.append(Paragraph("No self-play rollouts: occupancy not reported."))
    return blocks, out, outcomes


def semantics_section(results_root: Path, n_boot: int) -> Section:
    """What the paper run's code carries, then every other run on the paper's semantics
    arena (the candidate meanings are that arena's)."""
    from empirics.analysis.rollouts import load_selfplay, selfplay_dir

    ev = EVAL_SPECS["semantics"]
    main = (ev.source_spec, ev.arena, ev.condition)
    blocks: list[Block] = [
        Heading("What the learned code carries (paper appendix `app:semantics`)")
    ]
    body, out = semantics_run(load_selfplay(selfplay_dir(*main, results_root)), n_boot)
    blocks += body
    for run in other_runs(results_root, main):
        rollouts = load_selfplay(selfplay_dir(*run, results_root))
        if run[1] != ev.arena or not rollouts:
            continue
        blocks += other_run_heading("What another run's code carries", run, "columns repeat")
        body, other = semantics_run(rollouts, n_boot)
        blocks += body
        out.setdefault("other", {})["/".join(run)] = other
    return Section(tuple(blocks), out)


SEMANTICS_HEADER = (
    "candidate",
    "NMI",
    "lift",
    "95% CI (seeds)",
    "95% CI (seeds × episodes)",
    "shuffled-code lift",
    "p (Holm)",
    "paper NMI",
    "paper lift",
    "paper CI",
    "paper p",
)


def semantics_run(rollouts, n_boot: int) -> tuple[list[Block], dict]:
    """The semantics and decoder tables of one run's self-play rollouts, and their numbers."""
    from empirics.analysis import semantics

    if not rollouts:
        missing = "No self-play rollouts (`results/rollouts/`): nothing to report."
        return [Paragraph(missing)], {}
    table = semantics.semantics_table(rollouts, n_boot=n_boot)
    out: dict[str, Any] = {"table": semantics.table_dict(table)}
    rows = []
    for r in table:
        pv = paper_values.SEMANTICS.get(r.candidate)
        paper = (
            [number(pv[0]), number(pv[1], sign=True), f"[{pv[2]:+.3f}, {pv[3]:+.3f}]", pv[4]]
            if pv
            else ["—"] * 4
        )
        rows.append(
            [r.candidate, number(r.nmi), number(r.lift, sign=True),
             f"[{number(r.low, sign=True)}, {number(r.high, sign=True)}]",
             f"[{number(r.low_episodes, sign=True)}, {number(r.high_episodes, sign=True)}]",
             number(r.null_lift, sign=True), p_value(r.p_holm), *paper]
        )  # fmt: skip
    n_eps = int(np.mean([np.unique(r.episode).size for r in rollouts]))
    blocks: list[Block] = [
        Paragraph(
            f"{len(rollouts)} seeds, about {n_eps} episodes each. Lift intervals: bootstrap "
            "over seeds (the paper's kind), and over seeds and the held-out episodes together: "
            "every seed plays the same episodes, so the first interval holds that one draw of "
            "episodes fixed; p: one-sided t-test over seeds of the lift in excess of shuffled "
            "codes (permutation p with fewer than 3 seeds), Holm across candidates. NMI is not "
            "comparable across rows."
        ),
        Table.of(SEMANTICS_HEADER, rows),
    ]
    if len(rollouts) >= 2:
        d = semantics.decoders(rollouts)
        out["decoders"] = d
        pd = paper_values.DECODERS
        blocks.append(
            Table.of(
                ("decoder (code → sector)", "ours", "paper"),
                [
                    ["within seed (held-out episodes)", number(d.within), number(pd["within"])],
                    ["majority-class rate", number(d.majority), number(pd["majority"])],
                    [
                        "across seeds, unaligned",
                        number(d.cross_unaligned),
                        number(pd["cross_unaligned"]),
                    ],
                    [
                        "across seeds, globally aligned",
                        number(d.cross_aligned),
                        number(pd["cross_aligned"]),
                    ],
                ],  # fmt: skip
            )
        )
    return blocks, out
