"""The report section on a second learner and longer budgets (issue 48; not a paper table).

The paper reads the matched-rate shortfall (engineered above ``vq_k4`` at equal bits) as a fact
about what its search finds, and names another learner and a longer budget as its most
important open test. This section sets evolution strategies (``empirics.es``: OpenAI-ES over
both actors and the channel, hard symbols, no gradient estimator through the channel) beside
PPO, at the paper's budget and at longer ones, on the same arenas, channels and held-out
evaluation.

For each arena, learner and budget it gives every condition's held-out success (mean, 95%
t-interval, n) and two paired contrasts, by seed:

* matched rate, ``engineered - vq_k4`` (the paper's shortfall; 0 if the search finds a code
  as good as the engineered one);
* communication value, ``vq_k4 - silence``.

Whether a budget is long enough is read off the records' own training curves
(:func:`tail_slope`): the slope of training success over the last third of each run's
budget, per seed, averaged with a t-interval; a curve whose interval lies above 0 is still
rising there, which is what chose the longer budget (:func:`_budget_lines`). The uncoupled
arena is the sanity row (:func:`_sanity_line`): there nothing is coupled, so ES minus PPO,
paired by seed, measures the searches alone, which bounds how a gap between them on the
coupled arenas can be read.

All contrasts of the table form one Holm family. A learner's rows at a budget come from one
ledger spec (:data:`ROWS`), so budgets are never mixed within a row; a row without records
says so. The throughput line reads the committed ES-against-PPO benchmarks
(``benchmarks/es_vs_ppo_throughput.py``), which time both learners on one device in one run.
"""

from __future__ import annotations

import json
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from empirics.analysis import stats
from empirics.analysis.report.document import markdown_table
from empirics.analysis.report.formatting import interval, number, plus_minus

__all__ = [
    "ARENAS",
    "CONTRASTS",
    "PLANNED",
    "ROWS",
    "TAIL",
    "Row",
    "es_section",
    "rows_of",
    "tail_slope",
]

_REPO = Path(__file__).resolve().parents[2]

#: ``(learner label, ledger spec)``: PPO's paper budget and longer runs, ES's the same
ROWS: tuple[tuple[str, str], ...] = (
    ("PPO", "main"),
    ("PPO", "long"),
    ("ES", "es_main"),
    ("ES", "es_long"),
)
#: arenas in the table, with what each is for
ARENAS: tuple[tuple[str, str], ...] = (
    ("bimanual_pc", "partially coupled (the paper's arena)"),
    ("bihumanoid", "rigidly coupled"),
    ("uav_ugv", "uncoupled (sanity: both learners should reach about the same)"),
)
CONDITIONS: tuple[str, ...] = ("engineered", "vq_k4", "silence")
#: ``(arena, spec)`` cells the issue asks for: ES at both budgets and PPO's longer one on the
#: paper's arena, PPO's longer one on the rigid arena (its silence and vq_k4 fall short of a
#: scripted no-channel team's 1.000, a learning shortfall), ES's paper budget as the sanity row
PLANNED: tuple[tuple[str, str], ...] = (
    ("bimanual_pc", "long"),
    ("bimanual_pc", "es_main"),
    ("bimanual_pc", "es_long"),
    ("bihumanoid", "long"),
    ("uav_ugv", "es_main"),
)
#: name -> (minuend, subtrahend) of each paired contrast
CONTRASTS: tuple[tuple[str, str, str], ...] = (
    ("engineered − vq_k4", "engineered", "vq_k4"),
    ("vq_k4 − silence", "vq_k4", "silence"),
)


@dataclass(frozen=True)
class Row:
    """One arena x learner x budget of the table: per condition its per-seed successes."""

    arena: str
    learner: str
    spec: str
    steps: int
    success: Mapping[str, Mapping[int, float]]
    #: ``(condition, lending spec)`` of each condition the row takes from another spec
    borrowed: tuple[tuple[str, str], ...] = ()

    def borrowed_text(self) -> list[str]:
        """Each borrowed condition as ``"condition <- lender"``, the table's and JSON's form.

        >>> Row("a", "PPO", "long", 1, {}, (("engineered", "main"),)).borrowed_text()
        ['engineered <- main']
        """
        return [f"{c} <- {lender}" for c, lender in self.borrowed]


