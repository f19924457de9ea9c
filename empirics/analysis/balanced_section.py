r"""The report section of issue 46: T3's empirical leg on ``uav_ugv_balanced``.

:func:`balanced_section` builds the section from what is committed, and says "no records
yet" for each part that has none:

1. the arena before learning (``results/balanced_arena.json``, written by
   :mod:`empirics.arenas.balanced_properties`): the informed team, the scripted floor and
   the occupancy of the informed team's episodes per context cell;
2. the exact prediction (``results/balanced_t3.json``, written by
   ``python -m enumerate.family_balanced``): optimal protocols, their Ĝ- and G-orbits;
3. training (the ledger, spec ``balanced``): success per condition (mean ± 95% t
   half-width over seeds), ``vq_k4`` minus silence paired by seed, beside the uncoupled
   arena's ``main`` records;
4. cross-play of ``balanced``/``uav_ugv_balanced``/``vq_k4`` (``results/crossplay/``,
   ``results/rollouts/``; :mod:`empirics.analysis.crossplay`): self-play, cross-play per
   map, the shares recovered and the Ĝ − G contrast with :math:`P(\le 0)`, seed-level
   cluster bootstrap, beside the paper's numbers; the occupancy per cell (steps and shares)
   beside the paper's; the number of distinct per-cell permutations per pair;
5. which frame each seed's code names: the lift (:func:`empirics.analysis.semantics.lift`)
   of the code on the world sector :math:`x` and on the body sector
   :math:`(x - c) \bmod 4`, and the semantics table of the variant.

Whichever way Ĝ − G comes out, the section states it as the test of T3's empirical leg
that the paper could not run.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from empirics.analysis import paper_values, stats
from empirics.analysis.report.document import markdown_table
from empirics.analysis.report.formatting import interval, number
from empirics.analysis.report.seeds import seed_values

__all__ = ["ARENA", "CONDITION", "SPEC", "balanced_section", "frame_lifts"]

SPEC = "balanced"
ARENA = "uav_ugv_balanced"
CONDITION = "vq_k4"
#: the uncoupled arena's references, from the paper's main table
REFERENCE = ("main", "uav_ugv")

_REPO = Path(__file__).resolve().parents[2]


def _load_json(path: Path) -> dict | None:
    return json.loads(path.read_text()) if path.exists() else None


# --------------------------------------------------------------------------- parts
def _arena_part(root: Path) -> list[str]:
    doc = _load_json(root / "balanced_arena.json")
    lines = ["### The arena before learning", ""]
    if doc is None:
        return lines + ["No measurement yet (`results/balanced_arena.json`).", ""]
    inf, flo = doc["informed"], doc["floor"]
    occ = inf["occupancy"]
    lines.append(
        f"Scripted teams over {doc['episodes']} episodes (code {doc['code_version']}): "
        f"informed {interval(inf['success'], *inf['ci95'])}, no-channel floor "
        f"{interval(flo['success'], *flo['ci95'])} "
        f"(geometric expectation {number(flo['expected'])}). "
        "Steps of the informed team's episodes per context cell: "
        f"[{', '.join(str(v) for v in occ['steps'])}], shares "
        f"[{', '.join(number(v) for v in occ['share'])}]; every cell holds at least "
        f"{number(occ['min_episode_share'])} of every episode's steps."
    )
    return lines + [""]


def _prediction_part(root: Path) -> list[str]:
    doc = _load_json(root / "balanced_t3.json")
    lines = ["### The exact prediction (`enumerate.family_balanced`)", ""]
    if doc is None:
        return lines + ["Not computed yet (`python -m enumerate.family_balanced`).", ""]
    rows = [
        [
            r["payoff"],
            str(r["n_messages"]),
            r["value"],
            str(r["n_optimal"]),
            str(r["orbits_ghat"]),
            str(r["orbits_g"]),
            "yes" if r["one_ghat_many_g"] else "no",
        ]
        for r in doc["rows"]
    ]
    lines += markdown_table(
        ["payoff", "K", "V*", "optimal protocols", "Ĝ-orbits", "G-orbits", "one Ĝ, many G"],
        rows,
    )
    return lines + [
        "The learners maximise the reward, whose step cost breaks success's ties "
        "(`success_then_time`): at 2 bits T3 predicts one Ĝ-orbit and many G-orbits, so "
        "per-context alignment should recover what global alignment cannot.",
        "",
    ]


def _training_part(records) -> tuple[list[str], dict]:
    from empirics.experiments.specs import SPECS

    lines = ["### Training (spec `balanced`)", ""]
    conds = SPECS[SPEC].conditions
    values = {c: seed_values(records, SPEC, ARENA, c) for c in conds}
    refs = {c: seed_values(records, *REFERENCE, c) for c in conds}
    if not any(values.values()):
        return lines + ["No records yet.", ""], {"values": values}

    def pm(v: Mapping[int, float]) -> str:
        if not v:
            return "no records"
        m = stats.mean_ci(np.array([v[s] for s in sorted(v)]))
        return f"{number(m.mean)} ± {number(m.half_width)} (n={m.n})"

    rows = [[c, pm(values[c]), pm(refs[c])] for c in conds]
    lines += markdown_table(["condition", "balanced", "uncoupled (main)"], rows)
    out: dict[str, Any] = {"values": values}
    v, s = values.get("vq_k4", {}), values.get("silence", {})
    seeds = sorted(set(v) & set(s))
    if len(seeds) >= 2:
        c = stats.paired_contrast([v[k] for k in seeds], [s[k] for k in seeds])
        out["vq_minus_silence"] = c
        lines += [
            f"vq_k4 − silence, paired by seed: {interval(c.mean, c.low, c.high, sign=True)} "
            f"(p {number(c.p)}, n={len(seeds)}).",
            "",
        ]
    return lines, out


def frame_lifts(rollouts) -> list[tuple[int, float, float]]:
    """Per seed ``(seed, lift on the world sector, lift on the body sector)``: how well a
    code-to-label lookup reads :math:`x` and :math:`(x - c) \\bmod 4` from the code, above the
    majority rate (:func:`empirics.analysis.semantics.lift`). A code naming the world sector
    has lifts (0.75, ~0) on balanced cells, one naming the body sector (~0, 0.75); codes
    between are per-context mixtures."""
    from empirics.analysis.semantics import lift

    out = []
    for r in rollouts:
        body = np.mod(r.private - r.context, 4)
        out.append((r.seed, lift(r.message, r.private), lift(r.message, body)))
    return out


def _crossplay_part(root: Path, n_boot: int) -> tuple[list[str], dict]:
    from empirics.analysis import crossplay as alignment
    from empirics.analysis.rollouts import (
        crossplay_path,
        load_crossplay,
        load_selfplay,
        selfplay_dir,
    )

    lines = ["### Cross-play of the vq_k4 seeds", ""]
    outcomes = load_crossplay(crossplay_path(SPEC, ARENA, CONDITION, root))
    rollouts = load_selfplay(selfplay_dir(SPEC, ARENA, CONDITION, root))
    out: dict[str, Any] = {}
    if outcomes is None:
        lines += ["No cross-play records yet (`results/crossplay/`).", ""]
    else:
        res = alignment.analyse(outcomes, n_boot=n_boot)
        out["analysis"] = res
        pc = paper_values.CROSSPLAY
        rows = [
            ["self-play", interval(res.selfplay.estimate, res.selfplay.low, res.selfplay.high)],
            [
                "cross-play, no alignment",
                interval(
                    res.crossplay["none"].estimate,
                    res.crossplay["none"].low,
                    res.crossplay["none"].high,
                ),
            ],
            ["gap", interval(res.gap.estimate, res.gap.low, res.gap.high)],
        ]
        paper = [interval(*pc["selfplay"]), interval(*pc["cross_none"]), interval(*pc["gap"])]
        for m in ("global", "per_context", "shuffled"):
            if m in res.recovered:
                r = res.recovered[m]
                rows.append([f"share recovered: {m}", interval(r.estimate, r.low, r.high)])
                paper.append(interval(*pc[f"recovered_{m}"]))
        g = res.ghat_minus_global
        if g is not None:
            rows.append(["per-context − global (Ĝ − G)", interval(g.estimate, g.low, g.high, True)])
            paper.append(interval(*pc["ghat_minus_global"], sign=True))
            rows.append(["P(Ĝ − G ≤ 0)", number(g.p_le_zero)])
            paper.append(number(pc["p_le_zero"]))
        rows = [row + [p] for row, p in zip(rows, paper)]
        lines.append(
            f"{res.n_seeds} seeds, {res.n_pairs} ordered pairs; seed-level cluster-bootstrap "
            "95% intervals. The paper's column is its uncoupled arena with time cells."
        )
        lines.append("")
        header = ["statistic", "balanced (ours)", "paper (uncoupled, time cells)"]
        lines += markdown_table(header, rows)
        if g is not None and not np.isfinite(g.estimate):
            lines += [
                "Ĝ − G is undefined here: self-play leaves no gap over unaligned cross-play "
                f"(gap {number(res.gap.estimate)}), so there is nothing for an alignment to "
                "recover.",
                "",
            ]
        elif g is not None:
            verdict = (
                "recovers more than"
                if g.low > 0
                else "recovers less than"
                if g.high < 0
                else "is not distinguishable from"
            )
            lines += [
                f"**The test of T3's empirical leg that the paper could not run:** on balanced "
                f"context cells, where the exact prediction is one Ĝ-orbit and many G-orbits, "
                f"per-context alignment {verdict} global alignment: Ĝ − G = "
                f"{interval(g.estimate, g.low, g.high, True)}, P(≤ 0) = {number(g.p_le_zero)} "
                f"(paper, degenerate cells: {interval(*pc['ghat_minus_global'], sign=True)}).",
                "",
            ]
    if rollouts:
        plan = None
        if len(rollouts) >= 2:
            plan = alignment.plan_alignments(alignment.estimate_protocols(rollouts))
        occ = alignment.occupancy(rollouts, plan)
        out["occupancy"] = occ
        lo, hi = occ.seed_share_range
        hist = occ.distinct_histogram()
        lines.append(
            "Context-cell occupancy (mean time-paired steps per cell over ordered pairs): "
            f"[{', '.join(f'{v:.1f}' for v in occ.per_pair)}], shares "
            f"[{', '.join(number(v) for v in occ.share)}] (any seed's cells: {number(lo)} to "
            f"{number(hi)}); paper [{', '.join(f'{v:.1f}' for v in paper_values.OCCUPANCY)}]. "
            "Distinct "
            f"per-cell permutations per pair: mean {number(occ.distinct_perms, 2)} (paper "
            f"{paper_values.CROSSPLAY['distinct_perms_per_pair']})"
            + (
                "; pairs with 1, 2, 3, 4: " + ", ".join(str(hist[k]) for k in sorted(hist)) + "."
                if hist
                else "."
            )
        )
        lines.append("")
        lifts = frame_lifts(rollouts)
        lines += [
            "Which frame each seed's code names (lift of a code-to-label lookup over the "
            "majority rate; 0.75 is a code naming that label exactly):",
            "",
        ]
        lines += markdown_table(
            ["seed", "lift on world sector x", "lift on body sector (x − c) mod 4"],
            [[str(s), number(w), number(b)] for s, w, b in lifts],
        )
        out["frame_lifts"] = lifts
    elif outcomes is not None:
        lines += ["No self-play rollouts: occupancy not reported.", ""]
    return lines, out


def _semantics_part(root: Path, n_boot: int) -> tuple[list[str], dict]:
    from empirics.analysis import semantics
    from empirics.analysis.rollouts import load_selfplay, selfplay_dir

    lines = ["### What the variant's code carries", ""]
    rollouts = load_selfplay(selfplay_dir(SPEC, ARENA, CONDITION, root))
    if not rollouts:
        return lines + ["No self-play rollouts yet.", ""], {}
    rows_ = semantics.semantics_table(rollouts, n_boot=n_boot)
    rows = [
        [r.candidate, number(r.nmi), number(r.lift, sign=True)]
        + [f"[{number(r.low)}, {number(r.high)}]"]
        + [f"{r.p_holm:.3g}" if np.isfinite(r.p_holm) else "—"]
        for r in rows_
    ]
    lines += markdown_table(["candidate", "NMI", "lift", "95% CI (seeds)", "p (Holm)"], rows)
    return lines, {"table": semantics.table_dict(rows_)}


# --------------------------------------------------------------------------- the section
def balanced_section(
    records: Sequence[Mapping[str, Any]], results_root: Path | None = None, n_boot: int = 5_000
) -> tuple[list[str], dict]:
    """The markdown lines of the issue-46 section and its tables (see the module doc).

    ``records``: the ledger's; ``results_root``: the results directory (default the
    repository's ``results/``).
    """
    root = Path(results_root) if results_root is not None else _REPO / "results"
    lines = [
        "## T3's empirical leg on a balanced context (issue 46; not a paper experiment)",
        "",
        "The arena `uav_ugv_balanced` is the uncoupled arena with one common context per step, "
        "the UGV's heading (a quarter turn per step from a uniform start), in whose frame the "
        "UGV senses and acts; the sender names the world sector. Its cells are balanced by "
        "construction, where the paper's time cells held [1270.5, 484.5, 8.8, 1.6] steps.",
        "",
    ]
    tables: dict[str, Any] = {}
    lines += _arena_part(root)
    lines += _prediction_part(root)
    part, tables["training"] = _training_part(records)
    lines += part
    part, tables["crossplay"] = _crossplay_part(root, min(n_boot, 5_000))
    lines += part
    part, tables["semantics"] = _semantics_part(root, min(n_boot, 5_000))
    lines += part
    return lines, tables
