"""The generated report recovers effects planted in synthetic ledgers and rollouts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from empirics.analysis import crossplay as X
from empirics.analysis import report as R
from empirics.analysis.rollouts import (
    crossplay_path,
    save_crossplay,
    save_selfplay,
    selfplay_dir,
)
from empirics.analysis.synthetic import (
    PlantedCode,
    planted_crossplay,
    planted_ledger_records,
    planted_semantics,
)
from empirics.experiments.ledger import Ledger
from empirics.experiments.specs import LEGACY_PARTIAL, PARTIAL, SPECS

PC = PARTIAL  # the paper's partially coupled arena

PLANTED = {
    ("main", "uav_ugv", "oracle"): 0.95,
    ("main", "uav_ugv", "engineered"): 0.93,
    ("main", "uav_ugv", "vq_k4"): 0.90,
    ("main", "uav_ugv", "silence"): 0.05,
    ("main", PC, "oracle"): 0.95,
    ("main", PC, "engineered"): 0.90,
    ("main", PC, "vq_k4"): 0.50,
    ("main", PC, "silence"): 0.48,
    ("warmstart", PC, "vq_k4"): 0.85,
    ("warmstart_letters", PC, "vq_k4"): 0.70,
    ("warmstart_fresh_receiver", PC, "vq_k4"): 0.60,
    ("baselines", "uav_ugv", "rial"): 0.90,
}


PLANTED_MAIN_ONLY = {k: v for k, v in PLANTED.items() if k[0] == "main"}


def _records():
    recs = planted_ledger_records(PLANTED, noise=0.05, seed_spread=0.05, seed=11)
    # rigid arena: every condition exactly at ceiling on every seed (zero variance)
    rigid = {("main", "bihumanoid", c): 1.0 for c in ("oracle", "engineered", "vq_k4", "silence")}
    recs += planted_ledger_records(rigid, noise=0.0, seed_spread=0.0)
    # a reading below the budget must not count
    recs += planted_ledger_records({("main", "uav_ugv", "vq_k4"): 0.1}, steps=2_000_000)
    return recs


@pytest.fixture(scope="module")
def report():
    return R.build_report(_records(), n_boot=500)


def test_main_table_recovers_planted_means(report):
    """Per-condition means equal the planted values within noise; below-budget runs ignored."""
    s = report.tables["main"]["summary"]
    assert s[(PC, "engineered")]["n"] == 25
    assert s[(PC, "engineered")]["mean"] == pytest.approx(0.90, abs=0.04)
    assert s[("uav_ugv", "vq_k4")]["mean"] == pytest.approx(0.90, abs=0.04)
    assert s[("bihumanoid", "silence")]["mean"] == 1.0


def test_matched_rate_contrast_and_null(report):
    """Planted 0.40 gap is found significant; a 0.02 advantage over silence is not, and
    carries a one-sided bound below the engineered advantage."""
    m = report.tables["main"]["matched"]
    assert m[PC]["mean"] == pytest.approx(0.40, abs=0.04)
    assert m[PC]["p_holm"] < 0.001 and m[PC]["dz"] > 1
    assert m["bihumanoid"]["mean"] == 0.0 and math.isnan(m["bihumanoid"]["p"])
    vs = report.tables["main"]["vs_silence"][(PC, "vq_k4")]
    assert vs["p_holm"] > 0.05
    nb = report.tables["main"]["null_bound"][PC]
    assert 0.02 < nb["vq_k4_upper"] < nb["engineered_vs_silence"]
    assert "no test (zero variance)" in report.markdown


def test_warmstart_and_baselines_recovered(report):
    """Warm start's planted +0.35 over cold is found; RIAL equals vq_k4 within noise."""
    wc = report.tables["warmstart"]["contrasts"]["warm-cold"]
    assert wc["mean"] == pytest.approx(0.35, abs=0.05) and wc["p_holm"] < 0.001
    assert wc["improved"] >= 20
    b = report.tables["baselines"]["vs_ours"]["rial"]
    assert b["n"] == 25 and abs(b["mean"]) < 0.05


def test_letters_warm_start_contrasts_recovered(report):
    """The letters control's planted 0.70 is compared with the Gaussian-codebook warm start
    (0.85), the cold start (0.50), silence (0.48) and engineered (0.90), paired by seed."""
    t = report.tables["warmstart_letters"]
    assert t["control"]["n"] == 25 and t["control"]["mean"] == pytest.approx(0.70, abs=0.04)
    c = t["contrasts"]
    assert c["control-warm"]["mean"] == pytest.approx(-0.15, abs=0.05)
    assert c["control-cold"]["mean"] == pytest.approx(0.20, abs=0.05)
    assert c["engineered-control"]["mean"] == pytest.approx(0.20, abs=0.05)
    assert all(v["n"] == 25 and v["p_holm"] < 0.001 for v in c.values())
    assert "letters − cold start (main) | 25 |" in report.markdown