def spec_borrows(spec: str) -> dict[str, tuple[str, int]]:
    """Per condition the spec ``spec`` borrows, the lending spec and its budget in steps:
    a paper spec's ``Spec.borrows``, and an ES run's spec ``es_<name>`` borrows as ``name``
    does, from the lender's ES runs (ES's engineered sender at the paper's budget is as much
    at its ceiling as PPO's); {} for any other spec.

    >>> spec_borrows("long"), spec_borrows("es_long"), spec_borrows("main")
    ({'engineered': ('main', 15000000)}, {'engineered': ('es_main', 15000000)}, {})
    """
    from empirics.es.config import SPEC_PREFIX
    from empirics.experiments.specs import SPECS

    name = spec.removeprefix(SPEC_PREFIX)
    if name not in SPECS:
        return {}
    prefix = spec[: len(spec) - len(name)]
    return {c: (prefix + lender, SPECS[lender].steps) for c, lender in SPECS[name].borrows}


def rows_of(records: Sequence[Mapping[str, Any]]) -> list[Row]:
    """The table's rows with any record, in :data:`ARENAS` x :data:`ROWS` order; a spec's
    records at several budgets give one row per budget (largest budget last).

    A condition the row's spec borrows (:func:`spec_borrows`: the longer budget takes the
    engineered sender's paper-budget run of the same learner, already at its ceiling) comes
    from the lender's records of the same arena and seeds, and is listed in
    :attr:`Row.borrowed`.
    """
    out = []
    for arena, _ in ARENAS:
        for learner, spec in ROWS:
            mine = [r for r in records if r["spec"] == spec and r["arena"] == arena]
            lent = spec_borrows(spec)
            for steps in sorted({int(r["steps"]) for r in mine}):
                success = {
                    c: {
                        int(r["seed"]): float(r["success"])
                        for r in mine
                        if r["condition"] == c and int(r["steps"]) == steps
                    }
                    for c in CONDITIONS
                }
                borrowed = []
                for c, (lender, steps_lender) in lent.items():
                    if c in success and not success[c]:
                        success[c] = {
                            int(r["seed"]): float(r["success"])
                            for r in records
                            if r["spec"] == lender
                            and r["arena"] == arena
                            and r["condition"] == c
                            and int(r["steps"]) == steps_lender
                        }
                        borrowed.append((c, lender))
                out.append(Row(arena, learner, spec, steps, success, tuple(borrowed)))
    return out


def _success_cell(values: Mapping[int, float]) -> str:
    if not values:
        return "—"
    if len(values) == 1:
        return f"{number(next(iter(values.values())))} (n=1)"
    m = stats.mean_ci([values[s] for s in sorted(values)])
    return f"{plus_minus(m.mean, m.half_width)} (n={m.n})"


def _paired(
    a: Mapping[int, float], b: Mapping[int, float], within: Collection[int] | None = None
) -> stats.PairedContrast | None:
    """``a - b`` paired on the seeds both hold (and ``within``, where given); None with
    fewer than two such seeds."""
    seeds = sorted(set(a) & set(b) & (set(within) if within is not None else set(a)))
    if len(seeds) < 2:
        return None
    return stats.paired_contrast([a[k] for k in seeds], [b[k] for k in seeds])


def _contrast(row: Row, a: str, b: str) -> stats.PairedContrast | None:
    return _paired(row.success[a], row.success[b])


#: the end share of a run's budget over which its learning curve's slope is read
TAIL = 1 / 3


