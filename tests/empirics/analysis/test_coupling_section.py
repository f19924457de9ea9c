"""Tests of the coupling-axis report section (:mod:`empirics.analysis.coupling_section`) on
synthetic records and a planted ``disclosure.json``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats as sps

from empirics.analysis import coupling_section as C
from empirics.experiments import specs as S

STEPS = S.PAPER_STEPS
SEEDS = range(25)


def _entry(arena: str, overrides: dict, bits: float, episodes: int = 128) -> dict:
    return {
        "arena": arena,
        "overrides": overrides,
        "bits": bits,
        "ci95": [max(0.0, bits - 0.1), min(2.0, bits + 0.1)],
        "episodes": episodes,
        "device": "cpu:cpu",
    }


def _sweep_overrides(beta: float) -> dict:
    return {"backdrive": beta, "proprio_noise": S.COUPLING_NOISE}


def _root(tmp_path, bits_of_beta) -> object:
    """A results folder whose disclosure.json measures every sweep point (bits by knob value)
    and main's four arenas (uncoupled 0, partial 0, backdrivable and rigid 2)."""
    meas = {
        f"sweep{i}": _entry("bimanual_pc", _sweep_overrides(b), bits_of_beta(b))
        for i, b in enumerate(S.COUPLING_BACKDRIVE)
    }
    meas.update(
        uav_ugv=_entry("uav_ugv", {}, 0.0),
        bimanual_pc=_entry("bimanual_pc", {}, 0.01, episodes=512),
        bimanual=_entry("bimanual", {}, 2.0),
        bihumanoid=_entry("bihumanoid", {}, 2.0),
    )
    (tmp_path / "disclosure.json").write_text(json.dumps({"measurements": meas}))
    return tmp_path


def _records(spec: str, arena: str, means: dict[str, float], seed0: int = 0) -> list[dict]:
    """25 seeds per condition, success = mean + a seed-dependent zero-mean wobble per
    condition (so the paired differences have a known mean and positive variance)."""
    rng = np.random.default_rng(seed0)
    out = []
    for cond, m in means.items():
        wob = rng.normal(0, 0.05, len(SEEDS))
        wob -= wob.mean()
        for s, w in zip(SEEDS, wob):
            out.append(dict(spec=spec, arena=arena, condition=cond, seed=s, steps=STEPS,
                            success=float(m + w), **{"return": float(m + w) - 0.5}))  # fmt: skip
    return out


def _sweep_records(gain_of_bits, bits_of_beta) -> list[dict]:
    """Records of every sweep point: vq_k4 - silence = gain_of_bits(disclosure)."""
    out = []
    for i, b in enumerate(S.COUPLING_BACKDRIVE):
        g = gain_of_bits(bits_of_beta(b))
        means = {"silence": 0.3, "vq_k4": 0.3 + g, "engineered": 0.95}
        out += _records(S.coupling_spec_name(b), S.PARTIAL, means, seed0=i)
    return out


def _bits(beta: float) -> float:
    """A planted disclosure, increasing with the knob (spaced 0 .. 2 bits)."""
    order = sorted(S.COUPLING_BACKDRIVE)
    return 2.0 * order.index(beta) / (len(order) - 1)


def test_points_are_the_sweep_then_mains_four_arenas():
    """The points are the coupling sweep's specs in knob order (each the partial arena with
    its backdrive and the sweep's noise), then main's partial, backdrivable, uncoupled and
    rigid arenas."""
    pts = C.coupling_points()
    sweep = [p for p in pts if p.sweep]
    assert [p.spec for p in sweep] == list(S.SWEEPS["coupling"])
    assert [dict(p.overrides)["backdrive"] for p in sweep] == list(S.COUPLING_BACKDRIVE)
    assert all(dict(p.overrides)["proprio_noise"] == S.COUPLING_NOISE for p in sweep)
    rest = [(p.spec, p.arena) for p in pts if not p.sweep]
    assert rest == [("main", S.PARTIAL), ("main", S.LEGACY_PARTIAL), ("main", "uav_ugv"),
                    ("main", "bihumanoid")]  # fmt: skip


