"""How training went and what held-out success is made of: training curves read at fixed
step counts, the seeds whose training success decayed from its peak before the end
(:mod:`empirics.analysis.forgetting`), and held-out success decomposed target by target on
the contact-rich arenas (``results/held_out_targets.json``, :mod:`empirics.analysis.targets`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from empirics.analysis.report.document import Heading, Paragraph, Section, Table
from empirics.analysis.report.formatting import natural_key, number
from empirics.experiments.specs import SPECS

#: environment steps at which the learning-curve table reads each record's curves (a column
#: appears only where some run's budget reaches it)
CURVE_READINGS: tuple[int, ...] = (
    1_000_000, 2_000_000, 5_000_000, 10_000_000, 15_000_000, 30_000_000, 60_000_000
)  # fmt: skip
#: how far, as a share of the step count, the table's reading may lie from it
CURVE_TOLERANCE = 0.25


def curve_at(curve: Sequence[Sequence[float]], steps: int) -> float | None:
    """The last reading of ``[[steps, value], ...]`` taken at or before ``steps``.

    >>> curve_at([[100, 0.1], [200, 0.5]], 150), curve_at([[100, 0.1]], 50)
    (0.1, None)

    A reading stored as None (non-finite: the seed diverged) reads as None.
    """
    got = [v for s, v in curve if int(s) <= steps]
    return None if not got or got[-1] is None else float(got[-1])


def curve_near(
    curve: Sequence[Sequence[float]], steps: int, tolerance: float = CURVE_TOLERANCE
) -> float | None:
    """The reading of ``[[steps, value], ...]`` taken nearest ``steps``, provided it lies
    within ``tolerance * steps`` of it (the earlier of two equally near); None otherwise.

    Runs log their curves at intervals that scale with the budget (every ~1 M steps at 15 M,
    every ~4 M at 60 M) and ES logs after a whole generation, so the last reading at or before
    a step count can be far older than it: a 60 M run's reading "at 1 M" would be its first
    point, at 16 k steps. Such a reading is no reading of that step count.

    >>> curve_near([[16_384, 0.0], [4_014_080, 0.5]], 1_000_000) is None
    True
    >>> curve_near([[30_976, 0.0], [1_022_208, 0.6]], 1_000_000)
    0.6
    >>> curve_near([[8e6, 0.4], [12e6, 0.5]], 10_000_000)
    0.4

    A reading stored as None (non-finite: the seed diverged) reads as None.
    """
    near = [
        (abs(int(s) - steps), int(s), v)
        for s, v in curve
        if abs(int(s) - steps) <= tolerance * steps
    ]
    if not near:
        return None
    _, _, v = min(near, key=lambda t: (t[0], t[1]))
    return None if v is None else float(v)


def learning_curves_section(records) -> Section:
    """Mean training success and codebook perplexity over training, per condition.

    Training success is the stochastic policy's, with the channel in training mode, over
    the episodes that ended in each update: a progress signal, not the held-out score.
    """
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        if r.get("train_success_curve"):
            groups.setdefault((str(r["spec"]), str(r["arena"]), str(r["condition"])), []).append(r)
    head = Heading("Learning curves")
    out: dict[str, Any] = {}
    if not groups:
        return Section((head, Paragraph("No record carries a training curve yet.")), out)
    budget = max(int(r["steps"]) for rs in groups.values() for r in rs)
    readings = [s for s in CURVE_READINGS if s <= budget]
    rows = []
    for (spec, arena, cond), rs in sorted(groups.items(), key=lambda kv: natural_key(kv[0])):
        for name, field in (
            ("train success", "train_success_curve"),
            ("perplexity", "perplexity_curve"),
        ):
            if not any(r.get(field) for r in rs):
                continue
            means = {}
            for steps in readings:
                # a run is read only within its step budget
                got = [
                    curve_near(r.get(field) or [], steps) for r in rs if steps <= int(r["steps"])
                ]
                vals = [v for v in got if v is not None]
                means[steps] = float(np.mean(vals)) if vals else None
            out.setdefault(f"{spec}/{arena}/{cond}", {})[name] = means
            cells = ["—" if m is None else number(m, 2) for m in means.values()]
            rows.append([spec, arena, cond, str(len(rs)), name, *cells])
    header = ["spec", "arena", "condition", "n", "reading"]
    header += [f"{s / 1e6:g}M" for s in readings]
    blocks = (
        head,
        Paragraph(
            "Mean over seeds of the training success (stochastic policy, channel in training "
            "mode) and, for codebook channels, the perplexity exp H(k) of the symbols sent, "
            "each read at the logged update nearest the step count, for runs whose budget "
            f"reaches it and that logged an update within {CURVE_TOLERANCE:.0%} of it; `—` "
            "where none does. The held-out greedy score is in the tables above."
        ),
        Table.of(header, rows),
    )
    return Section(blocks, out)


def forgetting_section(records) -> Section:
    """Seeds whose training success fell well below its smoothed peak by the end of the
    budget (:mod:`empirics.analysis.forgetting`), per GPU run, and what share of each
    condition's missing held-out success they hold."""
    from empirics.analysis.forgetting import MARGIN, WINDOW, by_group

    head = Heading("Seeds that learn and then lose")
    gpu = [r for r in records if str(r.get("device", "")).startswith("gpu")]
    groups = by_group(gpu)
    if not groups:
        return Section((head, Paragraph("No GPU record carries a training curve yet.")), {})
    rows, out = [], {}
    for g in groups:
        key = f"{g.spec}/{g.arena}/{g.condition}/{g.steps}"
        share = g.shortfall_share
        out[key] = {
            "n": g.n,
            "lost": sorted(g.lost),
            "shortfall_share": share,
            "success_lost": g.mean_success(True),
            "success_kept": g.mean_success(False),
        }
        if not g.lost:
            continue
        peak = float(np.mean([t.peak for t in g.lost.values()]))
        end = float(np.mean([t.end for t in g.lost.values()]))
        kept = g.mean_success(False)
        rows.append(
            [g.spec, g.arena, g.condition, f"{g.steps / 1e6:g} M", str(g.n),
             f"{len(g.lost)} ({', '.join(str(s) for s in sorted(g.lost))})",
             f"{number(peak, 2)} → {number(end, 2)}",
             number(g.mean_success(True)), "—" if kept is None else number(kept),
             "—" if share is None else number(share, 2)]
        )  # fmt: skip
    quiet = sum(1 for g in groups if not g.lost)
    blocks: list[Any] = [
        head,
        Paragraph(
            "The held-out score is read from the final parameters only, so a seed that "
            "trained well and then decayed scores like one that never got there. Each seed's "
            f"training success curve is smoothed by the mean of {WINDOW} consecutive logged "
            "updates (about a fifth of any run: runs log some sixteen); a seed counts as "
            f"*lost* when its last window lies more than {MARGIN:g} below its highest. "
            "*Share of shortfall* is the lost seeds' part of what the condition misses of a "
            f"perfect held-out score, sum of 1 − success. GPU runs only; {quiet} of "
            f"{len(groups)} groups lose no seed and are not listed."
        ),
    ]
    if rows:
        blocks.append(
            Table.of(
                (
                    "spec",
                    "arena",
                    "condition",
                    "steps",
                    "n",
                    "lost (seeds)",
                    "training peak → end (lost)",
                    "held-out success, lost",
                    "held-out success, the rest",
                    "share of shortfall",
                ),
                rows,
            )  # fmt: skip
        )
    reading = _forgetting_reading(groups)
    if reading:
        blocks.append(Paragraph(reading))
    return Section(tuple(blocks), out)