def tail_slope(curve: Sequence[Sequence[float]], tail: float = TAIL) -> float | None:
    """The least-squares slope of a recorded training curve (``[[steps, success], ...]``,
    the records' ``train_success_curve``) over its points in the last ``tail`` of its steps,
    in success per 10 M steps; None with fewer than three points there.

    >>> round(tail_slope([[0, 0.0], [5e6, 0.5], [1e7, 0.6], [1.2e7, 0.7], [1.5e7, 0.85]]), 9)
    0.5
    >>> tail_slope([[0, 0.0], [1.5e7, 0.9]]) is None
    True
    """
    pts = [(float(x), float(y)) for x, y in curve]
    if not pts:
        return None
    end = max(x for x, _ in pts)
    start = (1 - tail) * end * (1 - 1e-12)  # a point on the boundary is in the tail
    keep = [(x, y) for x, y in pts if x >= start]
    if len(keep) < 3:
        return None
    x = np.array([p[0] for p in keep]) / 1e7
    y = np.array([p[1] for p in keep])
    return float(np.polyfit(x, y, 1)[0])


def _row_slopes(row: Row, records: Sequence[Mapping[str, Any]]) -> dict[str, stats.MeanCI]:
    """Per condition the row trains itself (not one it borrows), the mean over seeds of
    :func:`tail_slope` with its t-interval; conditions with under two seeds' curves left
    out."""
    lent = {c for c, _ in row.borrowed}
    out = {}
    for c in CONDITIONS:
        if c in lent:
            continue
        slopes = [
            tail_slope(r["train_success_curve"])
            for r in records
            if r["spec"] == row.spec
            and r["arena"] == row.arena
            and r["condition"] == c
            and int(r["steps"]) == row.steps
            and r.get("train_success_curve")
        ]
        slopes = [v for v in slopes if v is not None]
        if len(slopes) >= 2:
            out[c] = stats.mean_ci(slopes)
    return out


def _names(conditions: Sequence[str]) -> str:
    """``vq_k4 still rises`` or ``vq_k4 and silence still rise``."""
    if len(conditions) == 1:
        return f"{conditions[0]} still rises"
    return f"{', '.join(conditions[:-1])} and {conditions[-1]} still rise"


def _budget_lines(rows: Sequence[Row], records: Sequence[Mapping[str, Any]]) -> list[str]:
    """Computed sentences on whether each learner's curve on the paper's arena has flattened
    at each budget (:func:`tail_slope`), and why the longer budget is the one trained."""
    from empirics.experiments.specs import PAPER_STEPS, SPECS

    arena = ARENAS[0][0]
    parts, rising = [], {}
    for row in rows:
        if row.arena != arena:
            continue
        slopes = _row_slopes(row, records)
        if not slopes:
            continue
        rising[(row.learner, row.steps)] = [c for c, m in slopes.items() if m.low > 0]
        parts.append(
            f"{row.learner} at {row.steps / 1e6:g} M: "
            + ", ".join(
                f"{c} {interval(m.mean, m.low, m.high, sign=True)} (n={m.n})"
                for c, m in slopes.items()
            )
        )
    if not parts:
        return []
    head = (
        f"How long is long enough. The slope of training success over the last "
        f"{TAIL:.0%} of each run's budget on {arena}, per 10 M steps (stochastic policies "
        "as trained; mean over seeds, 95% t-interval), where an interval above 0 means the "
        "curve is still rising: " + "; ".join(parts) + "."
    )
    longer = SPECS["long"].steps
    es_paper = rising.get(("ES", PAPER_STEPS))
    if es_paper is None:
        return [head]
    if es_paper:
        why = (
            f"ES's {_names(es_paper)} at the paper's budget, so its curve has not "
            f"flattened at {PAPER_STEPS / 1e6:g} M; the longer budget is {longer / 1e6:g} M "
            f"steps ({longer // PAPER_STEPS} x, spec `long`), the budget of PPO's longer runs, "
            "so that the two learners also meet at equal steps there."
        )
    else:
        why = (
            f"No ES curve still rises at the paper's budget ({PAPER_STEPS / 1e6:g} M): there "
            f"the longer budget ({longer / 1e6:g} M, spec `long`) tests only whether a flat "
            "curve stays flat."
        )
    es_long = rising.get(("ES", longer))
    if es_long is not None:
        why += f" At {longer / 1e6:g} M, " + (
            f"ES's {_names(es_long)}: longer still would be needed."
            if es_long
            else "no ES curve still rises: the budget reaches ES's flat part."
        )
    return [head + " " + why]