def test_measurement_matches_the_resolved_arena_configuration():
    """``bimanual_pc[backdrive=1]`` is the configuration of ``bimanual``; defaults written out
    (``partner_blind=True``) match; another noise or knob value does not; of two matches the
    one over more episodes wins."""
    meas = {
        "a": _entry("bimanual_pc", {"backdrive": 1.0}, 1.9, episodes=128),
        "b": _entry("bimanual", {}, 2.0, episodes=512),
        "c": _entry("bimanual_pc", {"backdrive": 0.5, "proprio_noise": 1e-4}, 1.0),
    }
    key, _ = C.matching_measurement(meas, "bimanual", {"partner_blind": True})
    assert key == "b"
    key, _ = C.matching_measurement({"a": meas["a"]}, "bimanual", {})
    assert key == "a"
    key, _ = C.matching_measurement(meas, "bimanual_pc", {"backdrive": 0.5, "proprio_noise": 1e-4})
    assert key == "c"
    assert C.matching_measurement(meas, "bimanual_pc", {"backdrive": 0.5}) is None
    assert C.matching_measurement(meas, "bimanual_pc", {}) is None


def test_trend_is_the_weighted_least_squares_slope():
    """The slope and its standard error equal numpy's weighted polynomial fit (weights
    1 / se, numpy's convention for Gaussian errors) and the closed form of se."""
    rng = np.random.default_rng(3)
    x = np.array([0.0, 0.4, 1.1, 1.6, 2.0])
    se = rng.uniform(0.02, 0.1, x.size)
    y = 0.4 - 0.15 * x + rng.normal(0, se)
    t = C.trend(x, y, se)
    slope, _ = np.polyfit(x, y, 1, w=1 / se)
    assert t["slope"] == pytest.approx(slope, rel=1e-9)
    w = 1 / se**2
    xb = np.average(x, weights=w)
    assert t["se"] == pytest.approx(1 / np.sqrt(np.sum(w * (x - xb) ** 2)), rel=1e-12)
    assert t["n"] == 5
    assert np.isnan(C.trend([1.0, 1.0], [0.1, 0.2], [0.1, 0.1])["slope"])


def test_trend_lack_of_fit_is_the_weighted_residual_chi_square():
    """``chi2`` is the weighted sum of squared residuals about the fitted line, on n - 2
    degrees of freedom, with its chi-square upper tail as ``fit_p``: points on a line fit
    (chi2 0, p 1), a step at one end does not."""
    x = np.array([0.0, 0.7, 1.3, 2.0])
    se = np.array([0.01, 0.02, 0.015, 0.05])
    y = np.array([0.42, 0.39, 0.45, 0.21])
    t = C.trend(x, y, se)
    fit = np.polyval(np.polyfit(x, y, 1, w=1 / se), x)
    assert t["chi2"] == pytest.approx(float(np.sum(((y - fit) / se) ** 2)), rel=1e-9)
    assert t["df"] == 2 and t["fit_p"] == pytest.approx(sps.chi2.sf(t["chi2"], 2), rel=1e-12)
    assert t["fit_p"] < 1e-3
    line = C.trend(x, 0.5 - 0.1 * x, se)
    assert line["chi2"] == pytest.approx(0.0, abs=1e-18) and line["fit_p"] == pytest.approx(1.0)
    assert np.isnan(C.trend([0.0, 1.0], [0.1, 0.2], [0.1, 0.1])["fit_p"])


def test_against_least_is_the_seed_paired_difference_in_differences():
    """Each later point's per-seed ``vq_k4 - silence`` minus the first point's, paired by
    seed: a planted shift of the code at one point is recovered there, zero elsewhere."""
    rng = np.random.default_rng(5)

    def row(label, shift):
        sil = {s: float(v) for s, v in enumerate(rng.uniform(0.3, 0.6, 25))}
        wobble = rng.normal(0, 0.01, 25)
        wobble -= wobble.mean()  # a per-point wobble of mean zero: the shift is the mean
        vq = {s: sil[s] + 0.4 + shift + wobble[s] for s in sil}
        point = C.Point(label, label, S.PARTIAL, (), True, label)
        return {"point": point, "values": {"silence": sil, "vq_k4": vq}}

    rows = [row("a", 0.0), row("b", 0.0), row("c", -0.2)]
    (b, cb), (c, cc) = C.against_least(rows, "vq_k4", "silence")
    assert (b["point"].label, c["point"].label) == ("b", "c")
    assert cb.n == cc.n == 25
    assert cb.mean == pytest.approx(0.0, abs=1e-12) and cc.mean == pytest.approx(-0.2)
    assert cb.low < 0 < cb.high and cc.high < 0