def test_fresh_receiver_control_is_tabled_beside_the_warm_start(report):
    """The fresh-receiver control's planted 0.60 against the warm start (0.85) and the cold
    start (0.50), paired by seed, in its own section."""
    c = report.tables["warmstart_fresh_receiver"]["contrasts"]
    assert c["control-warm"]["mean"] == pytest.approx(-0.25, abs=0.05)
    assert c["control-cold"]["mean"] == pytest.approx(0.10, abs=0.05)
    assert "| fresh receiver − cold start (main) | 25 |" in report.markdown


def test_letters_warm_start_without_records_says_so():
    empty = R.build_report(planted_ledger_records(PLANTED_MAIN_ONLY, seed=3), n_boot=200)
    assert empty.tables["warmstart_letters"]["control"] == {"n": 0}
    for spec in ("warmstart_letters", "warmstart_fresh_receiver", "warmstart_fresh_sender"):
        assert f"No records of this control yet (spec `{spec}`)" in empty.markdown


def test_conditions_without_records_say_so(report):
    """Unrun conditions print 'no records' and have n = 0; no number is filled in."""
    assert report.tables["baselines"]["summary"]["ib_vq"] == {"n": 0}
    assert report.tables["mappo"]["learned"] == {"n": 0}
    md = report.markdown
    assert md.count("no records") >= 5
    assert "| ib_vq | 0 | no records |" in md
    assert "0/25" in md and "25/25" in md


def test_paper_values_only_in_paper_columns(report):
    """The paper's 0.562 appears (as a reference) but our partial-arena vq_k4 mean is not it."""
    assert "0.562 ± 0.127" in report.markdown
    assert report.tables["main"]["summary"][(PC, "vq_k4")]["mean"] != pytest.approx(0.562)


def test_crossplay_and_semantics_sections(tmp_path):
    """With planted rollouts on disk, cross-play and semantics sections are computed."""
    code = PlantedCode(n_seeds=5, group="G", seed=2)
    rollouts = [code.selfplay(s, 40) for s in range(5)]
    plan = X.plan_alignments(X.estimate_protocols(rollouts), seed=0)
    save_crossplay(
        planted_crossplay(code, plan), crossplay_path("main", "uav_ugv", "vq_k4", tmp_path)
    )
    for r in planted_semantics(seeds=tuple(range(4)), episodes=20, seed=5):
        save_selfplay(r, selfplay_dir("main", "uav_ugv", "vq_k4", tmp_path))
    rep = R.build_report(_records(), results_root=tmp_path, n_boot=300)
    cp = rep.tables["crossplay"]["analysis"]
    assert cp.recovered["global"].estimate == pytest.approx(1.0)
    assert "share recovered: global" in rep.markdown
    sem = rep.tables["semantics"]["table"]
    assert sem["sector"].p_holm < 0.05
    assert "within seed (held-out episodes)" in rep.markdown


def test_missing_rollouts_say_so(tmp_path):
    """No rollout files: both sections say there is nothing to report."""
    rep = R.build_report(_records(), results_root=tmp_path, n_boot=200)
    assert "No cross-play records" in rep.markdown
    assert "No self-play rollouts" in rep.markdown


def test_write_report_and_cli(tmp_path):
    """`ratebound report` writes REPORT.md and figures; a hand-written file is not clobbered."""
    from empirics.cli import main

    led = Ledger(tmp_path / "ledger.jsonl")
    led.extend(_records())
    base = ["report", "--ledger", str(led.path), "--results", str(tmp_path), "--no-channel-rates"]
    rc = main(base + ["--n-boot", "200"])
    assert rc == 0
    text = (tmp_path / "REPORT.md").read_text()
    assert text.startswith(R.GENERATED_MARK)
    for name in ("fig1_coupling", "fig2_bimodal", "fig4_warmstart", "warm_controls"):
        assert (tmp_path / "figures" / f"{name}.png").stat().st_size > 1000
    assert "![warm_controls](figures/warm_controls.png)" in text
    rc = main(base + ["--n-boot", "200", "--no-figures"])
    assert rc == 0
    other = tmp_path / "mine.md"
    other.write_text("# my notes\n")
    rc = main(base + ["--out", str(other), "--no-figures"])
    assert rc == 2 and other.read_text() == "# my notes\n"


