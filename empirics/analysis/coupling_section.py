r"""The report section of issue 47 §2: communication value along the coupling axis.

The x axis is *measured disclosure* ``D`` (bits about the target that reach the blind receiver
through the physics alone, :mod:`empirics.analysis.disclosure`, read from
``results/disclosure.json``) with its bootstrap 95% interval; the y axis holds two paired
contrasts per point, each a mean over seeds with its 95% t-interval
(:func:`empirics.analysis.stats.paired_contrast`):

* ``vq_k4 - silence``: what a learned 2-bit code adds over no channel;
* ``engineered - vq_k4``: what the learned code leaves on the table at matched rate.

Points (:func:`coupling_points`): the coupling sweep's knob values (``specs.SWEEPS
["coupling"]``: the paper's partial arena at each ``backdrive`` with the receiver's encoder
noise ``specs.COUPLING_NOISE``), then the ``main`` spec's arenas -- the paper's partial arena
and its earlier backdrivable construction (noise-free, the knob's two ends) and the uncoupled
and rigid arenas -- on the same axis.

A point's disclosure is the measurement of *its* arena configuration: the entry of
``disclosure.json`` whose arena, with its overrides applied to the registry's defaults, is the
same configuration as the point's (:func:`matching_measurement`; ``bimanual_pc`` is the
``bimanual`` arena at another default, so ``bimanual_pc[backdrive=1]`` is ``bimanual``).

What the curve shows is computed, not written (:func:`trend`): for each contrast, the slope
``b`` of the inverse-variance weighted least-squares line through the points' means
``y_i`` against ``D_i``, with weights ``w_i = 1 / se_i^2`` (``se_i`` the t half-width over
the t quantile),

.. math::

    b = \frac{\sum_i w_i (D_i - \bar D)(y_i - \bar y)}{\sum_i w_i (D_i - \bar D)^2},
    \qquad \operatorname{se}(b) = \Big(\sum_i w_i (D_i - \bar D)^2\Big)^{-1/2},

(weighted means :math:`\bar D, \bar y`), a normal 95% interval ``b +- 1.96 se(b)``; the
points are separate training runs, hence independent. The uncertainty of ``D`` is shown, not
propagated. The statement is made over the sweep's points when at least three have records;
else over the knob's arena alone (the sweep's points with ``main``'s noise-free partial arena
and its backdrivable construction, the knob's two ends), when at least three of those have
records; else over every point with records; it names which. A line is a summary only where
the points lie on one: the fit's chi-square lack-of-fit test (:func:`trend`) says where they
scatter about it by more than their standard errors allow, and every point's contrast is also
compared with the least disclosing point's, seed by seed (:func:`against_least`), which
assumes no shape and so shows a change confined to one end of the axis.

The contrasts' parts are tabulated too (each condition's success at each point), and
:func:`_silence_text` asks the question the contrasts hinge on: ``vq_k4 - silence`` falls
with disclosure, the paper's thesis, only where a learned silent receiver turns the disclosed
bits into success. It fits silence's success on disclosure the same way, compares each
point's silence with the least disclosing point's, paired by seed (every spec trains and
evaluates seed ``s`` from the same key), counts the seeds whose evaluated success is one
value at every sweep point and, where ``results/held_out_targets.json`` holds the seeds'
held-out counts, classes each point's silent seeds by the targets they solve
(:func:`_silent_targets_text`), which tells a mean that rises on every seed from one that
rises on some. Where ``results/listening.json`` measures a point
(:mod:`empirics.analysis.listening`: a scripted team without a channel whose receiver acts on
one decoded observation of the contact), its held-out success is set beside learned
silence's (:func:`_listening_text`): an achieved silent success above PPO's says the disclosure
is usable and the flat silence is the learner's. Where ``results/pivot.json`` measures it
(:mod:`empirics.analysis.pivot`: the receiver parked at one point, the informed sender swinging
the bar), the success that needs no information at all is set beside it too
(:func:`_pivot_text`), and where ``results/tour.json`` measures it
(:mod:`empirics.analysis.tour`: both hands carry the bar past every target in turn, neither
reading the target) the success of a team that knows nothing, against learned silence and
against the channels (:func:`_tour_text`).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from empirics.analysis import stats
from empirics.analysis.report.document import markdown_table
from empirics.analysis.report.formatting import interval, number
from empirics.analysis.report.seeds import contrast, seed_values

__all__ = [
    "CONTRASTS",
    "Point",
    "coupling_points",
    "matching_measurement",
    "knob_measurements",
    "evenly_spaced_knob",
    "trend",
    "same_outcome_seeds",
    "coupling_section",
    "coupling_figure",
    "draw_coupling_figure",
]

#: the two contrasts on the y axis: ``(name, minuend, subtrahend)``
CONTRASTS: tuple[tuple[str, str, str], ...] = (
    ("vq_k4 - silence", "vq_k4", "silence"),
    ("engineered - vq_k4", "engineered", "vq_k4"),
)
#: the conditions trained at every point, whose success the section also tabulates
CONDITIONS: tuple[str, ...] = ("engineered", "vq_k4", "silence")
#: the sweep of :data:`empirics.experiments.specs.SWEEPS` this section reads
SWEEP = "coupling"
#: fewest points with records for a trend statement
MIN_TREND_POINTS = 3
#: registry names whose arenas are one class at another default configuration
SAME_ARENA: Mapping[str, str] = {"bimanual_pc": "bimanual"}

_REPO = Path(__file__).resolve().parents[2]


@dataclasses.dataclass(frozen=True)
class Point:
    """One point of the axis: a spec's runs of one arena configuration.

    ``sweep`` marks the coupling sweep's points (the curve), as opposed to the ``main``
    spec's reference points.
    """

    label: str
    spec: str
    arena: str
    overrides: tuple[tuple[str, Any], ...]
    sweep: bool
    #: the figure's name for it
    short: str


def coupling_points() -> tuple[Point, ...]:
    """The sweep's knob values in order along the axis, then ``main``'s arenas."""
    from empirics.experiments.specs import ARENA_LABELS, LEGACY_PARTIAL, PARTIAL, SPECS, SWEEPS

    out = []
    for name in SWEEPS[SWEEP]:
        spec = SPECS[name]
        for arena in spec.arenas:
            over = tuple(spec.arena_overrides.get(arena, ()))
            knob = dict(over)
            label = (
                f"backdrive {knob.get('backdrive', 'default')}, "
                f"noise {knob.get('proprio_noise', 0.0):g} m"
            )
            out.append(Point(label, name, arena, over, True, f"b {knob.get('backdrive')}"))
    main = SPECS["main"]
    for arena in (PARTIAL, LEGACY_PARTIAL, *(a for a in main.arenas if a != PARTIAL)):
        # the earlier construction's main records were trained with the partial arena's overrides
        over = main.arena_overrides.get(PARTIAL if arena == LEGACY_PARTIAL else arena, ())
        label = f"{ARENA_LABELS[arena]} (main)"
        short = "backdrivable" if arena == LEGACY_PARTIAL else ARENA_LABELS[arena]
        out.append(Point(label, "main", arena, tuple(over), False, short))
    return tuple(out)


def _configuration(arena: str, overrides: Mapping[str, Any]) -> tuple[str, Any]:
    """``(class name, resolved configuration)`` of an arena under overrides."""
    from empirics.arenas import default_config
    from empirics.arenas.base import replace_config

    return SAME_ARENA.get(arena, arena), replace_config(default_config(arena), dict(overrides))


def matching_measurement(
    measurements: Mapping[str, Mapping[str, Any]], arena: str, overrides: Mapping[str, Any]
) -> tuple[str, Mapping[str, Any]] | None:
    """The ``(key, entry)`` of ``disclosure.json`` measured on this arena configuration; of
    several, the one over the most episodes (then the first key). None if none matches."""
    want = _configuration(arena, overrides)
    found = []
    for key, entry in sorted(measurements.items()):
        try:
            got = _configuration(str(entry["arena"]), entry.get("overrides") or {})
        except ValueError:  # an entry of an arena or field this code no longer knows
            continue
        if got == want:
            found.append((-int(entry.get("episodes", 0)), key, entry))
    if not found:
        return None
    _, key, entry = min(found, key=lambda t: (t[0], t[1]))
    return key, entry


def knob_measurements(
    measurements: Mapping[str, Mapping[str, Any]], noise: float
) -> list[tuple[float, str, Mapping[str, Any]]]:
    """``(backdrive, key, entry)`` of every measurement of the paper's partial arena that
    differs from it only in ``backdrive`` and in ``proprio_noise = noise``, by knob value: the
    measured disclosure along the knob from which the sweep's values are chosen."""
    import dataclasses as dc

    from empirics.experiments.specs import PARTIAL

    base = _configuration(PARTIAL, {"proprio_noise": noise})
    out = []
    for key, entry in sorted(measurements.items()):
        try:
            name, cfg = _configuration(str(entry["arena"]), entry.get("overrides") or {})
        except ValueError:
            continue
        beta = getattr(cfg, "backdrive", None)
        if beta is not None and (name, dc.replace(cfg, backdrive=base[1].backdrive)) == base:
            out.append((float(beta), key, entry))
    return sorted(out, key=lambda t: (t[0], t[1]))