# below the top the points repeat the same records, so their differences in differences are
# zero up to rounding: a t-test of near-identical data
@pytest.mark.filterwarnings("ignore:Precision loss:RuntimeWarning")
def test_a_step_at_the_top_reads_as_substitution_there_and_nowhere_else(tmp_path):
    """Planted: silence and vq_k4 - silence the same at every sweep point but the most
    disclosing, where silence gains 0.25 and the code's value falls by as much. Both fits are
    flagged as not fitting a line, the code's pointwise comparison finds the fall at that
    point alone, and the reading names substitution there and none below it."""
    root = _root(tmp_path, _bits)
    top = max(S.COUPLING_BACKDRIVE)
    quiet = _records("x", S.PARTIAL, {"silence": 0.5}, seed0=1)
    code = _records("x", S.PARTIAL, {"vq_k4": 0.9, "engineered": 1.0}, seed0=2)
    recs = []
    for b in S.COUPLING_BACKDRIVE:
        up = (lambda s: 0.25 + 0.02 * np.sin(s)) if b == top else (lambda s: 0.0)
        name = S.coupling_spec_name(b)
        recs += [dict(r, spec=name, success=r["success"] + up(r["seed"])) for r in quiet]
        recs += [dict(r, spec=name) for r in code]
    lines, tables = C.coupling_section(recs, root)
    gain = tables["trend"]["vq_k4 - silence"]
    steps = {label: m for label, m, _, _ in gain["against_least"]}
    (top_label,) = [
        r["point"].label for r in tables["points"] if r["point"].spec == S.coupling_spec_name(top)
    ]
    assert steps.pop(top_label) == pytest.approx(-0.25 - 0.02 * np.mean(np.sin(SEEDS)))
    assert all(m == pytest.approx(0.0, abs=1e-9) for m in steps.values())
    statement = next(x for x in lines if x.startswith("**What the committed points show.**"))
    assert "A straight line does not fit these points" in statement
    text = _silence_statement(lines)
    assert tables["trend"]["silence"]["fit_p"] < 0.05
    assert "`vq_k4 - silence` is lower than that point's" in text
    assert "the substitution the paper's thesis predicts" in text
    assert "the channel's value there is not distinguishable from the least disclosing" in text


@pytest.mark.parametrize(
    "gain, verdict",
    [
        (lambda d: 0.5 - 0.2 * d, "falls with disclosure"),
        (lambda d: 0.1 + 0.2 * d, "rises with disclosure"),
        (lambda d: 0.25, "shows no trend in disclosure distinguishable from flat"),
    ],
)
def test_planted_curve_is_recovered_and_stated(tmp_path, gain, verdict):
    """With planted records along the sweep, each point's vq_k4 - silence equals its planted
    value at its planted disclosure, and the section states the planted direction over the
    sweep's points."""
    root = _root(tmp_path, _bits)
    lines, tables = C.coupling_section(_sweep_records(gain, _bits), root)
    sweep = [r for r in tables["points"] if r["point"].sweep]
    for r in sweep:
        d = r["disclosure"]["bits"]
        assert d == _bits(dict(r["point"].overrides)["backdrive"])
        c = r["contrasts"]["vq_k4 - silence"]
        assert c.n == 25 and c.mean == pytest.approx(gain(d), abs=1e-12)
    text = "\n".join(lines)
    statement = next(x for x in lines if x.startswith("**What the committed points show.**"))
    assert f"`vq_k4 - silence` {verdict} over the sweep's points" in statement
    assert tables["trend"]["vq_k4 - silence"]["n"] == len(S.COUPLING_BACKDRIVE)
    assert "No records yet for the sweep's points" not in text


def test_without_sweep_records_the_section_says_so_and_uses_mains_points(tmp_path):
    """With only main's records, every sweep point reads "no records", and the statement is
    made over main's points, naming that the sweep's are too few; a point whose
    configuration was never measured is listed as such."""
    root = _root(tmp_path, _bits)
    doc = json.loads((root / "disclosure.json").read_text())
    del doc["measurements"]["bihumanoid"]
    (root / "disclosure.json").write_text(json.dumps(doc))
    recs = (
        _records("main", "uav_ugv", {"silence": 0.2, "vq_k4": 0.7, "engineered": 0.8})
        + _records("main", S.PARTIAL, {"silence": 0.5, "vq_k4": 0.8, "engineered": 0.95}, 1)
        + _records("main", S.LEGACY_PARTIAL, {"silence": 0.8, "vq_k4": 0.9, "engineered": 1.0}, 2)
        + _records("main", "bihumanoid", {"silence": 0.9, "vq_k4": 0.9, "engineered": 1.0}, 3)
    )
    lines, tables = C.coupling_section(recs, root)
    text = "\n".join(lines)
    assert (
        "No records yet for the sweep's points " + ", ".join(f"`{s}`" for s in S.SWEEPS["coupling"])
        in text
    )
    assert "No disclosure measurement for: rigid (main)." in text
    t = tables["trend"]["vq_k4 - silence"]
    assert t["n"] == 3 and "too few" in t["over"]
    rows = {r["point"].arena: r for r in tables["points"] if r["point"].spec == "main"}
    used = [rows[a] for a in ("uav_ugv", S.PARTIAL, S.LEGACY_PARTIAL)]
    cs = [r["contrasts"]["vq_k4 - silence"] for r in used]
    assert [c.mean for c in cs] == pytest.approx([0.5, 0.3, 0.1], abs=1e-12)
    se = [c.half_width / sps.t.ppf(0.975, c.n - 1) for c in cs]
    expected = np.polyfit([0.0, 0.01, 2.0], [0.5, 0.3, 0.1], 1, w=1 / np.array(se))[0]
    assert t["slope"] == pytest.approx(expected, rel=1e-9)
    assert "`vq_k4 - silence` falls with disclosure over every point with records" in text