def test_warm_controls_figure_only_with_control_records(tmp_path):
    """The figure of the warm-start controls is ours, so it is drawn only where a control
    has records: a ledger of the main table alone gets the paper's figures and no other."""
    records = planted_ledger_records(PLANTED_MAIN_ONLY, noise=0.05, seed_spread=0.05, seed=3)
    rep = R.build_report(records, n_boot=100)
    paths = R.draw_figures(rep, records, tmp_path / "figures")
    assert [p.stem for p in paths] == ["fig1_coupling", "fig2_bimodal", "fig4_warmstart"]


def test_empty_ledger_report(tmp_path):
    """An empty ledger yields a report of 'no records' everywhere, no numbers invented."""
    rep = R.build_report([], n_boot=100)
    assert "0 records" in rep.markdown
    assert all(v == {"n": 0} for v in rep.tables["main"]["summary"].values())
    assert np.isnan(rep.tables["main"]["matched"][PC].get("mean", np.nan))


def test_rate_column_shows_given_rates():
    """Channel rates passed in appear in the rate-sweep table beside the paper's."""
    rep = R.build_report([], n_boot=50, rates={"vq_k2": 1.0, "vq_k16": 4.0})
    assert "| vq_k16 | 4.000 | 4.000 | 0 | no records |" in rep.markdown
    assert "| vq_k8 | — | 3.000 | 0 | no records |" in rep.markdown


@pytest.mark.slow  # imports the channel registry, hence JAX (seconds)
def test_channel_rates_come_from_the_registry():
    """channel_rates() reads every condition's bits from the channel registry."""
    from empirics.channels import registry

    rates = R.channel_rates()
    assert rates == {k: v["bits"] for k, v in registry.rate_table().items()}
    assert "vq_k16" in rates


def test_contrast_history_follows_record_order():
    """The running contrast uses the first n paired seeds in recording order."""
    a = {3: 1.0, 1: 0.0, 2: 1.0, 0: 0.5}
    b = {0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0}
    hist = R.contrast_history(a, b, checkpoints=(2, 3))
    assert [n for n, _, _ in hist] == [2, 3, 4]
    assert hist[0][1] == pytest.approx(0.5) and hist[-1][1] == pytest.approx(0.625)


def test_warmstart_history_in_report(report):
    """The warm-start section reports the contrast at each n reached."""
    assert [n for n, _, _ in report.tables["warmstart"]["history"]] == [8, 12, 16, 20, 25]
    assert "as the paired seeds accumulated" in report.markdown


def test_every_nonsignificant_contrast_has_an_upper_bound(report):
    """Each non-significant contrast is listed with its one-sided bound, none significant."""
    found = dict(R.nonsignificant(report.tables))
    assert f"main/vs_silence/{PC}/vq_k4" in found
    assert all(c["p_holm"] >= 0.05 and c["upper"] >= c["mean"] for c in found.values())
    assert f"main/matched/{PC}" not in found
    assert "## One-sided 95% upper bounds of every non-significant contrast" in report.markdown


def test_restated_contrasts_are_listed_once():
    """A section that repeats the main matched-rate contrast does not list it a second time."""
    same = {"n": 25, "mean": 0.05, "hw": 0.05, "p_holm": 0.06, "upper": 0.1}
    tables = {
        "main": {"matched": {PC: dict(same)}},
        "mappo": {"ippo": {**same, "same_as": f"main/matched/{PC}"}},
        "warmstart": {"engineered-cold": {**same, "same_as": f"main/matched/{PC}"}},
    }
    assert [path for path, _ in R.nonsignificant(tables)] == [f"main/matched/{PC}"]


def _contrasts(obj, path=""):
    """``(path, contrast)`` of every contrast dict in a report's tables."""
    if isinstance(obj, dict):
        if "p_holm" in obj:
            yield path, obj
            return
        for k, v in obj.items():
            key = "/".join(k) if isinstance(k, tuple) else str(k)
            yield from _contrasts(v, f"{path}/{key}" if path else key)


def test_restatements_point_at_a_listed_contrast(report):
    """Every ``same_as`` in the report's tables names a contrast path that exists there."""
    found = dict(_contrasts(report.tables))
    marked = {p: c["same_as"] for p, c in found.items() if "same_as" in c}
    assert set(marked) == {"warmstart/engineered-cold", "mappo/ippo"}
    assert all(target in found and "same_as" not in found[target] for target in marked.values())


def test_floor_section_uses_measured_floor(tmp_path):
    """With floor.json the uncoupled conditions are reported against it; without, it says so."""
    import json

    rep = R.build_report(_records(), results_root=tmp_path, n_boot=100)
    assert "No floor measurement" in rep.markdown
    (tmp_path / "floor.json").write_text(json.dumps({"success": 0.25, "ci95": [0.21, 0.29]}))
    rep = R.build_report(_records(), results_root=tmp_path, n_boot=100)
    gain, hw = rep.tables["floor"]["gain"]["vq_k4"]
    assert gain == pytest.approx(0.90 - 0.25, abs=0.04) and hw > 0.04


