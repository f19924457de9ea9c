"""The pilots' summary lines carry the statistics computed from the records they are given."""

from __future__ import annotations

import pytest

from empirics.analysis.pilot_lines import contrast_line, seed_line
from empirics.analysis.stats import paired_contrast


def _record(success: float, **extra) -> dict:
    return {"success": success, "wall_s": 12.5, "code_version": "abc1234", **extra}


def test_seed_line_orders_seeds_and_summarises_them():
    """Successes print in seed order; mean ± t half-width (t_{0.975,1} · 0.25 = 3.177), IQM and
    mean perplexity follow."""
    by_seed = {1: _record(0.5, perplexity_eval=2.0), 0: _record(1.0, perplexity_eval=4.0)}
    line = seed_line("rial", by_seed)
    assert line.startswith("rial n=2 success=[1.0, 0.5] mean=0.750±3.177 iqm=0.750 ")
    assert "wall=12.5 steps/s=None eval perplexity=3.00 code=abc1234" in line


def test_seed_line_counts_a_missing_perplexity_as_one():
    """Silent records have no eval perplexity: they count as one symbol."""
    assert "eval perplexity=1.00" in seed_line("silence", {0: _record(0.2), 1: _record(0.4)})


def test_seed_line_refuses_an_empty_condition():
    with pytest.raises(ValueError, match="no records for 'vq_k4'"):
        seed_line("vq_k4 ", {})


def test_contrast_line_prints_the_contrast_and_its_holm_p():
    """The paired contrast's mean, p, d_z, bound and seed counts appear, Holm only if given."""
    c = paired_contrast([1.0, 0.8, 0.6], [0.5, 0.6, 0.6])
    line = contrast_line("a - b", c, 0.5)
    assert line.startswith(f"a - b {c.mean:+.3f} ± {c.half_width:.3f} p={c.p:.4f} Holm=0.5000 ")
    assert line.endswith("improved/worse/tied=2/0/1")
    assert "Holm" not in contrast_line("a - b", c)