def evenly_spaced_knob(knob: Sequence[tuple[float, float]], intermediate: int) -> tuple[float, ...]:
    """The knob values, ends included, whose measured disclosures are spaced most evenly.

    ``knob`` holds ``(backdrive, bits)`` measurements including both ends (0 and 1). With
    ``D_0`` and ``D_1`` the ends' readings, the ``k``-th of ``intermediate`` values is the
    measured interior value whose reading is nearest ``D_0 + k (D_1 - D_0) / (intermediate +
    1)``, each value used once; ties go to the smaller knob value.

    >>> evenly_spaced_knob([(0, 0.0), (0.1, 0.5), (0.2, 0.9), (0.5, 1.4), (1, 2.0)], 2)
    (0.0, 0.1, 0.5, 1.0)
    """
    reading = {float(b): float(d) for b, d in knob}
    if 0.0 not in reading or 1.0 not in reading:
        raise ValueError("the knob's measurements must include both ends, 0 and 1")
    lo, hi = reading[0.0], reading[1.0]
    free = sorted(b for b in reading if 0.0 < b < 1.0)
    if len(free) < intermediate:
        raise ValueError(f"{len(free)} interior values measured, {intermediate} asked for")
    chosen = []
    for k in range(1, intermediate + 1):
        target = lo + k * (hi - lo) / (intermediate + 1)
        best = min(free, key=lambda b: (abs(reading[b] - target), b))
        chosen.append(best)
        free.remove(best)
    return (0.0, *sorted(chosen), 1.0)


def trend(xs: Sequence[float], means: Sequence[float], ses: Sequence[float]) -> dict[str, float]:
    r"""The weighted least-squares slope of ``means`` on ``xs`` (module docstring): ``slope``,
    ``se``, ``low``, ``high`` (normal 95%), ``n``, and whether a straight line fits at all:
    ``chi2`` :math:`= \sum_i w_i (y_i - \hat y_i)^2` on ``df`` :math:`= n - 2` degrees of
    freedom and its upper-tail ``fit_p`` (NaN with ``df = 0``). A small ``fit_p`` says the
    points scatter about the line by more than their own standard errors allow -- a step
    between two disclosures, say -- so the slope then summarises them poorly. Points without
    a finite positive ``se`` are left out; with fewer than two distinct ``xs`` the slope is
    NaN.

    >>> t = trend([0.0, 1.0, 2.0], [0.5, 0.3, 0.1], [0.05, 0.05, 0.05])
    >>> round(t["slope"], 6), round(t["se"], 6), t["n"], round(t["chi2"], 9), t["df"]
    (-0.2, 0.035355, 3, 0.0, 1)
    """
    from scipy import stats as sps

    x, y, s = (np.asarray(v, float) for v in (xs, means, ses))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(s) & (s > 0)
    x, y, w = x[ok], y[ok], 1.0 / s[ok] ** 2
    nan = {"slope": math.nan, "se": math.nan, "low": math.nan, "high": math.nan}
    if x.size < 2 or np.ptp(x) == 0:
        return {**nan, "n": int(x.size), "chi2": math.nan, "df": 0, "fit_p": math.nan}
    xb, yb = np.average(x, weights=w), np.average(y, weights=w)
    sxx = float(np.sum(w * (x - xb) ** 2))
    slope = float(np.sum(w * (x - xb) * (y - yb)) / sxx)
    se = 1.0 / math.sqrt(sxx)
    chi2 = float(np.sum(w * (y - yb - slope * (x - xb)) ** 2))
    df = int(x.size) - 2
    return {
        "slope": slope,
        "se": se,
        "low": slope - 1.96 * se,
        "high": slope + 1.96 * se,
        "n": int(x.size),
        "chi2": chi2,
        "df": df,
        "fit_p": float(sps.chi2.sf(chi2, df)) if df > 0 else math.nan,
    }


def against_least(
    rows: Sequence[Mapping[str, Any]], minuend: str, subtrahend: str
) -> list[tuple[Mapping[str, Any], stats.PairedContrast]]:
    r"""Each point's contrast ``minuend - subtrahend`` against the least disclosing point's,
    paired by seed: per seed ``s`` the difference in differences

    .. math::

        \Delta_s = (m_s - u_s)\big|_{\text{point}} - (m_s - u_s)\big|_{\text{least}},

    with its mean and 95% t-interval over the seeds both points hold (every spec trains and
    evaluates seed ``s`` from the same key). Unlike :func:`trend` it assumes no shape of the
    curve, so it shows a change confined to one end. ``rows`` are sorted by disclosure
    already; points with fewer than two seeds to pair are left out.
    """

    def per_seed(r: Mapping[str, Any]) -> dict[int, float]:
        a, b = r["values"][minuend], r["values"][subtrahend]
        return {s: a[s] - b[s] for s in a if s in b}

    if not rows:
        return []
    base = per_seed(rows[0])
    out = []
    for r in rows[1:]:
        c = contrast(per_seed(r), base)
        if c is not None:
            out.append((r, c))
    return out