def test_follower_section_reads_follower_json(tmp_path):
    """With follower.json each arena and gain is reported beside learned silence; without,
    the section says the measurement is missing."""
    import json

    rep = R.build_report(_records(), results_root=tmp_path, n_boot=100)
    assert "No follower measurement" in rep.markdown
    (tmp_path / "follower.json").write_text(json.dumps({PC: {}}))
    with pytest.raises(ValueError, match="ratebound arena follower --json"):
        R.build_report(_records(), results_root=tmp_path, n_boot=100)
    by_gain = {
        "3": {"success": 1.0, "ci95": [0.98, 1.0], "episodes": 256, "drop": 0.0},
        "0": {"success": 0.0, "ci95": [0.0, 0.02], "episodes": 256, "drop": 0.5},
    }
    data = {"code_version": "abc1234", "arenas": {PC: by_gain}}
    (tmp_path / "follower.json").write_text(json.dumps(data))
    rep = R.build_report(_records(), results_root=tmp_path, n_boot=100)
    assert rep.tables["followers"] == {(PC, 0.0): 0.0, (PC, 3.0): 1.0}
    i = rep.markdown.index("## Without a channel: scripted followers")
    section = rep.markdown[i:].split("\n## ")[0]
    assert "| 0 | 0.000 [0.000, 0.020] (256 episodes) | 0.500 |" in section
    assert section.index("| 0 |") < section.index("| 3 |") and "`abc1234`" in section


def test_the_pivot_team_is_reported_beside_the_geometric_ceiling(tmp_path):
    """With the ceiling's file and results/pivot.json, the report sets the strategy's held-out
    success in the physics, per target, beside the level ceiling, and says what share of the
    lost episodes dropped the bar; without pivot.json it says the measurement is missing."""
    import json

    ceiling = {"level": {"fraction": 0.75, "reached": [0, 1, 3]},
               "tilted": {"fraction": 1.0, "reached": [0, 1, 2, 3]}}  # fmt: skip
    (tmp_path / f"{PC}_silent_ceiling.json").write_text(json.dumps(ceiling))
    rep = R.build_report(_records(), results_root=tmp_path, n_boot=100)
    assert f"No pivot-team measurement of `{PC}`" in rep.markdown
    entry = {
        "arena": PC, "overrides": {}, "receiver_xy": [-0.1, 0.1], "success": 0.5,
        "ci95": [0.44, 0.56], "drop": 0.4, "episodes": 256, "train_episodes": 64,
        "geometric_ceiling": 0.75, "device": "cpu:cpu", "candidates": [{}, {}],
        "per_target": {str(t): {"success": v, "episodes": 64}
                       for t, v in enumerate((0.0, 0.0, 1.0, 1.0))},
    }  # fmt: skip
    (tmp_path / "pivot.json").write_text(json.dumps({"measurements": {PC: entry}}))
    rep = R.build_report(_records(), results_root=tmp_path, n_boot=100)
    text = rep.markdown[rep.markdown.index("The level strategy run in the physics") :]
    text = text.split("\n")[0]
    assert "receiver parked at (-0.100, 0.100), chosen among 2 candidate points" in text
    assert "success 0.500 [0.440, 0.560], drops 0.400; per target 0: 0.000" in text
    assert "It reaches 2 of the 4 targets (success >= 0.5) where the level geometry " in text
    assert "reaches 3; 0.800 of the episodes it loses end in a drop" in text


