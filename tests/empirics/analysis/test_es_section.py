"""The second-learner section (:mod:`empirics.analysis.es_section`): rows per arena, learner
and budget, paired contrasts by seed, one Holm family, and computed sentences."""

from __future__ import annotations

import json

import numpy as np
import pytest

from empirics.analysis import stats
from empirics.analysis.es_section import es_section, rows_of


def _records(spec, arena, condition, values, steps=15_000_000):
    return [
        {"spec": spec, "arena": arena, "condition": condition, "seed": s, "success": v,
         "steps": steps}
        for s, v in enumerate(values)
    ]  # fmt: skip


RNG = np.random.default_rng(0)
ENG = [1.0] * 10
VQ = list(np.clip(0.6 + 0.1 * RNG.standard_normal(10), 0, 1))
SIL = list(np.clip(0.5 + 0.1 * RNG.standard_normal(10), 0, 1))


def test_rows_split_learners_and_budgets():
    """Each (arena, spec, budget) is its own row; records of other specs are ignored."""
    recs = (
        _records("es_main", "bimanual_pc", "vq_k4", VQ)
        + _records("es_main", "bimanual_pc", "vq_k4", VQ, steps=3_000_000)
        + _records("main", "bimanual_pc", "vq_k4", VQ)
        + _records("warmstart", "bimanual_pc", "vq_k4", VQ)
    )
    rows = rows_of(recs)
    assert [(r.learner, r.steps) for r in rows] == [
        ("PPO", 15_000_000),
        ("ES", 3_000_000),
        ("ES", 15_000_000),
    ]
    assert rows[2].success["vq_k4"][3] == pytest.approx(VQ[3])
    assert rows[2].success["silence"] == {}


def test_contrasts_are_paired_by_seed_and_holm_adjusted(tmp_path):
    """The table's contrasts equal stats.paired_contrast on the shared seeds, and the p
    values shown are Holm-adjusted over every contrast of the table."""
    recs = (
        _records("es_main", "bimanual_pc", "engineered", ENG)
        + _records("es_main", "bimanual_pc", "vq_k4", VQ)
        + _records("es_main", "bimanual_pc", "silence", SIL[:6])  # 6 shared seeds
        + _records("main", "bihumanoid", "vq_k4", VQ)
        + _records("main", "bihumanoid", "silence", SIL)
    )
    lines, tables = es_section(recs, tmp_path)
    es = next(r for r in tables["rows"] if r["learner"] == "ES")
    c = stats.paired_contrast(VQ[:6], SIL[:6])
    assert es["vq_k4 − silence"]["n"] == 6
    assert es["vq_k4 − silence"]["mean"] == pytest.approx(c.mean)
    raw = [
        stats.paired_contrast(ENG, VQ).p,
        c.p,
        stats.paired_contrast(VQ, SIL).p,
    ]
    adj = stats.holm(raw)
    assert es["engineered − vq_k4"]["p_holm"] == pytest.approx(adj[0])
    assert es["vq_k4 − silence"]["p_holm"] == pytest.approx(adj[1])
    text = "\n".join(lines)
    assert "ES at 15 M steps: engineered − vq_k4" in text
    assert "a shortfall remains" in text
    assert "bimanual_pc PPO (spec `long`)" in text  # a planned row not yet run


def test_reading_follows_the_numbers(tmp_path):
    """Where ES matches engineered the sentence says no shortfall, not a fixed phrase."""
    recs = _records("es_main", "bimanual_pc", "engineered", [1.0, 0.9, 1.0, 0.8]) + _records(
        "es_main", "bimanual_pc", "vq_k4", [0.9, 1.0, 0.8, 1.0]
    )
    lines, _ = es_section(recs, tmp_path)
    assert "no shortfall distinguishable from 0" in "\n".join(lines)


def test_throughput_line_reads_gpu_benchmarks_only(tmp_path):
    """A GPU benchmark file gives one line with its ratio; a CPU one is left out."""
    bench = tmp_path / "benchmarks"
    bench.mkdir()
    doc = {
        "arena": "bimanual_pc", "condition": "vq_k4", "n_seeds": 10, "device": "gpu:X",
        "ratio_es_over_ppo": 0.5,
        "es": {"steps_per_s": 1e5, "population": 8, "ratio_over_physics": 0.7, "n_envs_total": 80},
        "ppo": {"steps_per_s": 2e5, "ratio_over_physics": 0.6, "n_envs_total": 160},
    }  # fmt: skip
    (bench / "es_vs_ppo_gpu.json").write_text(json.dumps(doc))
    (bench / "es_vs_ppo_cpu.json").write_text(json.dumps({**doc, "device": "cpu"}))
    lines, _ = es_section(_records("es_main", "bimanual_pc", "vq_k4", VQ), tmp_path)
    hits = [line for line in lines if "ES / PPO" in line]
    assert len(hits) == 1 and "0.50" in hits[0] and "gpu:X" in hits[0]