def test_with_two_sweep_points_the_statement_is_over_the_knobs_arena(tmp_path):
    """With records at two interior knob values and main's four arenas, the sweep's points
    alone are too few, and the statement is made over the knob's arena: those two, main's
    noise-free partial arena and its backdrivable construction (the knob's ends), leaving the
    uncoupled and rigid arenas out; the slope is that of those four points."""
    root = _root(tmp_path, _bits)
    interior = [b for b in S.COUPLING_BACKDRIVE if 0.0 < b < 1.0]
    recs = []
    for i, b in enumerate(interior):
        g = 0.4 - 0.1 * _bits(b)
        means = {"silence": 0.3, "vq_k4": 0.3 + g, "engineered": 0.95}
        recs += _records(S.coupling_spec_name(b), S.PARTIAL, means, seed0=10 + i)
    recs += (
        _records("main", "uav_ugv", {"silence": 0.2, "vq_k4": 0.9, "engineered": 0.9})
        + _records("main", S.PARTIAL, {"silence": 0.5, "vq_k4": 0.9, "engineered": 0.95}, 1)
        + _records("main", S.LEGACY_PARTIAL, {"silence": 0.8, "vq_k4": 0.8, "engineered": 1.0}, 2)
        + _records("main", "bihumanoid", {"silence": 0.1, "vq_k4": 0.9, "engineered": 1.0}, 3)
    )
    lines, tables = C.coupling_section(recs, root)
    t = tables["trend"]["vq_k4 - silence"]
    assert t["n"] == 4 and t["over"].startswith("the partial arena's points")
    assert not any(p.endswith("(main)") and ("uncoupled" in p or "rigid" in p) for p in t["points"])
    rows = [r for r in tables["points"] if r["point"].arena in (S.PARTIAL, S.LEGACY_PARTIAL)]
    rows = [r for r in rows if r["contrasts"]["vq_k4 - silence"] is not None]
    xs = [r["disclosure"]["bits"] for r in rows]
    cs = [r["contrasts"]["vq_k4 - silence"] for r in rows]
    se = [c.half_width / sps.t.ppf(0.975, c.n - 1) for c in cs]
    expected = np.polyfit(xs, [c.mean for c in cs], 1, w=1 / np.array(se))[0]
    assert t["slope"] == pytest.approx(expected, rel=1e-9)
    statement = next(x for x in lines if x.startswith("**What the committed points show.**"))
    assert "`vq_k4 - silence` falls with disclosure over the partial arena's points" in statement
    fig = C.coupling_figure(tables)
    (knob,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label().startswith("partial arena")]
    # in knob order: main's partial arena (backdrive 0), the interior points, the backdrivable
    want = [0.01, *(_bits(b) for b in sorted(interior)), 2.0]
    assert list(knob.get_xdata()) == pytest.approx(want)