def test_the_tour_team_is_reported_beside_the_learned_conditions(tmp_path):
    """With results/tour.json, the report's tour section gives, per bimanual arena measured
    without overrides, the loop radius, held-out success, drops, length, return, per-target
    successes and the steps its loop passes the targets; then each learned condition's
    success and mean return, marked where it lies wholly below the tour. Without the file it
    says the measurement is missing, and the ceiling's paragraph bounds parking teams only."""
    import json

    ceiling = {"level": {"fraction": 0.75, "reached": [0, 1, 3]},
               "tilted": {"fraction": 1.0, "reached": [0, 1, 2, 3]}}  # fmt: skip
    (tmp_path / f"{PC}_silent_ceiling.json").write_text(json.dumps(ceiling))
    recs = _records()
    rep = R.build_report(recs, results_root=tmp_path, n_boot=100)
    assert "No tour-team measurement (`results/tour.json`" in rep.markdown
    assert "an upper bound on what a team whose receiver parks reaches" in rep.markdown
    entry = {
        "arena": PC, "overrides": {}, "radius": 0.16, "success": 0.995, "ci95": [0.985, 1.0],
        "drop": 0.0, "length": 48.25, "mean_return": 0.75, "episodes": 256,
        "train_episodes": 64, "first_pass": [21, 43, 66, 89], "device": "cpu:cpu",
        "hold_drop": 0.0, "hold_length": 120.0,
        "candidates": [{}, {}, {}],
        "per_target": {str(t): {"success": v, "episodes": 64}
                       for t, v in enumerate((1.0, 1.0, 1.0, 0.96))},
    }  # fmt: skip
    (tmp_path / "tour.json").write_text(json.dumps({"measurements": {PC: entry}}))
    rep = R.build_report(recs, results_root=tmp_path, n_boot=100)
    i = rep.markdown.index("## Without any information: a tour past every target")
    section = rep.markdown[i:].split("\n## ")[0]
    assert rep.tables["tour"] == {PC: 0.995}
    assert (
        "| 0.160 | 0.995 [0.985, 1.000] (256 episodes) | 0.000 | 48.2 | 0.750 | 0: 1.000, "
        "1: 1.000, 2: 1.000, 3: 0.960 | 21, 43, 66, 89 | 0.000 (120.0) |"
    ) in section
    label = next(x.split(" | ")[0] for x in section.splitlines() if "| 0.160 |" in x)
    for c in ("silence", "vq_k4", "engineered"):  # planted 0.48, 0.50, 0.90: all below
        row = next(x for x in section.splitlines() if x.startswith(f"{label} | {c} |"))
        assert row.endswith("| — | yes |")  # planted records carry no return
    entry.update(success=0.35, ci95=[0.3, 0.4])  # silence's 0.48 now lies above it
    (tmp_path / "tour.json").write_text(json.dumps({"measurements": {PC: entry}}))
    rep = R.build_report(recs, results_root=tmp_path, n_boot=100)
    i = rep.markdown.index("## Without any information: a tour past every target")
    lines = rep.markdown[i:].split("\n## ")[0].splitlines()
    assert next(x for x in lines if x.startswith(f"{label} | silence |")).endswith("| no |")


def test_records_outside_the_tables_are_listed(report):
    """Below-budget readings (and unknown specs) are listed, not silently dropped."""
    md = report.markdown
    i = md.index("## Records outside the paper's tables")
    assert "| main | uav_ugv | vq_k4 | 2,000,000 | 25 |" in md[i:]
    assert "not the 15,000,000-step budget" in md[i:]
    other = R.build_report(
        planted_ledger_records({("gpu_smoke", "uav_ugv", "engineered"): 1.0}, seeds=(0, 1)),
        n_boot=50,
    ).markdown
    assert "| gpu_smoke | uav_ugv | engineered | 15,000,000 | 2 |" in other
    assert "spec not in the paper's" in other


def test_records_outside_the_tables_sort_codebook_sizes_by_number():
    """``vq_k2`` < ``vq_k4`` < ``vq_k8`` < ``vq_k16``: numbers in names sort as numbers."""
    conds = ("vq_k16", "vq_k2", "vq_k8", "vq_k4")
    md = R.build_report(
        planted_ledger_records({("pilot", PC, c): 0.5 for c in conds}, seeds=(0, 1)),
        n_boot=50,
    ).markdown
    section = md[md.index("## Records outside the paper's tables") :]
    order = ("vq_k2", "vq_k4", "vq_k8", "vq_k16")
    at = [section.index(f"| pilot | {PC} | {c} |") for c in order]
    assert at == sorted(at)


def test_learning_curves_read_each_seed_at_the_logged_update_nearest_the_step():
    """The learning-curve table averages, over seeds, each record's reading nearest every
    step count, provided it lies within CURVE_TOLERANCE of it: a curve logged far from a step
    count (a long run's first point, 16 k steps, is no reading at 1 M) reads '—' there, and
    only step counts some budget reaches get a column."""
    recs = planted_ledger_records({("main", "uav_ugv", "vq_k4"): 1.0}, seeds=(0, 1))
    recs[0] = {**recs[0],
               "train_success_curve": [[16_384, 0.0], [1_100_000, 0.2], [2_000_000, 0.6]],
               "perplexity_curve": [[16_384, 1.0], [1_100_000, 1.5], [2_000_000, 3.0]]}  # fmt: skip
    recs[1] = {**recs[1], "train_success_curve": [[16_384, 0.0], [1_600_000, 0.4]],
               "perplexity_curve": [[16_384, 1.0], [1_600_000, 2.0]]}  # fmt: skip
    rep = R.build_report(recs, n_boot=50)
    t = rep.tables["learning_curves"]["main/uav_ugv/vq_k4"]
    assert R.CURVE_TOLERANCE == 0.25
    assert t["train success"][1_000_000] == pytest.approx(0.2)  # seed 1's 1.6 M is too far
    assert t["train success"][2_000_000] == pytest.approx(0.5)  # 1.6 M is within 0.5 M
    assert t["perplexity"][15_000_000] is None  # nothing logged near 15 M
    assert "| main | uav_ugv | vq_k4 | 2 | perplexity | 1.50 | 2.50 | — | — | — |" in rep.markdown
    assert "| 10M | 15M |" in rep.markdown and "30M" not in rep.markdown
    short = [{**r, "steps": 3_000_000} for r in recs]  # a 3M budget is not read at 5M+
    rep = R.build_report(short, n_boot=50)
    t = rep.tables["learning_curves"]["main/uav_ugv/vq_k4"]
    assert t["perplexity"][2_000_000] == pytest.approx(2.5)
    assert set(t["perplexity"]) == {1_000_000, 2_000_000}  # no column past the budget
    assert "No record carries a training curve" in R.build_report([], n_boot=10).markdown