def _throughput_lines(root: Path) -> list[str]:
    lines = []
    for path in sorted((root / "benchmarks").glob("es_vs_ppo_*.json")):
        doc = json.loads(path.read_text())
        if not str(doc.get("device", "")).startswith("gpu"):
            continue
        es, ppo = doc["es"], doc["ppo"]
        lines.append(
            f"- {doc['arena']} / {doc['condition']}, {doc['n_seeds']} seeds, {doc['device']} "
            f"(`{path.relative_to(root.parent) if root.parent in path.parents else path.name}`): "
            f"ES {es['steps_per_s']:,.0f} steps/s (population {es['population']}, "
            f"{es['ratio_over_physics']:.2f} of physics-only at its {es['n_envs_total']} "
            f"environments), PPO {ppo['steps_per_s']:,.0f} steps/s "
            f"({ppo['ratio_over_physics']:.2f} of physics-only at {ppo['n_envs_total']}); "
            f"ES / PPO {doc['ratio_es_over_ppo']:.2f}."
        )
    return lines


def _reading(rows: Sequence[Row], contrasts: Mapping[tuple[int, str], Any], adj) -> list[str]:
    """Sentences computed from the table: on the paper's arena, whether each learner's
    matched-rate contrast at each budget is distinguishable from 0 after Holm."""
    out = []
    for i, row in enumerate(rows):
        if row.arena != ARENAS[0][0]:
            continue
        c = contrasts.get((i, CONTRASTS[0][0]))
        if c is None:
            continue
        p = adj.get((i, CONTRASTS[0][0]))
        verdict = (
            "a shortfall remains"
            if c.low > 0 and p is not None and p < 0.05
            else "no shortfall distinguishable from 0"
            if c.low <= 0 <= c.high
            else "vq_k4 above engineered"
            if c.high < 0
            else "a shortfall, not significant after Holm"
        )
        out.append(
            f"{row.learner} at {row.steps / 1e6:g} M steps: engineered − vq_k4 = "
            f"{interval(c.mean, c.low, c.high, sign=True)} "
            f"(n={c.n}): {verdict}."
        )
    return out


#: learner -> (its paper-budget spec, its longer-budget spec)
BUDGETS: dict[str, tuple[str, str]] = {"PPO": ("main", "long"), "ES": ("es_main", "es_long")}


def _counts(a: Mapping[int, float], b: Mapping[int, float], tol: float = 1e-12) -> str:
    """``"3 higher, 2 lower, 5 unchanged"``: the seeds both hold, by the sign of ``a - b``."""
    diffs = [a[k] - b[k] for k in set(a) & set(b)]
    up = sum(d > tol for d in diffs)
    down = sum(d < -tol for d in diffs)
    return f"{up} higher, {down} lower, {len(diffs) - up - down} unchanged"