def test_no_records(tmp_path):
    """Without any record the section says so."""
    lines, tables = es_section([], tmp_path)
    assert "No records yet." in lines and tables == {"rows": []}


def test_longer_budget_borrows_engineered_from_the_paper_budget(tmp_path):
    """Spec `long` trains vq_k4 and silence only: its matched-rate contrast pairs them with
    main's engineered seeds of the same arena, and the row says it borrowed."""
    recs = (
        _records("main", "bimanual_pc", "engineered", ENG)
        + _records("main", "bimanual_pc", "vq_k4", SIL)  # a paper-budget row of its own
        + _records("long", "bimanual_pc", "vq_k4", VQ[:5], steps=60_000_000)
        + _records("long", "bimanual_pc", "silence", SIL[:5], steps=60_000_000)
    )
    rows = rows_of(recs)
    long_row = next(r for r in rows if r.spec == "long")
    assert long_row.borrowed == (("engineered", "main"),)
    assert long_row.borrowed_text() == ["engineered <- main"]
    assert sorted(long_row.success["engineered"]) == list(range(10))
    _, tables = es_section(recs, tmp_path)
    entry = next(r for r in tables["rows"] if r["spec"] == "long")
    c = stats.paired_contrast(ENG[:5], VQ[:5])
    assert entry["engineered − vq_k4"]["n"] == 5
    assert entry["engineered − vq_k4"]["mean"] == pytest.approx(c.mean)
    main_row = next(r for r in rows if r.spec == "main")
    assert main_row.borrowed == ()  # main trains engineered itself


def test_es_longer_budget_borrows_from_es_runs_not_ppo_ones():
    """ES's `long` runs (spec es_long) take the engineered sender from ES's paper-budget runs
    (es_main), never from PPO's: with both on record, the row pairs ES's own seeds."""
    recs = (
        _records("main", "bimanual_pc", "engineered", [0.0] * 10)
        + _records("es_main", "bimanual_pc", "engineered", ENG)
        + _records("es_long", "bimanual_pc", "vq_k4", VQ, steps=60_000_000)
    )
    es_long = next(r for r in rows_of(recs) if r.spec == "es_long")
    assert es_long.borrowed == (("engineered", "es_main"),)
    assert [es_long.success["engineered"][s] for s in range(10)] == ENG


@pytest.mark.parametrize(
    ("es_values", "phrase"),
    [([0.2] * 5 + [0.3] * 5, "finds less"), ([1.0] * 10, "finds more"), (None, "not distinguish")],
)
def test_learners_compared_follows_the_paired_difference(tmp_path, es_values, phrase):
    """The sentence on ES against PPO is chosen by the sign of the paired interval; where it
    straddles 0 it says how far either way the interval reaches, not that they are equal."""
    ppo = [0.5, 0.6, 0.7, 0.8, 0.9, 0.5, 0.6, 0.7, 0.8, 0.9]
    es = es_values if es_values is not None else [v + d for v, d in zip(ppo, [0.1, -0.1] * 5)]
    recs = _records("main", "bimanual_pc", "vq_k4", ppo) + _records(
        "es_main", "bimanual_pc", "vq_k4", es
    )
    lines, _ = es_section(recs, tmp_path)
    hit = [line for line in lines if "ES's vq_k4 minus PPO's" in line]
    assert len(hit) == 1 and phrase in hit[0]
    if es_values is None:
        c = stats.paired_contrast(es, ppo)
        assert f"up to {-c.low:.3f} less than PPO or {c.high:.3f} more" in hit[0]


def _curved(records, rise_per_10m, noise=0.002):
    """``records`` with a 16-point training curve each, rising ``rise_per_10m`` per 10 M steps
    (plus a little seed noise) to its budget."""
    rng, out = np.random.default_rng(1), []
    for r in records:
        x = np.linspace(0, r["steps"], 16)
        y = 0.3 + rise_per_10m * x / 1e7 + noise * rng.standard_normal(16)
        out.append({**r, "train_success_curve": [[float(a), float(b)] for a, b in zip(x, y)]})
    return out