def _se(c: stats.PairedContrast | stats.MeanCI) -> float:
    """The standard error of a contrast or a mean, from its t half-width."""
    from scipy import stats as sps

    q = float(sps.t.ppf(0.975, c.n - 1))
    return c.half_width / q if q > 0 else math.nan


def read_measurements(root: Path, name: str = "disclosure") -> dict[str, Mapping[str, Any]]:
    """The ``measurements`` of ``results/<name>.json`` (``ratebound arena <name> --out``);
    empty where the file does not exist."""
    path = root / f"{name}.json"
    if not path.exists():
        return {}
    doc = json.loads(path.read_text(encoding="utf-8"))
    meas = doc.get("measurements") if isinstance(doc, dict) else None
    if not isinstance(meas, dict):
        raise ValueError(f"{path}: expected the output of `ratebound arena {name} --out`")
    return meas


def _listening(entry: Mapping[str, Any]) -> dict[str, Any]:
    """A ``listening.json`` entry's team success and what explains it."""
    return {
        "success": float(entry["success"]),
        "ci95": tuple(float(v) for v in entry["ci95"]),
        "accuracy": float(entry["accuracy"]),
        "schedule_success": float(entry["schedule_success"]),
        "probe": str(entry["probe"]),
        "step": int(entry["step"]),
        "fixed_guess": bool(entry.get("fixed_guess", False)),
        "episodes": int(entry["episodes"]),
        "device": str(entry.get("device", "")),
    }


def _team(entry: Mapping[str, Any]) -> dict[str, Any]:
    """A scripted team's entry (``pivot.json``, ``tour.json``): its success and the targets it
    reaches (success >= 1/2)."""
    per = {int(t): float(v["success"]) for t, v in entry["per_target"].items()}
    return {
        "success": float(entry["success"]),
        "ci95": tuple(float(v) for v in entry["ci95"]),
        "reached": tuple(t for t, v in sorted(per.items()) if v >= 0.5),
        "per_target": per,
        **({"return": float(entry["mean_return"])} if "mean_return" in entry else {}),
        **(
            {"hold": (float(entry["hold_drop"]), float(entry["hold_length"]))}
            if "hold_drop" in entry
            else {}
        ),
        "episodes": int(entry["episodes"]),
        "device": str(entry.get("device", "")),
    }


def _one_step(entry: Mapping[str, Any]) -> dict[str, Any] | None:
    """An entry's one-observation reading (``bits``, ``ci95``, ``step``, ``probe``), None for
    a measurement made before the meter had it."""
    one = entry.get("one_step")
    if not one:
        return None
    return {
        "bits": float(one["bits"]),
        "ci95": tuple(float(v) for v in one["ci95"]),
        "step": int(one["step"]),
        "probe": str(one["probe"]),
    }


def _point_table(
    point: Point, records, measurements, heard=None, parked=None, toured=None
) -> dict[str, Any]:
    heard_at = matching_measurement(heard or {}, point.arena, dict(point.overrides))
    parked_at = matching_measurement(parked or {}, point.arena, dict(point.overrides))
    toured_at = matching_measurement(toured or {}, point.arena, dict(point.overrides))
    found = matching_measurement(measurements, point.arena, dict(point.overrides))
    disclosure = None
    if found is not None:
        key, e = found
        disclosure = {
            "key": key,
            "bits": float(e["bits"]),
            "ci95": tuple(float(v) for v in e["ci95"]),
            "episodes": int(e.get("episodes", 0)),
            "device": str(e.get("device", "")),
            "one_step": _one_step(e),
        }
    values = {c: seed_values(records, point.spec, point.arena, c) for c in CONDITIONS}
    contrasts = {name: contrast(values[a], values[b]) for name, a, b in CONTRASTS}
    return {
        "point": point,
        "disclosure": disclosure,
        "listening": None if heard_at is None else _listening(heard_at[1]),
        "pivot": None if parked_at is None else _team(parked_at[1]),
        "tour": None if toured_at is None else _team(toured_at[1]),
        "n": {c: len(v) for c, v in values.items()},
        "mean_return": {
            c: float(np.mean(list(v.values()))) if v else None
            for c in CONDITIONS
            for v in (seed_values(records, point.spec, point.arena, c, "return"),)
        },
        "values": values,
        "success": {
            c: stats.mean_ci([v[s] for s in sorted(v)]) if len(v) >= 2 else None
            for c, v in values.items()
        },
        "contrasts": contrasts,
    }


def _knob_arenas() -> tuple[str, ...]:
    """The registry names of the knob's arena: the paper's partial arena and its earlier
    backdrivable construction (``backdrive`` 0 and 1 of one class)."""
    from empirics.experiments.specs import LEGACY_PARTIAL, PARTIAL

    return (PARTIAL, LEGACY_PARTIAL)


def _knob_value(point: Point) -> float:
    """A knob-arena point's ``backdrive``: its override, else its arena's default (0 for the
    paper's partial arena, 1 for the backdrivable construction)."""
    from empirics.arenas import default_config

    knob = dict(point.overrides).get("backdrive")
    return float(knob if knob is not None else default_config(point.arena).backdrive)


def _trend_rows(every: Sequence[Mapping[str, Any]]) -> tuple[list, str]:
    """The points a trend is stated over, of those with what it needs, and their name: the
    sweep's when at least :data:`MIN_TREND_POINTS` have it, else the knob's arena's (the
    sweep's with ``main``'s noise-free ends), else every one (module docstring)."""
    sweep = [r for r in every if r["point"].sweep]
    knob = [r for r in every if r["point"].arena in _knob_arenas()]
    if len(sweep) >= MIN_TREND_POINTS:
        return sweep, "the sweep's points"
    if len(knob) >= MIN_TREND_POINTS:
        return knob, (
            "the partial arena's points (the sweep's alone are too few; with `main`'s "
            "noise-free ends of the knob)"
        )
    return list(every), "every point with records (the sweep's alone are too few)"


def _verdict(t: Mapping[str, float]) -> str:
    """A fitted slope's direction, by whether its 95% interval excludes zero."""
    if t["low"] > 0:
        return "rises with disclosure"
    if t["high"] < 0:
        return "falls with disclosure"
    return "shows no trend in disclosure distinguishable from flat"


def _fit_note(t: Mapping[str, float]) -> str:
    """A sentence where :func:`trend`'s line does not fit its points (``fit_p`` < 0.05), else
    empty."""
    if not t.get("fit_p", math.nan) < 0.05:
        return ""
    return (
        f" A straight line does not fit these points (chi-square {number(t['chi2'], 1)} on "
        f"{t['df']} df, p {t['fit_p']:.3g}), so the slope summarises them poorly; read the "
        "points against the least disclosing one."
    )