def _forgetting_reading(groups) -> str | None:
    """One computed sentence on the paper's arena: per PPO budget and condition, how many
    seeds were lost and the share of the missing held-out success they hold."""
    from empirics.experiments.specs import PAPER_STEPS, PARTIAL

    parts = []
    for spec in ("main", "long"):
        cells = []
        steps = SPECS[spec].steps
        label = f"PPO at {steps / 1e6:g} M" + (
            " (the paper's budget)" if steps == PAPER_STEPS else ""
        )
        for g in groups:
            if g.spec != spec or g.arena != PARTIAL or g.steps != steps:
                continue
            cell = f"{g.condition} {len(g.lost)} of {g.n}"
            if g.lost and g.shortfall_share is not None:
                cell += f", holding {g.shortfall_share:.0%} of its shortfall"
            cells.append(cell)
        if cells:
            parts.append(f"{label}, {'; '.join(cells)}")
    if not parts:
        return None
    return f"On the paper's arena ({PARTIAL}), seeds lost: " + ". ".join(parts) + "."


def targets_section(records, root: Path | None) -> Section:
    """Held-out success decomposed target by target (``results/held_out_targets.json``,
    written by ``ratebound targets``; :mod:`empirics.analysis.targets`)."""
    from empirics.analysis.targets import read_counts, summarise_conditions

    head = Heading("Held-out success target by target on the contact-rich arenas")
    path = None if root is None else Path(root) / "held_out_targets.json"
    if path is None or not path.exists():
        missing = "No counts (`results/held_out_targets.json`, from `ratebound targets`)."
        return Section((head, Paragraph(missing)), {})
    budget = [
        r for r in records
        if (spec := SPECS.get(str(r["spec"]))) is not None and int(r["steps"]) == spec.steps
    ]  # fmt: skip
    summary = summarise_conditions(read_counts(path), budget)
    if not summary:
        return Section((head, Paragraph("No record on an arena whose counts are stored.")), {})
    rows = []
    for (spec, arena, cond), sm in summary.items():
        h = sm["histogram"]
        lo, hi = sm["solved_share_low"], sm["solved_share_high"]
        share = number(lo) if lo == hi else f"{number(lo)}–{number(hi)}"
        by_target = " / ".join(
            str(a) if a == b else f"{a}–{b}"
            for a, b in zip(sm["per_target_low"], sm["per_target_high"])
        )
        rows.append(
            [spec, arena, cond, str(sm["n"]), number(sm["success"]), share,
             " / ".join(str(h[str(k)]) for k in range(5)), by_target,
             str(h["ambiguous"]), str(h["unexplained"]), str(sm["diverged"])]
        )  # fmt: skip
    blocks = (
        head,
        Paragraph(
            "On these arenas a reset draws only the hidden target, the physics is deterministic "
            "and the held-out evaluation is greedy, so a seed's held-out episodes are copies of "
            "four episodes and its success is the share of episodes whose target the team "
            "solves. `ratebound targets` draws each seed's held-out episodes as the trainer does "
            "and checks that episodes of one target begin identically; every record below must "
            "then equal the episode share of some set of targets (a record that does not is "
            "counted *unexplained*). *Targets solved* weighs the four targets equally; a range "
            "marks seeds whose success two sets of different sizes explain."
        ),
        Table.of(
            (
                "spec",
                "arena",
                "condition",
                "n",
                "held-out success",
                "targets solved (share)",
                "seeds solving 0 / 1 / 2 / 3 / 4 targets",
                "seeds solving target 0 / 1 / 2 / 3",
                "ambiguous",
                "unexplained",
                "diverged (left out)",
            ),
            rows,
        ),  # fmt: skip
    )
    return Section(blocks, {"/".join(k): v for k, v in summary.items()})