def _budget_change(rows: Sequence[Row]) -> list[str]:
    """Computed sentences, per arena and learner with both budgets, on what the longer
    budget changes on the seeds trained at both.

    A longer row usually has fewer seeds than the paper-budget row, so set beside it its
    contrasts are wider for that alone. Here both budgets are read on the same seeds:
    per condition the longer row trains, ``long - paper`` paired by seed (and how many seeds
    rise, fall or stay), then the matched-rate contrast ``engineered - vq_k4`` at each budget
    on those seeds, which says whether a reading that differs between the table's rows is
    the budget's or the seeds'.
    """
    out = []
    by = {(r.arena, r.spec): r for r in rows}
    for arena, _ in ARENAS:
        for learner, (paper_spec, long_spec) in BUDGETS.items():
            paper, longer = by.get((arena, paper_spec)), by.get((arena, long_spec))
            if paper is None or longer is None or longer.steps <= paper.steps:
                continue
            lent = {c for c, _ in longer.borrowed}
            cells, moved = [], []
            for cond in CONDITIONS:
                if cond in lent:
                    continue
                a, b = longer.success[cond], paper.success[cond]
                c = _paired(a, b)
                if c is None:
                    continue
                cells.append(
                    f"{cond} {interval(c.mean, c.low, c.high, sign=True)} (n={c.n}; "
                    f"{_counts(a, b)})"
                )
                if c.low > 0 or c.high < 0:
                    moved.append(cond)
            if not cells:
                continue
            ratio = longer.steps / paper.steps
            text = (
                f"What the longer budget changes, {learner} on {arena}, "
                f"{longer.steps / 1e6:g} M minus {paper.steps / 1e6:g} M on the seeds trained "
                "at both (paired by seed): " + "; ".join(cells) + ". "
            )
            text += (
                f"At {_joined(moved)} the {ratio:g} x budget moves held-out success "
                "distinguishably from the paper budget's."
                if moved
                else f"No condition's held-out success moves distinguishably with a "
                f"{ratio:g} x budget on these seeds."
            )
            c0, c1 = (
                _paired(row.success["engineered"], row.success["vq_k4"], longer.success["vq_k4"])
                for row in (paper, longer)
            )
            if c0 is not None and c1 is not None:
                text += (
                    f" Engineered − vq_k4 on the same {c1.n} seeds: "
                    f"{interval(c0.mean, c0.low, c0.high, sign=True)} at "
                    f"{paper.steps / 1e6:g} M, {interval(c1.mean, c1.low, c1.high, sign=True)} "
                    f"at {longer.steps / 1e6:g} M"
                )
                n_paper = len(set(paper.success["engineered"]) & set(paper.success["vq_k4"]))
                same_verdict = (c0.low > 0) == (c1.low > 0)
                if same_verdict and n_paper > c1.n:
                    text += (
                        f"; on these seeds both budgets read alike, so where the table's "
                        f"rows differ, that is their seeds (n={c1.n} against {n_paper}), not "
                        "the budget."
                    )
                elif same_verdict:
                    text += "; both budgets read alike."
                else:
                    text += "; " + _verdict_change(paper, longer, c0.low > 0)
            out.append(text)
    return out


def _verdict_change(paper: Row, longer: Row, closing: bool) -> str:
    """The clause for a shortfall distinguishable from 0 at one budget and not at the other
    (``closing``: at the paper budget only): whether that is a change, read as the paired
    change of the contrast itself, ``(e - v)_long - (e - v)_paper`` per seed, since a
    difference between a significant and a non-significant reading need not be one."""
    gaps = [
        {
            s: row.success["engineered"][s] - row.success["vq_k4"][s]
            for s in set(row.success["engineered"]) & set(row.success["vq_k4"])
        }
        for row in (longer, paper)
    ]
    change = _paired(*gaps)
    verb, act = ("closes", "closing") if closing else ("opens", "opening")
    at = "the paper" if closing else "the longer"
    if change is None:
        return f"the shortfall is distinguishable from 0 at {at} budget only."
    text = interval(change.mean, change.low, change.high, sign=True)
    if (change.high < 0) if closing else (change.low > 0):
        return f"on these seeds the shortfall {verb} with the longer budget (its change {text})."
    return (
        f"the shortfall is distinguishable from 0 at {at} budget only, but its change itself, "
        f"{text} (n={change.n}), is not distinguishable from 0: these seeds do not show the "
        f"longer budget {act} it."
    )