def _trend_text(rows: Sequence[Mapping[str, Any]]) -> tuple[list[str], dict[str, Any]]:
    """The computed statement of what the committed points show (module docstring).

    A point enters a contrast's fit when it has a disclosure measurement and a contrast with
    a positive standard error; a contrast whose seeds all tie (a zero-width interval, as
    ``engineered - vq_k4`` where both always succeed) is named as left out.
    """

    def measured(r, name):
        return r["disclosure"] is not None and r["contrasts"][name] is not None

    out: dict[str, Any] = {}
    lines = []
    for name, _, _ in CONTRASTS:
        use, over = _trend_rows([r for r in rows if measured(r, name)])
        tied = [r for r in use if not _se(r["contrasts"][name]) > 0]
        use = sorted((r for r in use if r not in tied), key=lambda r: r["disclosure"]["bits"])
        xs = [r["disclosure"]["bits"] for r in use]
        cs = [r["contrasts"][name] for r in use]
        t = trend(xs, [c.mean for c in cs], [_se(c) for c in cs])
        t.update(points=[r["point"].label for r in use], over=over)
        t["tied"] = [r["point"].label for r in tied]
        out[name] = t
        left = (
            " Left out, every seed tied (zero-width interval): "
            + ", ".join(
                f"{r['point'].short} ({number(r['contrasts'][name].mean, sign=True)})" for r in tied
            )
            + "."
            if tied
            else ""
        )
        if len(use) < 2 or not math.isfinite(t["slope"]):
            lines.append(
                f"`{name}`: fewer than two points at distinct disclosures with records, "
                f"a measurement and an interval over {over}, so no trend is stated.{left}"
            )
            continue
        verdict = _verdict(t)
        along = "; ".join(
            f"{r['point'].short} {number(r['disclosure']['bits'], 2)} bits: "
            f"{number(c.mean, sign=True)}"
            for r, c in zip(use, cs)
        )
        fit = _fit_note(t)
        a, b = next((a, b) for n, a, b in CONTRASTS if n == name)
        steps = against_least(use, a, b)
        t["against_least"] = [(r["point"].label, c.mean, c.low, c.high) for r, c in steps]
        pointwise = (
            f" Each point against the least disclosing one ({use[0]['point'].short}), paired "
            "by seed: "
            + "; ".join(
                f"{r['point'].short}: {interval(c.mean, c.low, c.high, sign=True)}"
                for r, c in steps
            )
            + "."
            if steps
            else ""
        )
        lines.append(
            f"`{name}` {verdict} over {over} ({t['n']} points): weighted slope "
            f"{number(t['slope'], sign=True)} per bit [{number(t['low'], sign=True)}, "
            f"{number(t['high'], sign=True)}] (by disclosure: {along}).{fit}{pointwise}{left}"
        )
    return lines, out


def same_outcome_seeds(per_point: Sequence[Mapping[int, float]]) -> tuple[int, int]:
    """``(same, n)``: of the ``n`` seeds every mapping holds, how many have one value at all.

    Each seed of a spec trains and is evaluated from its own key whatever the spec, so a seed
    whose evaluated success is the same at every knob value reached the same episode
    outcomes there: a sign that its learned behaviour does not depend on the knob.

    >>> same_outcome_seeds([{0: 0.5, 1: 0.25, 2: 1.0}, {0: 0.5, 1: 0.75}])
    (1, 2)
    """
    seeds = sorted(set.intersection(*(set(v) for v in per_point))) if per_point else []
    same = sum(len({v[s] for v in per_point}) == 1 for s in seeds)
    return same, len(seeds)


def _silence_text(
    rows: Sequence[Mapping[str, Any]], trends: Mapping[str, Any]
) -> tuple[list[str], dict[str, Any]]:
    """Whether the silent team's success follows the disclosure, and what that does to the
    reading of the contrasts' trends.

    ``vq_k4 - silence`` can fall with disclosure only if silence rises (or the code falls):
    the contact substitutes for the channel only where a learned silent receiver reads what
    it discloses. The fit is :func:`trend` of silence's mean success over the same choice of
    points as the contrasts (:func:`_trend_rows`), each with its t standard error; the sweep's
    points are also compared seed by seed (:func:`same_outcome_seeds`). Where either line does
    not fit its points (``fit_p`` < 0.05), the reading is made point by point instead
    (:func:`_read_together`).
    """
    have = [r for r in rows if r["disclosure"] is not None and r["success"]["silence"]]
    use, over = _trend_rows(have)
    use = sorted(
        (r for r in use if _se(r["success"]["silence"]) > 0), key=lambda r: r["disclosure"]["bits"]
    )
    ms = [r["success"]["silence"] for r in use]
    t = trend([r["disclosure"]["bits"] for r in use], [m.mean for m in ms], [_se(m) for m in ms])
    t.update(points=[r["point"].label for r in use], over=over)
    sweep = [r["values"]["silence"] for r in rows if r["point"].sweep and r["values"]["silence"]]
    same = same_outcome_seeds(sweep) if len(sweep) >= 2 else None
    t["same_outcome_seeds"] = same
    lines = []
    if len(use) < 2 or not math.isfinite(t["slope"]):
        return ["`silence` success: too few points for a trend over " + over + "."], t
    along = "; ".join(
        f"{r['point'].short} {number(r['disclosure']['bits'], 2)} bits: {number(m.mean)}"
        for r, m in zip(use, ms)
    )
    lines.append(
        f"`silence` success {_verdict(t)} over {over} ({t['n']} points): weighted slope "
        f"{number(t['slope'], sign=True)} per bit [{number(t['low'], sign=True)}, "
        f"{number(t['high'], sign=True)}] (by disclosure: {along}).{_fit_note(t)}"
    )
    if same is not None:
        lines.append(
            f"At the sweep's {len(sweep)} points with silence records, {same[0]} of {same[1]} "
            "seeds reach the same evaluated success at every point."
        )
    ref = use[0]
    base = ref["values"]["silence"]
    above = []
    for r in use[1:]:
        c = contrast(r["values"]["silence"], base)
        if c is not None:
            above.append((r, c))
    if above:
        lines.append(
            f"Against the point of least disclosure ({ref['point'].short}, "
            f"{number(ref['disclosure']['bits'], 2)} bits), paired by seed: "
            + "; ".join(
                f"{r['point'].short}: {interval(c.mean, c.low, c.high, sign=True)}"
                for r, c in above
            )
            + "."
        )
    gainers = [r for r, c in above if c.low > 0]
    t["gainers"] = [r["point"].label for r in gainers]
    gain = trends.get("vq_k4 - silence", {})
    if math.isfinite(gain.get("slope", math.nan)):
        code, quiet = _verdict(gain), _verdict(t)
        lines_fit = not (gain.get("fit_p", 1.0) < 0.05 or t.get("fit_p", 1.0) < 0.05)
        if not lines_fit:
            lines.append(_read_together(use, gainers, gain.get("against_least", [])))
        elif quiet.startswith("rises") and code.startswith("falls"):
            lines.append(
                "Read together: the silent team gains with disclosure and the code's value "
                "shrinks with it, the substitution of contact for channel that the paper's "
                "thesis predicts."
            )
        elif code.startswith("falls"):
            lines.append(
                f"Read together: `vq_k4 - silence` {code} while `silence` success {quiet}, so "
                "`vq_k4`'s own success moves with disclosure as well; the change in the "
                "channel's value is not the silent team's doing alone."
            )
        else:
            lines.append(_read_together(use, gainers, gain.get("against_least", [])))
    return lines, t