def test_a_curve_still_rising_at_the_paper_budget_is_what_chooses_the_longer_one(tmp_path):
    """Over the last third of the budget, an ES curve rising 0.1 per 10 M steps has its
    slope's interval above 0 and is named still rising, which gives the longer budget's
    reason (60 M, 4 x); a flat one is not named; once the longer runs are flat, the section
    says the budget reaches ES's flat part. A borrowed condition's curve is never read."""
    from empirics.analysis.es_section import tail_slope

    rising = _curved(_records("es_main", "bimanual_pc", "vq_k4", VQ), 0.1)
    flat = _curved(_records("es_main", "bimanual_pc", "silence", SIL), 0.0)
    assert all(tail_slope(r["train_success_curve"]) > 0.05 for r in rising)
    lines, _ = es_section(rising + flat, tmp_path)
    (text,) = [line for line in lines if line.startswith("How long is long enough")]
    assert "ES's vq_k4 still rises at the paper's budget" in text
    assert "the longer budget is 60 M steps (4 x, spec `long`)" in text
    long = _curved(_records("es_long", "bimanual_pc", "vq_k4", VQ, steps=60_000_000), 0.0)
    long += _curved(_records("main", "bimanual_pc", "engineered", ENG), 5.0)  # lent to `long`
    lines, _ = es_section(rising + flat + long, tmp_path)
    (text,) = [line for line in lines if line.startswith("How long is long enough")]
    assert "At 60 M, no ES curve still rises" in text
    assert "PPO at 15 M: engineered" in text  # main's own row reads its own curve


def test_the_sanity_row_says_whether_es_reaches_ppo_where_nothing_is_coupled(tmp_path):
    """On uav_ugv at the paper's budget, ES minus PPO paired by seed per condition: equal
    successes read as reaching what PPO does; ES below PPO at one condition names that
    condition, the gap as the search's before any coupling, and reads its curve's end: flat
    there says a longer budget is not what closes it, rising says part of it is budget."""
    ppo = [0.5, 0.6, 0.7, 0.8, 0.9, 0.5, 0.6, 0.7, 0.8, 0.9]
    recs = _records("main", "uav_ugv", "vq_k4", ppo)
    same = recs + _records(
        "es_main", "uav_ugv", "vq_k4", [v + d for v, d in zip(ppo, [0.01, -0.01] * 5)]
    )
    lines, _ = es_section(same, tmp_path)
    (hit,) = [line for line in lines if line.startswith("The sanity row")]
    assert "ES reaches about what PPO does where nothing is coupled" in hit
    below = [v - 0.3 + 0.01 * (-1) ** i for i, v in enumerate(ppo)]
    for rise, phrase in [(0.0, "does not rise distinguishably"), (0.2, "still rises")]:
        es = _curved(_records("es_main", "uav_ugv", "vq_k4", below), rise)
        lines, _ = es_section(recs + es, tmp_path)
        (hit,) = [line for line in lines if line.startswith("The sanity row")]
        c = stats.paired_contrast(below, ppo)
        assert f"vq_k4 {c.mean:+.3f} [{c.low:+.3f}, {c.high:+.3f}] (n=10)" in hit
        assert "ES falls short of PPO at vq_k4 where nothing is coupled" in hit
        assert phrase in hit


def test_the_modules_examples_hold():
    """The docstring examples of ``es_section`` (a borrowed condition's display form) hold."""
    import doctest

    from empirics.analysis import es_section

    result = doctest.testmod(es_section)
    assert result.attempted > 0 and result.failed == 0


def _budget_paragraph(lines):
    return next(line for line in lines if line.startswith("What the longer budget changes"))