def _learners_compared(rows: Sequence[Row]) -> str | None:
    """One computed sentence on the paper's arena at the paper's budget: ES's ``vq_k4`` minus
    PPO's, paired by seed, and what it says of the paper's reading that the matched-rate
    shortfall is a fact about what the search finds."""
    arena = ARENAS[0][0]
    by = {(r.learner, r.spec): r for r in rows if r.arena == arena}
    es, ppo = by.get(("ES", "es_main")), by.get(("PPO", "main"))
    if es is None or ppo is None or es.steps != ppo.steps:
        return None
    c = _paired(es.success["vq_k4"], ppo.success["vq_k4"])
    if c is None:
        return None
    text = (
        f"At {es.steps / 1e6:g} M steps on {arena}, ES's vq_k4 minus PPO's, paired by seed: "
        f"{interval(c.mean, c.low, c.high, sign=True)} "
        f"(n={c.n}). "
    )
    if c.high < 0:
        return text + (
            "A second, gradient-free search finds less at matched rate than PPO, not more: "
            "at this budget the shortfall is not an artefact of PPO's estimator through the "
            "channel, and the paper's reading stands."
        )
    if c.low > 0:
        return text + (
            "A second, gradient-free search finds more at matched rate than PPO: part of "
            "the shortfall belongs to PPO's search, as the paper's reading allows."
        )
    return text + (
        "The two searches are not distinguishable at matched rate at this budget, which is "
        "not the same as equal: the interval admits ES finding up to "
        f"{-c.low:.3f} less than PPO or {c.high:.3f} more, so these seeds do not yet say "
        "whether any of the shortfall belongs to PPO's search."
    )


def _sanity_line(rows: Sequence[Row], records: Sequence[Mapping[str, Any]]) -> str | None:
    """One computed sentence on the uncoupled arena (the sanity row) at the paper's budget:
    per condition, ES's success minus PPO's, paired by seed, and whether ES reaches what PPO
    does there, where no coupling is involved. Where it falls short the learners differ as
    searches before any arena's coupling enters, which bounds how ES's rows elsewhere read;
    the slope of ES's curves over the budget's end (:func:`tail_slope`) says whether the gap
    is one of budget."""
    arena = ARENAS[-1][0]
    by = {(r.learner, r.spec): r for r in rows if r.arena == arena}
    es, ppo = by.get(("ES", "es_main")), by.get(("PPO", "main"))
    if es is None or ppo is None or es.steps != ppo.steps:
        return None
    cells, short, above = [], [], []
    for cond in CONDITIONS:
        c = _paired(es.success[cond], ppo.success[cond])
        if c is None:
            continue
        cells.append(f"{cond} {interval(c.mean, c.low, c.high, sign=True)} (n={c.n})")
        (short if c.high < 0 else above if c.low > 0 else []).append(cond)
    if not cells:
        return None
    text = (
        f"The sanity row, {arena} at {es.steps / 1e6:g} M steps, ES minus PPO paired by seed: "
        + "; ".join(cells)
        + ". "
    )
    if not short and not above:
        return text + "ES reaches about what PPO does where nothing is coupled, as expected."
    parts = []
    if short:
        parts.append(
            f"ES falls short of PPO at {_joined(short)} where nothing is coupled, so at this "
            "budget it is the weaker search before any coupling enters; its rows on the "
            "coupled arenas measure that search, and a gap between the learners there is not "
            "a property of the arena or the channel alone"
        )
    if above:
        parts.append(f"ES exceeds PPO at {_joined(above)}")
    slopes = _row_slopes(es, records)
    rising = [c for c in short if c in slopes and slopes[c].low > 0]
    flat = [c for c in short if c in slopes and slopes[c].low <= 0]
    tail = ""
    if rising or flat:
        tail = (
            f" ES's curves over the last {TAIL:.0%} of the budget, per 10 M steps: "
            + "; ".join(
                f"{c} {interval(m.mean, m.low, m.high, sign=True)}"
                for c in short
                if c in slopes
                for m in (slopes[c],)
            )
            + "."
            + (
                f" At {_joined(rising)} the curve still rises: that part of the gap is budget."
                if rising
                else ""
            )
            + (
                f" At {_joined(flat)} the curve's end does not rise distinguishably from "
                "flat, so a longer budget at the rate reached is not what closes that gap."
                if flat
                else ""
            )
        )
    return text + "; ".join(parts) + "." + tail