def _read_together(
    use: Sequence[Mapping[str, Any]],
    gainers: Sequence[Mapping[str, Any]],
    steps: Sequence[tuple[str, float, float, float]],
) -> str:
    """The reading of silence beside ``vq_k4 - silence`` where neither slope says
    substitution: per point, whether silence gained on the least disclosing point
    (``gainers``) and whether the code's value moved from that point's (``steps``, the
    :func:`against_least` comparisons of ``vq_k4 - silence`` by point label)."""
    by_label = {label: (m, lo, hi) for label, m, lo, hi in steps}

    def cells(rows):
        return "; ".join(
            f"{r['point'].short}: {interval(*by_label[r['point'].label], sign=True)}" for r in rows
        )

    out = []
    stepped = [r for r in gainers if r["point"].label in by_label]
    if stepped:
        fell = [r for r in stepped if by_label[r["point"].label][2] < 0]
        held = [r for r in stepped if r not in fell]
        where = ", ".join(r["point"].short for r in stepped)
        text = (
            f"Read together: where silent success rises above the least disclosing point's "
            f"({where}), `vq_k4 - silence`"
        )
        if fell:
            text += (
                f" is lower than that point's ({cells(fell)}): there the contact substitutes "
                "for part of the channel, the substitution the paper's thesis predicts"
            )
        if held:
            text += (
                f"{'; it' if fell else ''} is not distinguishable from that point's "
                f"({cells(held)}): there `vq_k4` gains about as much as silence"
            )
        out.append(text + ".")
    unused = [r for r in use if r not in gainers]
    top = max(r["disclosure"]["bits"] for r in unused)
    moved = [r for r in unused[1:] if r["point"].label in by_label]
    apart = [
        r for r in moved if not by_label[r["point"].label][1] <= 0 <= by_label[r["point"].label][2]
    ]
    value = (
        f"and the channel's value differs from the least disclosing point's at {cells(apart)}"
        if apart
        else "and the channel's value there is not distinguishable from the least disclosing "
        "point's"
    )
    ones = [r["disclosure"]["one_step"] for r in unused if r["disclosure"]["one_step"]]
    single = ""
    if ones:
        one = max(ones, key=lambda o: o["bits"])
        single = (
            " Nor is the networks' lack of memory what stops it: there a single "
            f"observation under the meter's probes already carries up to "
            f"{interval(one['bits'], *one['ci95'])} bits (step {one['step']}, probe "
            f"{one['probe']}), what a memoryless receiver could act on."
            if one["ci95"][0] > 0
            else " A single observation there carries no bits distinguishable from "
            "zero, so a memoryless receiver could not act on the disclosure."
        )
    lead = "At" if out else "Read together: at"
    out.append(
        f"{lead} the points where the silent team does not gain, the disclosure the meter "
        f"decodes (up to {number(top, 2)} bits) does not become silent success at this "
        f"budget, {value}. Measured disclosure is what a probe decodes from the contact, an "
        f"upper bound on what coupling can replace, not what a learner takes.{single}"
    )
    return " ".join(out)


def _silent_targets_text(
    rows: Sequence[Mapping[str, Any]], records: Sequence[Mapping[str, Any]], root: Path
) -> tuple[list[str], dict[str, Any]]:
    """How many targets each learned silent seed solves at each sweep point.

    On these arenas a seed's held-out success is the episode share of the set of targets its
    team solves (:mod:`empirics.analysis.targets`, from ``results/held_out_targets.json``), so
    a point's silent seeds fall into classes by that set. A mean that rises can then be told
    apart: every seed solving a little more, or some seeds solving every target (a receiver
    acting on the contact) while the rest keep what a parked receiver reaches.
    """
    from empirics.analysis.targets import read_counts, summarise_conditions

    doc = read_counts(root / "held_out_targets.json")
    sweep = [r for r in rows if r["point"].sweep and r["values"]["silence"]]
    if not doc or not sweep:
        return [], {}
    cells, out = [], {}
    for r in sorted(sweep, key=lambda r: (r["disclosure"] or {"bits": math.nan})["bits"]):
        p = r["point"]
        mine = [
            rec
            for rec in records
            if rec["spec"] == p.spec
            and rec["arena"] == p.arena
            and rec["condition"] == "silence"
            and int(rec["seed"]) in r["values"]["silence"]
            and int(rec["steps"]) == _spec_steps(p.spec)
        ]
        sm = summarise_conditions(doc, mine).get((p.spec, p.arena, "silence"))
        if sm is None:
            continue
        by_size = _seeds_by_size(sm["per_seed"].values())
        out[p.label] = {"n": sm["n"], "by_size": by_size}
        parts = []
        for size, (n, named) in sorted(by_size.items(), key=lambda kv: -kv[0]):
            if size < 0:
                parts.append(f"{n} solve a number of targets their success leaves open")
                continue
            what = "every target" if size == 4 else f"{_NUMBERS.get(size, str(size))}"
            top = max(named.items(), key=lambda kv: kv[1], default=None)
            also = (
                f" ({'all' if top[1] == n else f'{top[1]} of them'} {_target_set(top[0])})"
                if top is not None and 0 < size < 4
                else ""
            )
            parts.append(f"{n} solve {what}{also}")
            parked = (r["pivot"] or {}).get("reached")
            if top is not None and parked and top[0] == tuple(parked):
                parts[-1] += ", the targets a parked receiver reaches there"
        cells.append(f"{p.short}: " + ", ".join(parts))
    if not cells:
        return [], out
    return [
        "Seed by seed, the targets each learned silent team solves (`results/held_out_targets"
        ".json`; a seed's held-out success is the episode share of the targets it solves): "
        + "; ".join(cells)
        + "."
    ], out


_NUMBERS = {0: "none", 1: "one", 2: "two", 3: "three"}


def _seeds_by_size(
    per_seed: Iterable[Sequence[Sequence[int]]],
) -> dict[int, tuple[int, dict[tuple[int, ...], int]]]:
    """Seeds grouped by how many targets they solve: ``size -> (seeds, {set: seeds whose
    only consistent set it is})``; ``-1`` collects seeds whose consistent sets differ in
    size (or that none explains).

    >>> _seeds_by_size([[[2, 3]], [[2, 3]], [[0, 3], [1, 2]], [[0, 1, 2, 3]], [[0], [1, 2]]])
    {2: (3, {(2, 3): 2}), 4: (1, {(0, 1, 2, 3): 1}), -1: (1, {})}
    """
    out: dict[int, tuple[int, dict[tuple[int, ...], int]]] = {}
    for options in per_seed:
        sizes = {len(o) for o in options}
        size = sizes.pop() if len(sizes) == 1 else -1
        n, named = out.get(size, (0, {}))
        if size >= 0 and len(options) == 1:
            key = tuple(options[0])
            named = {**named, key: named.get(key, 0) + 1}
        out[size] = (n + 1, named)
    return out