def test_crossplay_of_other_runs_is_reported_beside_the_main_one(tmp_path):
    """A cross-play file of a run outside the paper's spec gets its own subsection (its
    planted global relabeling recovered in full); the main section still says it has none."""
    code = PlantedCode(n_seeds=4, group="G", seed=3)
    rollouts = [code.selfplay(s, 40) for s in range(4)]
    plan = X.plan_alignments(X.estimate_protocols(rollouts), seed=0)
    save_crossplay(
        planted_crossplay(code, plan), crossplay_path("cpu_3M", "uav_ugv", "vq_k4", tmp_path)
    )
    rep = R.build_report([], results_root=tmp_path, n_boot=200)
    assert "### Cross-play of another run: cpu_3M / uav_ugv / vq_k4" in rep.markdown
    assert "No cross-play records" in rep.markdown
    other = rep.tables["crossplay"]["other"]["cpu_3M_uav_ugv_vq_k4"]["analysis"]
    assert other.recovered["global"].estimate == pytest.approx(1.0)


def test_semantics_of_other_runs_is_reported_beside_the_main_one(tmp_path):
    """Self-play rollouts of a run outside the paper's spec get their own semantics
    subsection, where the planted sector code is significant; the main section says it has
    no rollouts."""
    for r in planted_semantics(seeds=tuple(range(4)), episodes=20, seed=5):
        save_selfplay(r, selfplay_dir("cpu_3M", "uav_ugv", "vq_k4", tmp_path))
    rep = R.build_report([], results_root=tmp_path, n_boot=200)
    assert "### What another run's code carries: cpu_3M / uav_ugv / vq_k4" in rep.markdown
    assert "No self-play rollouts" in rep.markdown
    other = rep.tables["semantics"]["other"]["cpu_3M/uav_ugv/vq_k4"]["table"]
    assert other["sector"].p_holm < 0.05


def test_diverged_seeds_are_named_and_stay_in_the_tables():
    """A seed recorded as diverged (success 0, return None, a curve reading None) is listed
    in the progress table and still counts in the condition's mean; a None curve reading
    is skipped, not read as a number."""
    recs = planted_ledger_records({("warmstart", PC, "vq_k4"): 0.5}, noise=0.0,
                                  seed_spread=0.0, seeds=(0, 1, 2, 3))  # fmt: skip
    recs[3] = {**recs[3], "success": 0.0, "return": None, "diverged": True,
               "perplexity_curve": [[1_000_000, 2.0], [2_000_000, None]],
               "train_success_curve": [[1_000_000, 0.0]]}  # fmt: skip
    recs[0] = {**recs[0], "perplexity_curve": [[1_000_000, 3.0], [2_000_000, 3.0]],
               "train_success_curve": [[1_000_000, 0.4]]}  # fmt: skip
    rep = R.build_report(recs, n_boot=50)
    assert f"| warmstart | {PC} | vq_k4 | 4/25 | 1 (seed 3) |" in rep.markdown
    assert R.diverged_seeds(recs) == {("warmstart", PC, "vq_k4"): [3]}
    t = rep.tables["learning_curves"][f"warmstart/{PC}/vq_k4"]["perplexity"]
    assert t[1_000_000] == pytest.approx(2.5) and t[2_000_000] == pytest.approx(3.0)
    assert R.curve_at([[1, 0.5], [2, None]], 2) is None
    means = R.seed_values(recs, "warmstart", PC, "vq_k4")
    assert means[3] == 0.0 and np.mean(list(means.values())) == pytest.approx(0.375)