def test_the_longer_budget_is_read_against_the_paper_budget_on_the_same_seeds(tmp_path):
    """Where the longer row repeats the paper row's first seeds, nothing moves, the
    shortfall reads alike at both budgets on those seeds, and the section names the seeds
    (10 against 25), not the budget, as what differs between the table's rows."""
    vq = list(np.clip(0.7 + 0.2 * RNG.standard_normal(25), 0, 1))
    sil = list(np.clip(0.5 + 0.1 * RNG.standard_normal(25), 0, 1))
    recs = (
        _records("main", "bimanual_pc", "engineered", [1.0] * 25)
        + _records("main", "bimanual_pc", "vq_k4", vq)
        + _records("main", "bimanual_pc", "silence", sil)
        + _records("long", "bimanual_pc", "vq_k4", vq[:10], steps=60_000_000)
        + _records("long", "bimanual_pc", "silence", sil[:10], steps=60_000_000)
    )
    lines, _ = es_section(recs, tmp_path)
    text = _budget_paragraph(lines)
    assert "PPO on bimanual_pc, 60 M minus 15 M" in text
    assert "vq_k4 +0.000 [+0.000, +0.000] (n=10; 0 higher, 0 lower, 10 unchanged)" in text
    changes = text.split("(paired by seed): ")[1].split(". ")[0]
    assert changes.startswith("vq_k4 ") and "; silence " in changes
    assert "engineered" not in changes  # borrowed from main, so not a change of budget
    assert "No condition's held-out success moves distinguishably with a 4 x budget" in text
    c = stats.paired_contrast([1.0] * 10, vq[:10])
    assert f"on the same 10 seeds: {c.mean:+.3f}" in text
    assert "that is their seeds (n=10 against 25), not the budget" in text


def test_a_longer_budget_that_lifts_every_seed_closes_the_shortfall(tmp_path):
    """Where the longer budget takes every seed's vq_k4 to the engineered sender's 1.0, the
    paired change is above 0 and the shortfall on those seeds closes."""
    vq = [0.5, 0.6, 0.7, 0.55, 0.65, 0.6, 0.75, 0.5, 0.7, 0.6]
    recs = (
        _records("main", "bimanual_pc", "engineered", ENG)
        + _records("main", "bimanual_pc", "vq_k4", vq)
        + _records("long", "bimanual_pc", "vq_k4", [1.0] * 10, steps=60_000_000)
    )
    text = _budget_paragraph(es_section(recs, tmp_path)[0])
    assert f"vq_k4 {1 - np.mean(vq):+.3f}" in text and "10 higher, 0 lower, 0 unchanged" in text
    assert "At vq_k4 the 4 x budget moves held-out success distinguishably" in text
    assert "the shortfall closes with the longer budget (its change " in text


def test_a_shortfall_significant_at_one_budget_only_is_not_called_closed(tmp_path):
    """Where the shortfall is distinguishable from 0 at the paper budget and not at the
    longer one, but the seeds' change of it is noise around a small mean, the section says
    the change is not distinguishable from 0 rather than that the shortfall closes."""
    vq0 = [0.5, 1.0, 1.0, 0.8, 0.6, 1.0, 1.0, 0.7, 1.0, 0.8]
    vq1 = [0.9, 1.0, 1.0, 0.5, 0.9, 1.0, 1.0, 0.8, 1.0, 1.0]
    recs = (
        _records("main", "bimanual_pc", "engineered", ENG)
        + _records("main", "bimanual_pc", "vq_k4", vq0)
        + _records("long", "bimanual_pc", "vq_k4", vq1, steps=60_000_000)
    )
    gap0 = stats.paired_contrast(ENG[:10], vq0)
    gap1 = stats.paired_contrast(ENG[:10], vq1)
    assert gap0.low > 0 and gap1.low <= 0  # the premise: the verdicts differ
    text = _budget_paragraph(es_section(recs, tmp_path)[0])
    assert "closes with the longer budget" not in text
    assert (
        "is not distinguishable from 0: these seeds do not show the longer budget closing" in text
    )


def test_no_budget_paragraph_without_both_budgets(tmp_path):
    """A learner with only its paper budget gets no such paragraph."""
    recs = _records("main", "bimanual_pc", "vq_k4", VQ) + _records(
        "main", "bimanual_pc", "engineered", ENG
    )
    lines, _ = es_section(recs, tmp_path)
    assert not any(line.startswith("What the longer budget changes") for line in lines)


def test_not_run_yet_names_missing_rows_and_missing_conditions_of_present_rows(tmp_path):
    """A planned row with no records is named whole; a planned row that holds some of its
    conditions names those it lacks, and a condition borrowed from the paper budget is not
    called missing."""
    recs = (
        _records("main", "bimanual_pc", "engineered", ENG)
        + _records("main", "bimanual_pc", "vq_k4", VQ)
        + _records("long", "bimanual_pc", "vq_k4", VQ, steps=60_000_000)
    )
    lines, _ = es_section(recs, tmp_path)
    line = next(x for x in lines if x.startswith("Not run yet: "))
    assert "bimanual_pc PPO silence (spec `long`)" in line
    assert "bihumanoid PPO (spec `long`)" in line
    assert "PPO engineered" not in line