def _target_set(targets: Sequence[int]) -> str:
    """``targets 0, 1`` / ``every target`` / ``none``."""
    if not targets:
        return "none"
    if len(targets) == 4:
        return "every target"
    return (
        "target " + str(targets[0])
        if len(targets) == 1
        else "targets " + ", ".join(map(str, targets))
    )


def _spec_steps(spec: str) -> int:
    from empirics.experiments.specs import SPECS

    return SPECS[spec].steps


def _listening_text(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """What a silent scripted team that reads the contact reaches, against learned silence.

    A point's listening team (:mod:`empirics.analysis.listening`) is an achieved success
    without a channel, so where its Wilson interval lies wholly above learned silence's
    t-interval the arena lets a silent team do better than PPO's does: the shortfall there is
    the learner's, as the scripted follower shows on the rigid arena."""
    both = [r for r in rows if r["listening"] is not None and r["success"]["silence"]]
    if not both:
        return []
    both = sorted(both, key=lambda r: (r["disclosure"] or {"bits": math.nan})["bits"])
    cells, short, below = [], [], []
    for r in both:
        h, m = r["listening"], r["success"]["silence"]
        cells.append(
            f"{r['point'].short}: {interval(h['success'], *h['ci95'])} against "
            f"{interval(m.mean, m.low, m.high)} ({_why(h)})"
        )
        if h["ci95"][0] > m.high:
            short.append(r["point"].short)
        elif h["ci95"][1] < m.low:
            below.append((r["point"].short, h))
    lines = [
        "A team without a channel that reads the target off the contact once and then acts "
        "on its guess (`ratebound arena listening`, `results/listening.json`: the receiver "
        "decodes one observation with the meter's one-observation decoder, the sender pauses "
        "as long as it listened, and where no read's predicted success on the training "
        "episodes beats one fixed guess the team guesses; a held-out success, Wilson 95%), "
        "against learned `silence`: " + "; ".join(cells) + "."
    ]
    if short:
        lines.append(
            "Where the scripted team's interval lies above learned silence's ("
            + ", ".join(short)
            + "), the contact carries target information a silent team can act on and PPO's "
            "silent team does not: there the flat silence is a learning shortfall, not a "
            "property of the arena."
        )
    else:
        lines.append(
            "Nowhere does the scripted team's interval lie above learned silence's, so the "
            "committed points do not show a silent team reaching more than PPO's does."
        )
    if below:
        lines.append(
            "Where it lies below ("
            + "; ".join(f"{p}: {_why(h, True)}" for p, h in below)
            + "), one read and a fixed schedule do worse than PPO's silent team; the scripted "
            "team is a lower bound on what a silent team reaches, so those points bound "
            "nothing."
        )
    return lines


def _why(h: Mapping[str, Any], long: bool = False) -> str:
    """What explains a listening team's success: the fixed guess's share of episodes, or the
    decoding accuracy and the schedule's own success with the true target."""
    if h["fixed_guess"]:
        return f"one fixed guess, right on {number(h['accuracy'])} of episodes: no read paid"
    decoding = f"decoding {number(h['accuracy'])}"
    schedule = f"schedule {number(h['schedule_success'])}"
    if long:
        return f"{schedule} with the true target, {decoding}"
    return f"{decoding}, {schedule}"


def _pivot_text(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """What a silent scripted team that reads nothing reaches, against learned silence.

    The pivot team (:mod:`empirics.analysis.pivot`) parks the receiver at one point in every
    episode, so its success takes no information at all: where learned silence's t-interval
    lies wholly above the pivot team's Wilson interval, the learned team does more than that
    (it reads the disclosure, or swings better); where it lies wholly below, it misses a
    strategy the arena allows without any information; where they overlap, learned silence's
    level is what parking the receiver reaches."""
    both = [r for r in rows if r.get("pivot") is not None and r["success"]["silence"]]
    if not both:
        return []
    both = sorted(both, key=lambda r: (r["disclosure"] or {"bits": math.nan})["bits"])
    cells, groups = [], {"above": [], "below": [], "level": []}
    for r in both:
        v, m = r["pivot"], r["success"]["silence"]
        reached = ", ".join(str(t) for t in v["reached"]) or "none"
        cells.append(
            f"{r['point'].short}: {interval(v['success'], *v['ci95'])} (targets {reached}) "
            f"against {interval(m.mean, m.low, m.high)}"
        )
        side = "above" if m.low > v["ci95"][1] else "below" if m.high < v["ci95"][0] else "level"
        groups[side].append(r["point"].short)
    lines = [
        "A team without a channel that reads nothing (`ratebound arena pivot`, "
        "`results/pivot.json`: the receiver parks at one point in every episode and the "
        "informed sender swings the bar about it, the strategy the geometric ceiling bounds, "
        "run in the physics), against learned `silence`: " + "; ".join(cells) + "."
    ]
    said = {
        "level": "learned silence is what parking the receiver reaches, which takes no information",
        "above": "learned silence does more than parking the receiver: it acts on what the "
        "contact discloses or swings further",
        "below": "learned silence falls short of a strategy that needs no information: a "
        "learning shortfall",
    }
    for side in ("level", "above", "below"):
        if groups[side]:
            lines.append(f"At {', '.join(groups[side])}, {said[side]}.")
    return lines


def _tour_text(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """What a team that knows nothing reaches, against learned silence and the channels.

    The tour team (:mod:`empirics.analysis.tour`) reads neither the target nor the contact,
    so its success is a floor under every condition at its point. Each condition's
    t-interval is compared with the tour's Wilson interval: wholly below it is a learning
    shortfall, since a strategy that needs no information does better; and where
    ``engineered`` is not above the tour, the task needs no information within its horizon,
    so a channel there changes how fast the bar arrives, not whether it does. Where the bar
    lifted and held still drops in at least half the episodes, the grip's lifetime is what
    limits the tour there; and each point's mean return is set beside the learned
    conditions', which is what the learners maximise."""
    both = [r for r in rows if r.get("tour") is not None]
    if not both:
        return []
    both = sorted(both, key=lambda r: (r["disclosure"] or {"bits": math.nan})["bits"])
    cells, below, floor = [], {c: [] for c in CONDITIONS}, []
    for r in both:
        v = r["tour"]
        cells.append(f"{r['point'].short}: {interval(v['success'], *v['ci95'])}")
        for c in CONDITIONS:
            m = r["success"][c]
            if m is not None and m.high < v["ci95"][0]:
                below[c].append(r["point"].short)
        m = r["success"]["engineered"]
        if m is not None and not m.low > v["ci95"][1]:
            floor.append(r["point"].short)
    lines = [
        "A team that knows nothing (`ratebound arena tour`, `results/tour.json`: both hands "
        "carry the bar along one fixed loop past every target in turn, and the first target "
        "reached ends the episode): " + "; ".join(cells) + "."
    ]
    for c in CONDITIONS:
        if below[c]:
            lines.append(
                f"At {', '.join(below[c])}, learned `{c}` lies wholly below it: a learning "
                "shortfall, not a limit of the channel."
            )
    if floor:
        lines.append(
            f"At {', '.join(floor)}, `engineered` is not above it: within the horizon the task "
            "needs no information, so a channel there buys speed (the return), not success."
        )
    for r in both:
        held = r["tour"].get("hold")
        if held is not None and held[0] >= 0.5:
            lines.append(
                f"At {r['point'].short} the bar lifted and held still drops in "
                f"{number(held[0])} of episodes (mean length {held[1]:.1f} steps): there the "
                "grip's own lifetime, not the loop, limits the tour."
            )
    paid, trade, miss = [], [], []
    for r in both:
        got = {c: r["mean_return"][c] for c in CONDITIONS if r["mean_return"][c] is not None}
        if "return" not in r["tour"] or not got:
            continue
        paid.append(
            f"{r['point'].short}: tour {r['tour']['return']:.3f}, "
            + ", ".join(f"`{c}` {v:.3f}" for c, v in got.items())
        )
        for c in below:
            if r["point"].short in below[c] and c in got:
                side = trade if got[c] > r["tour"]["return"] else miss
                side.append(f"`{c}` at {r['point'].short}")
    if paid:
        lines.append(
            "The learners maximise the team's return, not its success, and the tour's detours "
            "cost progress reward and step cost. Mean held-out return (tour, then each "
            "learned condition's mean over seeds): " + "; ".join(paid) + "."
        )
    if miss:
        lines.append(
            f"Of the conditions below the tour's success, {', '.join(miss)} also return less "
            "than it: the tour is better on the learner's own objective, so the shortfall is "
            "the search's."
        )
    if trade:
        lines.append(
            f"{', '.join(trade)} return more than the tour while succeeding less: under the "
            "reward, arriving sooner in most episodes is worth missing some, so that "
            "shortfall is the reward's trade as much as the search's."
        )
    return lines


def _pivot_cell(v: Mapping[str, Any] | None) -> str:
    if v is None:
        return "not measured"
    reached = ", ".join(str(t) for t in v["reached"]) or "none"
    return f"{interval(v['success'], *v['ci95'])} (targets {reached})"


def _listening_cell(h: Mapping[str, Any] | None) -> str:
    if h is None:
        return "not measured"
    how = "fixed guess" if h["fixed_guess"] else f"{h['probe']}, step {h['step']}"
    return f"{interval(h['success'], *h['ci95'])} ({how})"


def _one_step_cell(d: Mapping[str, Any] | None) -> str:
    one = None if d is None else d["one_step"]
    if one is None:
        return "not measured"
    return f"{interval(one['bits'], *one['ci95'])} (step {one['step']}, {one['probe']})"


def coupling_section(
    records: Sequence[Mapping[str, Any]], results_root: Path | None = None, n_boot: int = 5_000
) -> tuple[list[str], dict]:
    """The markdown lines of the issue-47 §2 section and its tables (see the module doc).

    ``records``: the ledger's; ``results_root``: the results directory (default the
    repository's ``results/``). ``n_boot`` is unused (the intervals are t-intervals and the
    disclosure's own bootstrap), kept for the section-provider interface.
    """
    from empirics.experiments.specs import COUPLING_NOISE, SWEEPS

    root = Path(results_root) if results_root is not None else _REPO / "results"
    measurements = read_measurements(root)
    heard = read_measurements(root, "listening")
    parked = read_measurements(root, "pivot")
    toured = read_measurements(root, "tour")
    rows = [
        _point_table(p, records, measurements, heard, parked, toured) for p in coupling_points()
    ]
    lines = [
        "## Communication value along the coupling axis (issue 47; not a paper experiment)",
        "",
        "The x axis is measured disclosure: bits about the target that reach the blind "
        "receiver through the physics alone (`results/disclosure.json`, bootstrap 95% "
        "interval). The y axis holds paired contrasts over seeds with 95% t-intervals: "
        "`vq_k4 - silence` (what a learned 2-bit code adds) and `engineered - vq_k4` (what it "
        "leaves at matched rate). The sweep trains the paper's partial arena at the knob "
        f"values of spec family `{SWEEP}` ({', '.join(f'`{s}`' for s in SWEEPS[SWEEP])}), "
        f"with the receiver's encoder noise at {COUPLING_NOISE:g} m; the `main` spec's arenas "
        "are points on the same axis.",
        "",
    ]
    table = []
    for r in rows:
        p, d = r["point"], r["disclosure"]
        dcell = (
            "not measured"
            if d is None
            else (
                f"{number(d['bits'])} [{number(d['ci95'][0])}, {number(d['ci95'][1])}] "
                f"({d['episodes']} episodes, {d['device']})"
            )
        )
        cells = []
        for name, _, _ in CONTRASTS:
            c = r["contrasts"][name]
            cells.append(
                "no records"
                if c is None
                else f"{interval(c.mean, c.low, c.high, sign=True)} (n={c.n})"
            )
        n = ", ".join(f"{c} {k}" for c, k in r["n"].items())
        table.append([p.label, f"`{p.spec}` / `{p.arena}`", dcell, *cells, n])
    lines += markdown_table(
        [
            "point",
            "spec / arena",
            "disclosure (bits)",
            *[f"`{n}`" for n, _, _ in CONTRASTS],
            "seeds recorded",
        ],
        table,
    )
    knob = knob_measurements(measurements, COUPLING_NOISE)
    if knob:
        lines += [
            f"The knob values were chosen from these measurements alone, before any learning run "
            f"on them (the paper's partial arena, receiver encoder noise {COUPLING_NOISE:g} m): "
            + "; ".join(
                f"backdrive {b:g}: {interval(e['bits'], *e['ci95'])} ({e['episodes']} episodes)"
                for b, _, e in knob
            )
            + ".",
            "",
        ]
    missing = [r["point"].spec for r in rows if r["point"].sweep and not any(r["n"].values())]
    if missing:
        lines += [
            "No records yet for the sweep's points "
            + ", ".join(f"`{s}`" for s in missing)
            + " (`ratebound sweep plan --spec coupling --commands`).",
            "",
        ]
    unmeasured = [r["point"].label for r in rows if r["disclosure"] is None]
    if unmeasured:
        lines += ["No disclosure measurement for: " + "; ".join(unmeasured) + ".", ""]
    text, trends = _trend_text(rows)
    lines += ["**What the committed points show.** " + " ".join(text), ""]
    lines += [
        "Success by condition at each point (mean over seeds, 95% t-interval), the parts of "
        "the contrasts above. *One observation* is the meter's bound for the single best "
        "observation of its probe (the trainer's networks are memoryless, so it bounds what "
        "a learned receiver's action at one step can carry), beside the history's. *Listening "
        "team* is a scripted team without a channel that acts on one decoded observation, "
        "*pivot team* one that reads nothing, *tour team* one that knows nothing (all three "
        "below):",
        "",
    ]
    lines += markdown_table(
        [
            "point",
            "disclosure (bits)",
            "one observation (bits)",
            "listening team (no channel)",
            "pivot team (no channel)",
            "tour team (no channel)",
            *[f"`{c}`" for c in CONDITIONS],
        ],
        [
            [
                r["point"].label,
                "—" if r["disclosure"] is None else number(r["disclosure"]["bits"]),
                _one_step_cell(r["disclosure"]),
                _listening_cell(r["listening"]),
                _pivot_cell(r["pivot"]),
                _pivot_cell(r["tour"]),
                *(
                    "no records"
                    if r["success"][c] is None
                    else f"{interval(m.mean, m.low, m.high)} (n={m.n})"
                    for c in CONDITIONS
                    for m in (r["success"][c],)
                ),
            ]
            for r in rows
        ],
    )
    quiet, trends["silence"] = _silence_text(rows, trends)
    by_seed, trends["silent_targets"] = _silent_targets_text(rows, records, root)
    quiet += by_seed
    quiet += _listening_text(rows)
    quiet += _pivot_text(rows)
    lines += ["**Does the silent team read the disclosure?** " + " ".join(quiet), ""]
    toured_text = _tour_text(rows)
    if toured_text:
        lines += ["**What a team that knows nothing reaches.** " + " ".join(toured_text), ""]
    return lines, {"points": rows, "trend": trends}


# --------------------------------------------------------------------------- the figure
def coupling_figure(tables: Mapping[str, Any]):
    """Three panels over measured disclosure (bits): ``vq_k4 - silence`` and ``engineered -
    vq_k4``, each point with its disclosure interval (x) and 95% contrast interval (y), and
    the conditions' success along the knob (:func:`_draw_success`). The
    sweep's points are joined in knob order; the ``main`` spec's are labelled markers. A point
    without records is marked on the axis as such, one without a measurement is left out (and
    said so in the section)."""
    from empirics.analysis.figures import plt

    fig, axes = plt.subplots(1, 3, figsize=(16.5, 3.8), sharex=True)
    rows = [r for r in tables["points"] if r["disclosure"] is not None]
    _draw_success(axes[2], rows)
    for ax, (name, _, _) in zip(axes, CONTRASTS):
        sweep_x, sweep_y = [], []
        for r in rows:
            d, c, p = r["disclosure"], r["contrasts"][name], r["point"]
            x = d["bits"]
            if c is None:
                ax.plot([x], [0], marker="x", color="0.5", ls="none")
                ax.annotate(
                    "no records",
                    (x, 0),
                    fontsize=6,
                    color="0.4",
                    rotation=90,
                    xytext=(0, 4),
                    textcoords="offset points",
                    ha="center",
                )
                continue
            xerr = [[x - d["ci95"][0]], [d["ci95"][1] - x]]
            yerr = [[c.mean - c.low], [c.high - c.mean]]
            style = (
                dict(marker="o", color="tab:blue")
                if p.sweep
                else dict(marker="s", color="tab:orange")
            )
            ax.errorbar([x], [c.mean], xerr=xerr, yerr=yerr, capsize=3, ls="none", **style)
            if p.sweep:
                sweep_x.append(x)
                sweep_y.append(c.mean)
            else:
                right = x > 1.0  # labels point inwards, so they stay inside the axes
                ax.annotate(
                    p.short,
                    (x, c.mean),
                    fontsize=7,
                    xytext=(-5 if right else 5, 3),
                    textcoords="offset points",
                    ha="right" if right else "left",
                )
        knob = sorted(
            (_knob_value(r["point"]), r["disclosure"]["bits"], r["contrasts"][name].mean)
            for r in rows
            if r["point"].arena in _knob_arenas() and r["contrasts"][name] is not None
        )
        if len(knob) > len(sweep_x) and len(knob) >= 2:  # main's ends join the sweep's points
            ax.plot(
                [k[1] for k in knob],
                [k[2] for k in knob],
                color="0.6",
                lw=0.8,
                ls="--",
                label="partial arena along the knob (ends noise-free)",
            )
        if sweep_x:
            ax.plot(sweep_x, sweep_y, color="tab:blue", lw=1, label="coupling sweep (knob order)")
        ax.plot([], [], marker="s", color="tab:orange", ls="none", label="main spec's arenas")
        ax.legend(fontsize=7, loc="best")
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xlim(-0.1, 2.1)
        ax.set_xlabel("measured disclosure (bits)")
        ax.set_ylabel(name)
    axes[2].set_xlabel("measured disclosure (bits)")
    axes[0].set_title("what a learned 2-bit code adds")
    axes[1].set_title("what it leaves at matched rate")
    fig.tight_layout()
    return fig


def _draw_success(ax, rows: Sequence[Mapping[str, Any]]) -> None:
    """Each condition's success (mean, 95% t-interval) at the knob's arena's points (the
    sweep's and ``main``'s noise-free ends), joined in knob order: the parts of the two
    contrasts, where a flat ``silence`` line shows the disclosure left unused; beside them,
    dashed, the listening team's held-out success where ``listening.json`` measures it, and
    dotted the pivot team's (reads nothing) where ``pivot.json`` does, dash-dotted the tour
    team's (knows nothing) where ``tour.json`` does."""
    knob = sorted(
        (r for r in rows if r["point"].arena in _knob_arenas()),
        key=lambda r: _knob_value(r["point"]),
    )
    for cond, color in zip(CONDITIONS, ("tab:green", "tab:blue", "tab:red")):
        have = [(r["disclosure"]["bits"], r["success"][cond]) for r in knob if r["success"][cond]]
        if not have:
            continue
        xs, ms = [x for x, _ in have], [m for _, m in have]
        yerr = [[m.mean - m.low for m in ms], [m.high - m.mean for m in ms]]
        ax.errorbar(xs, [m.mean for m in ms], yerr=yerr, marker="o", capsize=3, lw=1,
                    color=color, label=cond)  # fmt: skip
    scripted = (  # the silent scripted teams: one decoded observation; nothing read at all
        ("listening", "s", "--", "tab:gray", "listening team (scripted)"),
        ("pivot", "^", ":", "tab:brown", "pivot team (scripted)"),
        ("tour", "v", "-.", "tab:olive", "tour team (scripted)"),
    )
    for key, marker, ls, color, label in scripted:
        got = [(r["disclosure"]["bits"], r[key]) for r in knob if r.get(key)]
        if not got:
            continue
        xs, hs = [x for x, _ in got], [h for _, h in got]
        yerr = [
            [h["success"] - h["ci95"][0] for h in hs],
            [h["ci95"][1] - h["success"] for h in hs],
        ]
        ax.errorbar(xs, [h["success"] for h in hs], yerr=yerr, marker=marker, capsize=3, lw=1,
                    ls=ls, color=color, label=label)  # fmt: skip
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success")
    ax.set_title("success along the knob (knob order)")
    if ax.containers:
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))  # off the data


def draw_coupling_figure(tables: Mapping[str, Any], out_dir: Path) -> Path:
    """Write :func:`coupling_figure` as ``out_dir/coupling_axis.png``; returns the path."""
    from empirics.analysis import figures

    return figures.save(coupling_figure(tables), Path(out_dir) / "coupling_axis.png")