def test_transfer_measurements_are_tabled(tmp_path):
    """Every results/transfer/*.json (``ratebound transfer --json``) becomes rows of mean
    success per target, with its channel overrides; without one the report says so."""
    import json

    doc = {
        "run_dir": "main_bimanual_engineered_x",
        "targets": [
            {"label": "source", "condition": "engineered", "channel_overrides": []},
            {
                "label": "letters",
                "condition": "vq_k4",
                "channel_overrides": [["init_codebook", "letters"]],
            },
        ],  # fmt: skip
        "per_seed": {
            "source": {"0": {"success": 1.0}, "1": {"success": 1.0}},
            "letters": {"0": {"success": 0.25}, "1": {"success": 0.75}},
        },
    }
    (tmp_path / "transfer").mkdir()
    (tmp_path / "transfer" / "x.json").write_text(json.dumps(doc))
    rep = R.build_report([], results_root=tmp_path, n_boot=100)
    t = rep.tables["transfer"]["x"]
    assert t["letters"]["n"] == 2 and t["letters"]["mean"] == 0.5
    assert "| letters | vq_k4 | init_codebook=letters | 2 | 0.500 ±" in rep.markdown
    assert "| source | engineered | — | 2 | 1.000 ± 0.000 |" in rep.markdown
    assert "No measurement (`results/transfer/`" in R.build_report([], n_boot=100).markdown


def test_held_out_success_is_decomposed_by_target(tmp_path):
    """With the counts file, each paper-budget record on a contact-rich arena is named by
    the targets its team solves: planted sets give the planted histogram; records of other
    budgets stay out; without the file the report says so."""
    import json

    counts = {"0": [32, 32, 32, 32], "1": [20, 30, 40, 38]}
    (tmp_path / "held_out_targets.json").write_text(json.dumps({PC: {"128": counts}}))
    base = dict(
        spec="main", arena=PC, condition="silence", steps=15_000_000,
        eval_episodes=128, config_hash="h", code_version="t", device="d", wall_s=1.0,
    )  # fmt: skip
    records = [
        {**base, "seed": 0, "success": 64 / 128},  # two targets
        {**base, "seed": 1, "success": 90 / 128},  # 20 + 30 + 40: three targets
        {**base, "seed": 1, "steps": 16_384, "success": 0.0},
    ]
    rep = R.build_report(records, results_root=tmp_path, n_boot=100)
    t = rep.tables["targets"][f"main/{PC}/silence"]
    assert t["n"] == 2 and t["histogram"]["2"] == 1 and t["histogram"]["3"] == 1
    row = (
        f"| main | {PC} | silence | 2 | 0.602 | 0.625 | 0 / 0 / 1 / 1 / 0 | 1–2 / 1–2 / 1–2 / 0–1 |"
    )
    assert row in rep.markdown
    assert "No counts (`results/held_out_targets.json`" in R.build_report([], n_boot=100).markdown


def test_transfer_rows_name_the_targets_solved_where_counts_exist(tmp_path):
    """A transfer measurement on an arena with stored counts gets, per target channel, the
    seeds by number of targets solved; a success no target set explains is flagged."""
    import json

    (tmp_path / "transfer").mkdir()
    doc = {
        "run_dir": "r",
        "source": {"config": {"arena": PC, "eval_episodes": 128}},
        "targets": [{"label": "silence", "condition": "silence", "channel_overrides": []}],
        "per_seed": {"silence": {"0": {"success": 0.25}, "1": {"success": 33 / 128}}},
    }
    (tmp_path / "transfer" / "r.json").write_text(json.dumps(doc))
    counts = {PC: {"128": {"0": [32, 32, 32, 32], "1": [32, 32, 32, 32]}}}
    (tmp_path / "held_out_targets.json").write_text(json.dumps(counts))
    md = R.build_report([], results_root=tmp_path, n_boot=100).markdown
    assert "| 0 / 1 / 0 / 0 / 0 + 1 unexplained |" in md


def _section(markdown: str, title: str) -> str:
    i = markdown.index(f"## {title}")
    return markdown[i:].split("\n## ")[0]


def _probe(bits: float, hi: float) -> dict:
    return {"bits": bits, "ci95": [max(bits - 0.01, 0.0), hi], "raw_bits": bits,
            "accuracy": 0.61, "chance": 0.25, "success": 0.125}  # fmt: skip