def _joined(conditions: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return (
        conditions[0]
        if len(conditions) == 1
        else f"{', '.join(conditions[:-1])} and {conditions[-1]}"
    )


def es_section(
    records: Sequence[Mapping[str, Any]], results_root: Path | None = None, n_boot: int = 5_000
) -> tuple[list[str], dict]:
    """The markdown lines of the issue-48 section and its table (see the module doc).

    ``n_boot`` is unused (t-intervals throughout); it keeps the section interface.
    """
    root = Path(results_root) if results_root is not None else _REPO / "results"
    lines = [
        "## A second learner and longer budgets (issue 48; not a paper experiment)",
        "",
        "Evolution strategies (OpenAI-ES: antithetic Gaussian perturbations of both actors and "
        "the channel, centred-rank fitness, Adam on the search mean; hard symbols, so no "
        "gradient estimator through the channel) beside PPO on the same arenas, channels and "
        "held-out episodes, budgets counted in environment steps. Success is mean ± 95% "
        "half-width over seeds; contrasts are paired by seed, Holm over the whole table.",
        "",
    ]
    rows = rows_of(records)
    if not rows:
        return lines + ["No records yet.", ""], {"rows": []}
    contrasts: dict[tuple[int, str], stats.PairedContrast] = {}
    for i, row in enumerate(rows):
        for name, a, b in CONTRASTS:
            c = _contrast(row, a, b)
            if c is not None:
                contrasts[(i, name)] = c
    keyed = [k for k, c in contrasts.items() if np.isfinite(c.p)]
    adjusted = stats.holm([contrasts[k].p for k in keyed]) if keyed else []
    adj = dict(zip(keyed, (float(v) for v in adjusted), strict=True))
    header = ["arena", "learner", "steps", *CONDITIONS, *(n for n, _, _ in CONTRASTS)]
    cell_rows, table = [], []
    for i, row in enumerate(rows):
        lent = f" ({', '.join(row.borrowed_text())})" if row.borrowed else ""
        steps = f"{row.steps / 1e6:g} M" + lent
        cells = [row.arena, row.learner, steps]
        cells += [_success_cell(row.success[c]) for c in CONDITIONS]
        entry: dict[str, Any] = {
            "arena": row.arena,
            "learner": row.learner,
            "spec": row.spec,
            "steps": row.steps,
            "success": {c: dict(row.success[c]) for c in CONDITIONS},
            "borrowed": row.borrowed_text(),
        }
        for name, _, _ in CONTRASTS:
            c = contrasts.get((i, name))
            if c is None:
                cells.append("—")
                continue
            p = adj.get((i, name))
            p_text = "—" if p is None else f"{p:.3g}"
            cells.append(f"{interval(c.mean, c.low, c.high, sign=True)} p {p_text}")
            entry[name] = {"mean": c.mean, "low": c.low, "high": c.high, "n": c.n, "p_holm": p}
        cell_rows.append(cells)
        table.append(entry)
    lines += markdown_table(header, cell_rows)
    learner_of = dict((spec, learner) for learner, spec in ROWS)
    missing = []
    for arena, spec in PLANNED:
        row = next((r for r in rows if r.arena == arena and r.spec == spec), None)
        gaps = [] if row is None else [c for c in CONDITIONS if not row.success.get(c)]
        if row is None or gaps:
            what = "".join(f" {c}" for c in gaps)
            missing.append(f"{arena} {learner_of[spec]}{what} (spec `{spec}`)")
    if missing:
        lines += ["Not run yet: " + "; ".join(missing) + ".", ""]
    reading = _reading(rows, contrasts, adj)
    if reading:
        lines += ["On the paper's arena: " + " ".join(reading), ""]
    budget = _budget_lines(rows, records)
    if budget:
        lines += [*budget, ""]
    for change in _budget_change(rows):
        lines += [change, ""]
    versus = _learners_compared(rows)
    if versus:
        lines += [versus, ""]
    sanity = _sanity_line(rows, records)
    if sanity:
        lines += [sanity, ""]
    throughput = _throughput_lines(root)
    if throughput:
        lines += ["Throughput, both learners timed in one run on one device:", "", *throughput, ""]
    return lines, {"rows": table}
