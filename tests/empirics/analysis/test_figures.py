"""The four figures, and our warm-start controls' figure, draw from data (and from missing
data) without error."""

from __future__ import annotations

import numpy as np

from empirics.analysis import figures as F
from empirics.analysis.rollouts import CrossPlayOutcomes


def test_all_four_figures(tmp_path):
    """Each figure function returns a figure with the expected panels and saves as PNG."""
    rng = np.random.default_rng(0)
    per = {
        c: {s: float(rng.random()) for s in range(6)}
        for c in ("oracle", "engineered", "vq_k4", "silence")
    }
    data = {"uav_ugv": per, "bimanual": per, "bihumanoid": {}}
    f1 = F.fig1_coupling(data, ("uav_ugv", "bimanual", "bihumanoid"), {})
    assert len(f1.axes) == 2
    f2 = F.fig2_bimodal({"vq_k4": per["vq_k4"]})
    assert len(f2.axes) == 2
    s = rng.random((4, 5, 5))
    e = np.ones((4, 5, 5), dtype=int)
    for m in range(1, 4):
        np.fill_diagonal(e[m], 0)
    out = CrossPlayOutcomes(tuple(range(5)), ("none", "global", "per_context", "shuffled"), s, e)
    f3 = F.fig3_crossplay(out, {"global": 0.2})
    assert len(f3.axes) == 5  # four panels and a colour bar
    assert "recovers 0.200" in f3.axes[1].get_title()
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