def test_disclosure_section_reports_a_planted_measurement(tmp_path):
    """A planted disclosure of 0.310 bits [0.300, 0.400] on the partial arena is tabled with
    its probe, device and episodes; it breaks the 0.1-bit requirement, a 0.9 informed team
    breaks the 0.95 one and a spec that differs outside ``backdrive`` breaks the third, each
    named; entries the issue asks for and the file lacks read "not measured"."""
    import json

    probes = {"still": _probe(0.31, 0.40), "follower_3": _probe(0.05, 0.09)}
    record = {"arena": PC, "overrides": {}, "bits": 0.31, "ci95": [0.30, 0.40],
              "probe": "still", "best_probe_success": 0.125, "episodes": 384,
              "device": "cpu:planted", "code_version": "feed123", "probes": probes}  # fmt: skip
    (tmp_path / "disclosure.json").write_text(
        json.dumps({"what": "planted", "measurements": {PC: record}})
    )
    (tmp_path / f"{PC}_informed.json").write_text(
        json.dumps({PC: {"success": 0.9, "ci95": [0.87, 0.93], "episodes": 512}})
    )
    base = {"horizon": 120, "tolerance": 0.07, "backdrive": 0.0}
    specs = {PC: base, LEGACY_PARTIAL: {**base, "backdrive": 1.0, "tolerance": 0.08}}
    rep = R.build_report([], results_root=tmp_path, n_boot=50, specs=specs)
    sec = _section(rep.markdown, "Disclosure")
    assert (
        f"| `{PC}` | partial | — | 0.310 [0.300, 0.400] | still | 0.125 | 384 | cpu:planted |"
        in sec
    )
    assert "| still | 0.310 [0.300, 0.400] | +0.310 | 0.610 | 0.250 | 0.125 |" in sec
    assert "| follower_3 | 0.050 [0.040, 0.090] |" in sec
    assert "success 0.900 [0.870, 0.930] over 512 episodes" in sec
    assert rep.tables["disclosure"]["requirements"] == {
        "disclosure": False, "informed": False, "appendix": False
    }  # fmt: skip
    assert "upper end 0.400 bits | FAILS |" in sec and "differ on `tolerance` | FAILS |" in sec
    assert "| rigid arena | not measured |" in sec
    # the same arena meeting all three, and nothing measured at all
    record.update(bits=0.0, ci95=[0.0, 0.02])
    (tmp_path / "disclosure.json").write_text(json.dumps({"measurements": {PC: record}}))
    (tmp_path / f"{PC}_informed.json").write_text(
        json.dumps({PC: {"success": 0.99, "ci95": [0.98, 1.0], "episodes": 512}})
    )
    specs[LEGACY_PARTIAL]["tolerance"] = 0.07
    rep = R.build_report([], results_root=tmp_path, n_boot=50, specs=specs)
    assert set(rep.tables["disclosure"]["requirements"].values()) == {True}
    rep = R.build_report([], results_root=tmp_path / "none", n_boot=50)
    sec = _section(rep.markdown, "Disclosure")
    assert sec.count("not measured") == 3 + len(R.DISCLOSURE_EXPECTED)


def _paper_part(rep, name: str) -> str:
    """A section's computed numbers without its earlier-construction part, as text."""
    return repr({k: v for k, v in rep.tables[name].items() if k != "earlier"})


def test_earlier_construction_never_enters_the_paper_arenas_statistics():
    """Records of the earlier construction (wildly different means on every partial-arena spec)
    change nothing computed for the paper's arenas, and are tabled beside them, labelled."""
    earlier = {(s, LEGACY_PARTIAL, c): v for (s, a, c), v in PLANTED.items() if a == PC}
    earlier = {k: 1.0 - v for k, v in earlier.items()}
    extra = planted_ledger_records(earlier, noise=0.05, seed_spread=0.05, seed=5)
    base = R.build_report(_records(), n_boot=200)
    both = R.build_report(_records() + extra, n_boot=200)
    for name in ("main", "estimator", "warmstart", "warmstart_letters", "mappo", "rate_sweep"):
        assert _paper_part(both, name) == _paper_part(base, name), name
    assert set(both.tables["main"]["matched"]) == set(SPECS["main"].arenas)
    old = both.tables["main"]["earlier"]["summary"][(LEGACY_PARTIAL, "silence")]
    assert old["n"] == 25 and old["mean"] == pytest.approx(0.52, abs=0.04)
    assert both.tables["earlier"]["warmstart"]["warm"]["mean"] == pytest.approx(0.15, abs=0.04)
    assert base.tables["main"]["earlier"]["summary"][(LEGACY_PARTIAL, "silence")] == {"n": 0}
    assert f"| partial, {R.EARLIER_LABEL} | silence | 25 |" in both.markdown
    found = dict(_contrasts(both.tables))
    marked = {p: c["same_as"] for p, c in found.items() if "same_as" in c}
    assert marked["earlier/warmstart/engineered-cold"] == "main/earlier/matched"
    assert all(target in found and "same_as" not in found[target] for target in marked.values())
    assert both.markdown.count(f": {R.EARLIER_LABEL}") >= 6  # every partial-arena spec section
