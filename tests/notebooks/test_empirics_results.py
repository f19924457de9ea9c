"""Executes notebooks/empirics_results.ipynb end to end on the committed results."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

ROW = re.compile(
    r"^(?P<arena>\w+)\s+(?P<cond>\w+)\s+(?P<n>\d+)\s+(?P<mean>[\d.]+) ± (?P<hw>[\d.]+)\s+"
    r"(?P<iqm>[\d.]+) \[(?P<lo>[\d.]+), (?P<hi>[\d.]+)\]",
    re.M,
)
SHARE = re.compile(
    r"^share recovered, (?P<map>\w+)\s+(?P<est>-?[\d.]+) \[(?P<lo>-?[\d.]+), (?P<hi>-?[\d.]+)\]",
    re.M,
)


def _texts(nb) -> list[str]:
    """The printed text of every code cell (one string per cell)."""
    return [
        "".join(out.get("text", "") for out in cell.get("outputs", []))
        for cell in nb.cells
        if cell.cell_type == "code"
    ]


def _images(nb) -> list[int]:
    """Per code cell, how many PNG figures it displayed."""
    return [
        sum("image/png" in out.get("data", {}) for out in cell.get("outputs", []))
        for cell in nb.cells
        if cell.cell_type == "code"
    ]


@pytest.mark.notebook
def test_empirics_results_notebook_runs(run_notebook):
    """The results notebook runs without a cell error on the committed ledger, cross-play
    outcomes and rollouts; its table agrees with the ledger, it draws its figures, and the
    shares of the self-play gap it prints are those ``crossplay.analyse`` computes."""
    from empirics.analysis import crossplay as X
    from empirics.analysis import stats
    from empirics.analysis.report import seed_values
    from empirics.analysis.rollouts import crossplay_path, load_crossplay
    from empirics.experiments.ledger import Ledger, default_ledger_path
    from empirics.experiments.specs import SPECS

    nb = run_notebook("empirics_results.ipynb")
    texts = _texts(nb)
    text = "".join(texts)

    # the summary table: every main-table row, numbers from the ledger, "no records" where
    # the ledger has none (so the check follows the ledger as runs land)
    rows = {(m["arena"], m["cond"]): m for m in ROW.finditer(text)}
    records = Ledger(default_ledger_path()).records()
    spec = SPECS["main"]
    assert all(len(seed_values(records, "main", "uav_ugv", c)) == 25 for c in spec.conditions)
    for arena in spec.arenas:
        for cond in spec.conditions:
            v = seed_values(records, "main", arena, cond)
            if not v:
                assert (arena, cond) not in rows
                assert re.search(rf"^{arena}\s+{cond}\s+0  no records$", text, re.M)
                continue
            row = rows[(arena, cond)]
            assert int(row["n"]) == len(v)
            m = stats.mean_ci([v[s] for s in sorted(v)])
            assert float(row["mean"]) == pytest.approx(m.mean, abs=6e-4)
            assert float(row["hw"]) == pytest.approx(m.half_width, abs=6e-4)
            assert float(row["lo"]) <= float(row["iqm"]) <= float(row["hi"])

    # figures: strip plot, learning curves, cross-play heatmaps
    assert sum(_images(nb)) >= 3
    crossplay_cell = next(i for i, t in enumerate(texts) if "share recovered" in t)
    assert _images(nb)[crossplay_cell] == 1

    # cross-play: the committed outcomes are used, and the shares are the analysis' own
    assert "no cross-play outcomes yet" not in text
    assert "main_uav_ugv_vq_k4.npz: 25 seeds, 600 ordered pairs of distinct seeds" in text
    shares = {m["map"]: m for m in SHARE.finditer(text)}
    assert set(shares) == {"global", "per_context", "shuffled"}
    res = X.analyse(load_crossplay(crossplay_path("main", "uav_ugv", "vq_k4")), n_boot=10)
    for name, m in shares.items():
        est, lo, hi = (float(m[k]) for k in ("est", "lo", "hi"))
        assert all(math.isfinite(x) for x in (est, lo, hi))
        assert -0.5 <= lo <= est <= hi <= 1.5
        assert est == pytest.approx(res.recovered[name].estimate, abs=6e-4)
    assert float(shares["global"]["est"]) > float(shares["shuffled"]["hi"])

    # learning curves and semantics sections printed their readings
    assert re.search(r"^train_success_curve\s+uav_ugv/vq_k4: ", text, re.M)
    assert re.search(r"^perplexity_curve\s+uav_ugv/vq_k4: ", text, re.M)
    assert "uav_ugv/oracle" not in "".join(
        line for line in text.splitlines() if line.startswith("perplexity_curve")
    )
    sector = re.search(r"^sector\s+(\S+)\s+(\S+)", text, re.M)
    assert sector and np.isfinite(float(sector[2]))
    assert "decoder code -> sector: within seed" in text
