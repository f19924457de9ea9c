"""The four figures, and our warm-start controls' figure, draw from data (and from missing
data) without error."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import LineCollection

from empirics.analysis import figures as F
from empirics.analysis import report as R
from empirics.analysis.rollouts import CrossPlayOutcomes
from empirics.analysis.synthetic import planted_ledger_records
from empirics.experiments.ledger import Ledger
from empirics.experiments.specs import PARTIAL, SPECS


def _ledger_records(tmp_path) -> list[dict]:
    """Planted main-spec records written to a ledger file and read back, as the report reads
    them; 6 seeds, with one below-budget record that no figure may show."""
    effects = {
        (arena, c): mean
        for arena in ("uav_ugv", PARTIAL)
        for c, mean in (("oracle", 0.95), ("engineered", 0.9), ("vq_k4", 0.6), ("silence", 0.3))
    }
    planted = planted_ledger_records(
        {("main", a, c): m for (a, c), m in effects.items()}, seeds=range(6), seed=3
    )
    planted += planted_ledger_records({("main", "uav_ugv", "vq_k4"): 0.0}, steps=1000)
    ledger = Ledger(tmp_path / "ledger.jsonl")
    for record in planted:
        ledger.append(record)
    return ledger.records()


def _ledger_mean(records, arena: str, condition: str, minus: str | None = None) -> float:
    """The mean success read straight from ledger records at the main budget (minus another
    condition's success on the same seed)."""
    steps = SPECS["main"].steps

    def per_seed(c):
        return {
            r["seed"]: r["success"]
            for r in records
            if r["arena"] == arena and r["condition"] == c and r["steps"] == steps
        }

    a = per_seed(condition)
    b = per_seed(minus) if minus else dict.fromkeys(a, 0.0)
    return float(np.mean([a[s] - b[s] for s in sorted(set(a) & set(b))]))


def test_all_four_figures(tmp_path):
    """Each figure function returns a figure with the expected panels and saves as PNG; the
    coupling figure's bars and the bimodal figure's mean bars, drawn from ledger records as the
    report draws them, are the means read straight from the ledger."""
    records = _ledger_records(tmp_path)
    main = SPECS["main"]
    data = {
        a: {c: R.seed_values(records, "main", a, c) for c in main.conditions} for a in main.arenas
    }
    arenas = ("uav_ugv", PARTIAL, "bihumanoid")
    f1 = F.fig1_coupling(data, arenas, {})
    assert len(f1.axes) == 2
    left, right = f1.axes
    conditions = ("oracle", "engineered", "vq_k4")
    bars = left.patches
    assert len(bars) == len(conditions) * len(arenas)
    for k, cond in enumerate(conditions):
        for i, arena in enumerate(arenas[:2]):
            expect = _ledger_mean(records, arena, cond, minus="silence")
            assert bars[k * len(arenas) + i].get_height() == pytest.approx(expect, abs=1e-12)
        assert np.isnan(bars[k * len(arenas) + 2].get_height())
    expect = _ledger_mean(records, PARTIAL, "engineered", minus="vq_k4")
    assert right.patches[1].get_height() == pytest.approx(expect, abs=1e-12)
    f2 = F.fig2_bimodal(data[PARTIAL], arena="the named arena")
    assert len(f2.axes) == 2 and f2.axes[0].get_title().startswith("the named arena:")
    mean_bars = [c for c in f2.axes[0].collections if isinstance(c, LineCollection)]
    heights = [float(c.get_segments()[0][0, 1]) for c in mean_bars]
    expected = [_ledger_mean(records, PARTIAL, c) for c in ("oracle", "engineered")]
    expected += [_ledger_mean(records, PARTIAL, c) for c in ("vq_k4", "silence")]
    assert heights == pytest.approx(expected, abs=1e-12)
    rng = np.random.default_rng(0)
    s = rng.random((4, 5, 5))
    e = np.ones((4, 5, 5), dtype=int)
    for m in range(1, 4):
        np.fill_diagonal(e[m], 0)
    out = CrossPlayOutcomes(tuple(range(5)), ("none", "global", "per_context", "shuffled"), s, e)
    f3 = F.fig3_crossplay(out, {"global": 0.2})
    assert len(f3.axes) == 5  # four panels and a colour bar
    assert "recovers 0.200" in f3.axes[1].get_title()
    per = data[PARTIAL]
    f4 = F.fig4_warmstart(per["silence"], per["oracle"], per["engineered"], per["silence"])
    assert "6 paired seeds" in f4.axes[0].get_title()
    for i, fig in enumerate((f1, f2, f3, f4)):
        path = F.save(fig, tmp_path / f"f{i}.png")
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_warm_controls_joins_each_seed_across_its_columns(tmp_path):
    """One line per seed through the columns holding it (a seed missing from one column
    joins the others), a mean bar per column with data, an empty column labelled as such."""
    columns = {
        "cold start": {0: 1.0, 1: 0.5, 2: 0.75},
        "warm start": {0: 0.25, 1: 0.0},
        "letters": {},
        "fresh receiver": {0: 1.0, 1: 1.0, 2: 0.5},
    }
    fig = F.warm_controls(columns, {"engineered": {0: 1.0}, "silence": {}})
    (ax,) = fig.axes
    seed_lines = [ln for ln in ax.get_lines() if ln.get_color() == "0.6"]
    assert sorted(tuple(ln.get_xdata()) for ln in seed_lines) == [(0, 1, 3), (0, 1, 3), (0, 3)]
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert labels[2] == "letters\n(no records)" and labels[0] == "cold start\n(n=3)"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["engineered"]
    assert F.save(fig, tmp_path / "w.png").read_bytes()[:4] == b"\x89PNG"
