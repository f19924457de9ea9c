"""The four figures draw from data (and from missing data) without error."""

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