def test_figure_draws_both_contrasts_over_disclosure(tmp_path):
    """The figure has two panels whose x axis is disclosure in bits; the sweep's line joins
    one vertex per sweep point, at the points' measured disclosures."""
    root = _root(tmp_path, _bits)
    _, tables = C.coupling_section(_sweep_records(lambda d: 0.4 - 0.1 * d, _bits), root)
    fig = C.coupling_figure(tables)
    assert len(fig.axes) == 3
    for ax in fig.axes:
        assert ax.get_xlabel() == "measured disclosure (bits)"
    for ax in fig.axes[:2]:
        (line,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("coupling sweep")]
        assert list(line.get_xdata()) == [_bits(b) for b in S.COUPLING_BACKDRIVE]
    # the success panel: one line per condition, through every sweep point in knob order
    lines = {c.get_label(): c.lines[0] for c in fig.axes[2].containers}
    assert set(lines) == set(C.CONDITIONS)  # no listening.json: no listening line
    knob_order = [_bits(b) for b in sorted(S.COUPLING_BACKDRIVE)]
    assert list(lines["silence"].get_xdata()) == pytest.approx(knob_order)
    assert list(lines["silence"].get_ydata()) == pytest.approx([0.3] * len(knob_order))
    path = C.draw_coupling_figure(tables, tmp_path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_knob_measurements_are_the_partial_arena_at_the_noise_by_knob_value():
    """Only measurements of the partial arena that differ from it in backdrive alone, at the
    given noise, are listed, ordered by backdrive; another noise, the open channel or another
    arena are not."""
    noise = S.COUPLING_NOISE
    meas = {
        "z": _entry("bimanual_pc", {"backdrive": 0.5, "proprio_noise": noise}, 1.0),
        "y": _entry("bimanual_pc", {"backdrive": 0.1, "proprio_noise": noise}, 0.5),
        "x": _entry("bimanual", {"proprio_noise": noise}, 2.0),
        "w": _entry("bimanual_pc", {"backdrive": 0.1, "proprio_noise": 2 * noise}, 0.2),
        "v": _entry(
            "bimanual_pc", {"backdrive": 0.1, "proprio_noise": noise, "partner_blind": False}, 2.0
        ),  # fmt: skip
        "u": _entry("uav_ugv", {}, 0.0),
    }
    got = C.knob_measurements(meas, noise)
    assert [(b, k) for b, k, _ in got] == [(0.1, "y"), (0.5, "z"), (1.0, "x")]


def test_evenly_spaced_knob_picks_the_nearest_interior_readings():
    """Targets at thirds between the ends' readings pick the nearest interior values, each
    once; without both ends or with too few interior values it refuses."""
    knob = [(0.0, 0.0), (0.01, 0.6), (0.02, 0.7), (0.1, 1.2), (0.3, 1.4), (1.0, 1.8)]
    assert C.evenly_spaced_knob(knob, 2) == (0.0, 0.01, 0.1, 1.0)  # targets 0.6, 1.2
    assert C.evenly_spaced_knob(knob, 1) == (0.0, 0.02, 1.0)  # target 0.9: 0.7 beats 1.2
    with pytest.raises(ValueError, match="both ends"):
        C.evenly_spaced_knob(knob[1:], 2)
    with pytest.raises(ValueError, match="interior"):
        C.evenly_spaced_knob([(0.0, 0.0), (0.5, 1.0), (1.0, 2.0)], 2)


def _silence_statement(lines: list[str]) -> str:
    return next(x for x in lines if x.startswith("**Does the silent team read the disclosure?**"))


def test_silence_that_rises_as_the_code_falls_reads_as_substitution(tmp_path):
    """Planted along the sweep: silence rises with disclosure and vq_k4 stays put, so vq_k4 -
    silence falls; the section finds silence rising, names every point above the least
    disclosing one, and reads the two together as contact substituting for the channel."""
    root = _root(tmp_path, _bits)
    recs = []
    for i, b in enumerate(S.COUPLING_BACKDRIVE):
        means = {"silence": 0.3 + 0.2 * _bits(b), "vq_k4": 0.8, "engineered": 0.95}
        recs += _records(S.coupling_spec_name(b), S.PARTIAL, means, seed0=i)
    lines, tables = C.coupling_section(recs, root)
    t = tables["trend"]["silence"]
    assert t["slope"] == pytest.approx(0.2, abs=1e-9) and t["over"] == "the sweep's points"
    text = _silence_statement(lines)
    assert "`silence` success rises with disclosure over the sweep's points" in text
    assert "the substitution of contact for channel" in text
    assert len(t["gainers"]) == len(S.COUPLING_BACKDRIVE) - 1


# the end's shifted copies make vq_k4 - silence differ from the partial arena's by rounding
# alone, a t-test of near-identical data
@pytest.mark.filterwarnings("ignore:Precision loss:RuntimeWarning")
def test_silence_flat_but_one_end_names_where_the_disclosure_goes_unused(tmp_path):
    """Silence equal seed by seed at two interior knob values and at main's partial arena,
    higher only at the backdrivable end, with vq_k4 - silence the same everywhere: the seeds
    are counted as one outcome at every sweep point, only the backdrivable end is named as
    gaining, and the unused disclosure is the largest among the points that do not gain."""
    root = _root(tmp_path, _bits)
    interior = sorted(b for b in S.COUPLING_BACKDRIVE if 0.0 < b < 1.0)[:2]
    doc = json.loads((root / "disclosure.json").read_text())
    for i, b in enumerate(interior):  # one observation carries 0.5 and 0.9 bits there
        (entry,) = [
            e for e in doc["measurements"].values() if e["overrides"] == _sweep_overrides(b)
        ]
        entry["one_step"] = {"bits": 0.5 + 0.4 * i, "ci95": [0.3 + 0.4 * i, 0.7 + 0.4 * i],
                             "step": 6, "probe": "still"}  # fmt: skip
    (root / "disclosure.json").write_text(json.dumps(doc))
    base = _records("main", S.PARTIAL, {"silence": 0.5, "vq_k4": 0.6, "engineered": 1.0}, 1)
    quiet = [r for r in base if r["condition"] == "silence"]
    recs = list(base)
    for i, b in enumerate(interior):
        name = S.coupling_spec_name(b)
        recs += [dict(r, spec=name) for r in quiet]  # the same outcome, seed by seed
        recs += [dict(r, spec=name) for r in base if r["condition"] == "vq_k4"]
        recs += _records(name, S.PARTIAL, {"engineered": 1.0}, seed0=20 + i)
    recs += [  # the end's vq_k4 - silence is the partial arena's, seed by seed
        dict(r, arena=S.LEGACY_PARTIAL, success=r["success"] + 0.3)
        for r in base
        if r["condition"] in ("silence", "vq_k4")
    ] + _records("main", S.LEGACY_PARTIAL, {"engineered": 1.0}, 2)
    lines, tables = C.coupling_section(recs, root)
    t = tables["trend"]["silence"]
    assert t["same_outcome_seeds"] == (25, 25)
    assert t["gainers"] == ["partial, backdrivable (earlier construction) (main)"]
    assert tables["trend"]["vq_k4 - silence"]["slope"] == pytest.approx(0.0, abs=1e-9)
    text = _silence_statement(lines)
    assert "25 of 25 seeds reach the same evaluated success at every point" in text
    top = max(_bits(b) for b in interior)
    assert f"(up to {top:.2f} bits) does not become silent success" in text
    assert (
        "where silent success rises above the least disclosing point's (backdrivable), "
        "`vq_k4 - silence` is not distinguishable from that point's (backdrivable: +0.000"
    ) in text
    assert "there `vq_k4` gains about as much as silence" in text
    assert "a single observation under the meter's probes already carries up to 0.900" in text
    table = "\n".join(lines)
    assert "| 0.900 [0.700, 1.100] (step 6, still) |" in table and "not measured" in table


def test_same_outcome_seeds_counts_only_seeds_every_point_holds():
    """A seed missing at one point is not counted; a seed with one differing value is not
    the same outcome."""
    assert C.same_outcome_seeds(
        [{0: 1.0, 1: 0.5, 2: 0.25}, {0: 1.0, 1: 0.5}, {0: 1.0, 1: 0.0}]
    ) == (1, 2)
    assert C.same_outcome_seeds([]) == (0, 0)


def _listening_entry(arena: str, overrides: dict, success: float, half: float = 0.05) -> dict:
    return {
        "arena": arena, "overrides": overrides, "success": success,
        "ci95": [success - half, success + half], "accuracy": 0.8, "schedule_success": 0.97,
        "probe": "follower_3", "step": 2, "episodes": 256, "device": "cpu:cpu",
    }  # fmt: skip


def test_a_listening_team_above_learned_silence_names_a_learning_shortfall(tmp_path):
    """With results/listening.json, each measured point's listening team appears in the success
    table, and the points where its interval lies above learned silence's (and only those) are
    named as a learning shortfall; without the file the section says nothing of it."""
    root = _root(tmp_path, _bits)
    recs = _sweep_records(lambda d: 0.2, _bits)  # silence 0.3 at every sweep point
    lines, tables = C.coupling_section(recs, root)
    assert "listening" not in _silence_statement(lines)
    assert all(r["listening"] is None for r in tables["points"])
    lo_b, hi_b = sorted(S.COUPLING_BACKDRIVE)[0], sorted(S.COUPLING_BACKDRIVE)[-1]
    heard = {
        "lo": _listening_entry("bimanual_pc", _sweep_overrides(lo_b), 0.28),  # overlaps 0.3
        "hi": _listening_entry("bimanual_pc", _sweep_overrides(hi_b), 0.80),  # above it
    }
    (root / "listening.json").write_text(json.dumps({"measurements": heard}))
    lines, tables = C.coupling_section(recs, root)
    got = {r["point"].short: r["listening"] for r in tables["points"] if r["listening"]}
    assert {k: v["success"] for k, v in got.items()} == {f"b {lo_b}": 0.28, f"b {hi_b}": 0.8}
    text = _silence_statement(lines)
    assert f"Where the scripted team's interval lies above learned silence's (b {hi_b})" in text
    assert "0.800 [0.750, 0.850] against 0.300" in text
    assert "Where it lies below" not in text  # 0.28 +- 0.05 overlaps silence's 0.3
    assert "| 0.800 [0.750, 0.850] (follower_3, step 2) |" in "\n".join(lines)
    heard["lo"] = _listening_entry("bimanual_pc", _sweep_overrides(lo_b), 0.10)  # below it
    (root / "listening.json").write_text(json.dumps({"measurements": heard}))
    lines, tables = C.coupling_section(recs, root)
    text = _silence_statement(lines)
    assert f"Where it lies below (b {lo_b}: schedule 0.970 with the true target" in text
    assert "those points bound nothing" in text
    heard["lo"] = {**heard["lo"], "probe": "none", "step": 0, "fixed_guess": True}
    (root / "listening.json").write_text(json.dumps({"measurements": heard}))
    lines, tables = C.coupling_section(recs, root)  # no read beat the fixed guess there
    text = _silence_statement(lines)
    assert f"Where it lies below (b {lo_b}: one fixed guess, right on 0.800 of episodes" in text
    assert "| 0.100 [0.050, 0.150] (fixed guess) |" in "\n".join(lines)
    fig = C.coupling_figure(tables)  # the success panel draws both measured points, dashed
    lines = {c.get_label(): c.lines[0] for c in fig.axes[2].containers}
    heard_line = lines["listening team (scripted)"]
    assert list(heard_line.get_ydata()) == pytest.approx([0.10, 0.8])
    assert list(heard_line.get_xdata()) == pytest.approx([_bits(lo_b), _bits(hi_b)])


def _pivot_entry(arena: str, overrides: dict, success: float, half: float = 0.05) -> dict:
    return {
        "arena": arena, "overrides": overrides, "success": success,
        "ci95": [success - half, success + half], "episodes": 256, "device": "cpu:cpu",
        "per_target": {"0": {"success": 0.0, "episodes": 64}, "2": {"success": 1.0, "episodes": 64},
                       "3": {"success": 0.98, "episodes": 64}},
    }  # fmt: skip


def test_a_pivot_team_sorts_the_points_by_what_learned_silence_does_beyond_parking(tmp_path):
    """With results/pivot.json, each measured point's pivot team (reads nothing) appears in the
    success table with the targets it reaches, and the silence paragraph sorts the points:
    overlapping intervals say learned silence is what parking reaches, silence wholly above
    says it does more, wholly below names a learning shortfall."""
    root = _root(tmp_path, _bits)
    recs = _sweep_records(lambda d: 0.2, _bits)  # silence 0.3 at every sweep point
    lines, tables = C.coupling_section(recs, root)
    assert all(r["pivot"] is None for r in tables["points"])
    assert "pivot" not in _silence_statement(lines)
    betas = sorted(S.COUPLING_BACKDRIVE)
    parked = {
        "a": _pivot_entry("bimanual_pc", _sweep_overrides(betas[0]), 0.32),  # overlaps 0.3
        "b": _pivot_entry("bimanual_pc", _sweep_overrides(betas[1]), 0.10),  # silence above
        "c": _pivot_entry("bimanual_pc", _sweep_overrides(betas[-1]), 0.60),  # silence below
    }
    (root / "pivot.json").write_text(json.dumps({"measurements": parked}))
    lines, tables = C.coupling_section(recs, root)
    got = {r["point"].short: r["pivot"] for r in tables["points"] if r["pivot"]}
    assert {k: v["reached"] for k, v in got.items()} == {
        f"b {b}": (2, 3) for b in (betas[0], betas[1], betas[-1])
    }
    text = _silence_statement(lines)
    assert f"At b {betas[0]}, learned silence is what parking the receiver reaches" in text
    assert f"At b {betas[1]}, learned silence does more than parking the receiver" in text
    assert f"At b {betas[-1]}, learned silence falls short of a strategy that needs" in text
    assert "| 0.600 [0.550, 0.650] (targets 2, 3) |" in "\n".join(lines)
    fig = C.coupling_figure(tables)  # the success panel draws the pivot team, dotted
    drawn = {c.get_label(): c.lines[0] for c in fig.axes[2].containers}
    assert list(drawn["pivot team (scripted)"].get_ydata()) == pytest.approx([0.32, 0.10, 0.60])


def test_a_tour_team_marks_shortfalls_and_points_where_the_task_needs_no_information(tmp_path):
    """With results/tour.json, each measured point's tour team (knows nothing) appears in the
    success table, and its paragraph names the points where a learned condition lies wholly
    below it (a learning shortfall) and those where engineered is not above it (the task needs
    no information within its horizon); a point where the tour overlaps silence is named in
    neither; without the file there is no such paragraph."""
    root = _root(tmp_path, _bits)
    recs = _sweep_records(lambda d: 0.2, _bits)  # silence 0.3, vq_k4 0.5, engineered 0.95
    lines, tables = C.coupling_section(recs, root)
    assert all(r["tour"] is None for r in tables["points"])
    assert not any(x.startswith("**What a team that knows nothing") for x in lines)
    betas = sorted(S.COUPLING_BACKDRIVE)
    toured = {
        "a": _pivot_entry("bimanual_pc", _sweep_overrides(betas[0]), 0.32),  # overlaps silence
        "c": _pivot_entry("bimanual_pc", _sweep_overrides(betas[-1]), 0.99, half=0.01),
    }
    (root / "tour.json").write_text(json.dumps({"measurements": toured}))
    lines, tables = C.coupling_section(recs, root)
    got = {r["point"].short: r["tour"]["success"] for r in tables["points"] if r["tour"]}
    assert got == {f"b {betas[0]}": 0.32, f"b {betas[-1]}": 0.99}
    text = next(x for x in lines if x.startswith("**What a team that knows nothing reaches.**"))
    hi, lo = f"b {betas[-1]}", f"b {betas[0]}"
    assert f"At {hi}, learned `silence` lies wholly below it: a learning shortfall" in text
    assert f"At {hi}, learned `vq_k4` lies wholly below it" in text
    assert f"At {hi}, `engineered` is not above it: within the horizon the task needs" in text
    assert f"At {lo}," not in text
    assert "| 0.990 [0.980, 1.000] (targets 2, 3) |" in "\n".join(lines)
    assert "Mean held-out return" not in text  # these entries carry no return
    assert "held still" not in text  # these entries carry no hold
    toured["c"]["mean_return"] = 0.123
    toured["a"].update(hold_drop=0.75, hold_length=77.0)  # the grip gives way, held still
    (root / "tour.json").write_text(json.dumps({"measurements": toured}))
    lines, tables = C.coupling_section(recs, root)
    text = next(x for x in lines if x.startswith("**What a team that knows nothing reaches.**"))
    assert f"{hi}: tour 0.123, `engineered` 0.450, `vq_k4` 0.000, `silence` -0.200" in text
    assert f"`vq_k4` at {hi}, `silence` at {hi} also return less than it" in text
    assert f"`engineered` at {hi} return more than the tour while succeeding less" in text
    assert f"At {lo} the bar lifted and held still drops in 0.750 of episodes (mean " in text
    assert f"At {hi} the bar lifted" not in text
    fig = C.coupling_figure(tables)  # the success panel draws the tour team, dash-dotted
    drawn = {c.get_label(): c.lines[0] for c in fig.axes[2].containers}
    assert list(drawn["tour team (scripted)"].get_ydata()) == pytest.approx([0.32, 0.99])


def test_silent_seeds_are_classed_by_the_targets_they_solve(tmp_path):
    """With every seed's held-out counts stored (subsets of distinct sums, so a success names
    its set), silence solving targets 2 and 3 on every seed below the top knob value and every
    target on 14 seeds at the top (targets 0 and 1 on the other 11) is reported so, point by
    point, in order of disclosure."""
    root = _root(tmp_path, _bits)
    counts = [31, 46, 25, 26]
    (root / "held_out_targets.json").write_text(
        json.dumps({S.PARTIAL: {"128": {str(s): counts for s in SEEDS}}})
    )
    top = max(S.COUPLING_BACKDRIVE)

    def share(targets):
        return sum(counts[t] for t in targets) / 128

    recs = []
    for b in S.COUPLING_BACKDRIVE:
        for s in SEEDS:
            solved = ((0, 1, 2, 3) if s < 14 else (0, 1)) if b == top else (2, 3)
            recs.append(dict(spec=S.coupling_spec_name(b), arena=S.PARTIAL, condition="silence",
                             seed=s, steps=STEPS, success=share(solved), eval_episodes=128,
                             **{"return": 0.0}))  # fmt: skip
    lines, tables = C.coupling_section(recs, root)
    text = _silence_statement(lines)
    by_point = tables["trend"]["silent_targets"]
    assert len(by_point) == len(S.COUPLING_BACKDRIVE)
    below = [v for label, v in by_point.items() if "backdrive 1" not in label]
    assert all(v["by_size"] == {2: (25, {(2, 3): 25})} for v in below)
    assert "25 solve two (all targets 2, 3)" in text
    assert text.rstrip().count("25 solve two (all targets 2, 3)") == len(below)
    assert "14 solve every target, 11 solve two (all targets 0, 1)" in text
