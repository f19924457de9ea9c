"""Seeds that learn and then lose (:mod:`empirics.analysis.forgetting`): a smoothed curve's
peak against its end, grouped per run, and the report section built on it."""

from __future__ import annotations

import doctest

import pytest
from hypothesis import given
from hypothesis import strategies as st

from empirics.analysis import forgetting as F
from empirics.analysis.report.document import render
from empirics.analysis.report.learning import forgetting_section


def _curve(values, every=1_000_000):
    return [[16_384 + i * every, v] for i, v in enumerate(values)]


RISE = [0.0, 0.3, 0.6, 0.9, 0.95, 1.0, 1.0, 1.0, 1.0, 1.0]
RISE_THEN_FALL = [0.0, 0.3, 0.6, 0.9, 0.95, 1.0, 0.9, 0.6, 0.5, 0.5]


def _record(seed, curve, success, spec="main", arena="bimanual_pc", condition="vq_k4",
            device="gpu:NVIDIA H100 80GB HBM3 x1", steps=15_000_000):  # fmt: skip
    return {"spec": spec, "arena": arena, "condition": condition, "seed": seed,
            "steps": steps, "success": success, "device": device,
            "train_success_curve": _curve(curve)}  # fmt: skip


@given(st.lists(st.floats(0, 1), min_size=3, max_size=30), st.integers(1, 5))
def test_the_end_never_lies_above_the_peak(values, window):
    """The end is one of the windows the peak is the highest of, so the drop is >= 0; a
    seed is lost exactly when the drop exceeds the margin."""
    t = F.trajectory(_curve(values), window)
    if len(values) < window:
        assert t is None
        return
    assert t.drop() >= -1e-12
    assert t.lost(0.1) == (t.drop() > 0.1)


def test_one_lucky_update_is_no_peak():
    """A single high reading among low ones is averaged with its neighbours: no seed is
    lost for it at the default window and margin."""
    t = F.trajectory(_curve([0.4, 0.4, 0.4, 0.65, 0.4, 0.4, 0.4, 0.4]))
    assert t.peak == pytest.approx((0.4 + 0.4 + 0.65) / 3)
    assert not t.lost()
    assert F.trajectory(_curve([0.4, 0.4, 0.4, 0.65, 0.4]), window=1).lost()


def test_a_rise_is_kept_and_a_rise_then_fall_is_lost():
    """A curve that rises and stays is kept; one that rises to 1 and decays to 0.5 is lost,
    with its peak where the first full window reaches 1."""
    assert not F.trajectory(_curve(RISE)).lost()
    t = F.trajectory(_curve(RISE_THEN_FALL))
    assert t.lost()
    assert t.end == pytest.approx((0.6 + 0.5 + 0.5) / 3)
    assert t.peak == pytest.approx((0.95 + 1.0 + 0.9) / 3)
    assert t.peak_steps == 16_384 + 5 * 1_000_000  # the first of two windows at 0.95


def test_a_diverged_or_short_curve_has_no_trajectory():
    """A non-finite reading (stored as None) or fewer readings than a window give None, and
    by_group leaves such seeds out."""
    assert F.trajectory([[0, 0.1], [1, None], [2, 0.3]]) is None
    assert F.trajectory([[0, 0.1], [1, 0.2]]) is None
    recs = [_record(0, RISE, 1.0), {**_record(1, RISE, 1.0), "train_success_curve": [[0, None]]}]
    (g,) = F.by_group(recs)
    assert g.n == 1


def test_groups_split_runs_and_the_shortfall_share_is_the_lost_seeds_part():
    """Groups are per spec, arena, condition and budget; the share of shortfall is the lost
    seeds' sum of 1 - success over the group's; it is None where nothing is missing."""
    recs = [
        _record(0, RISE, 1.0),
        _record(1, RISE, 0.8),
        _record(2, RISE_THEN_FALL, 0.4),
        _record(0, RISE, 1.0, condition="engineered"),
        _record(0, RISE_THEN_FALL, 0.5, steps=60_000_000, spec="long"),
    ]
    groups = {(g.spec, g.condition, g.steps): g for g in F.by_group(recs)}
    assert set(groups) == {("main", "vq_k4", 15_000_000), ("main", "engineered", 15_000_000),
                           ("long", "vq_k4", 60_000_000)}  # fmt: skip
    g = groups[("main", "vq_k4", 15_000_000)]
    assert list(g.lost) == [2] and list(g.kept) == [0, 1]
    assert g.shortfall_share == pytest.approx(0.6 / (0.2 + 0.6))
    assert g.mean_success(True) == pytest.approx(0.4)
    assert g.mean_success(False) == pytest.approx(0.9)
    assert groups[("main", "engineered", 15_000_000)].shortfall_share is None


def test_the_section_lists_gpu_runs_with_lost_seeds_and_reads_the_paper_arena():
    """Only GPU records count; a group without a lost seed is counted, not listed; the
    closing sentence gives the paper arena's lost seeds and their share per condition."""
    recs = [
        _record(0, RISE, 1.0),
        _record(1, RISE_THEN_FALL, 0.5),
        _record(2, RISE_THEN_FALL, 0.5),
        _record(3, RISE, 0.5),
        _record(0, RISE, 1.0, condition="silence"),
        _record(0, RISE_THEN_FALL, 0.2, device="cpu:2-core sandbox", spec="cpu_main_1M"),
    ]
    section = forgetting_section(recs)
    md = "\n".join(render(section))
    assert "| main | bimanual_pc | vq_k4 | 15 M | 4 | 2 (1, 2) |" in md
    assert "cpu_main_1M" not in md
    assert "1 of 2 groups lose no seed" in md
    assert "silence 0 of 1; vq_k4 2 of 4, holding 67% of its shortfall" in md
    assert section.tables["main/bimanual_pc/vq_k4/15000000"]["lost"] == [1, 2]
    empty = "\n".join(render(forgetting_section([recs[-1]])))
    assert "No GPU record carries a training curve yet." in empty


def test_a_window_of_no_readings_is_refused():
    """A window below one reading is a caller's error, named."""
    with pytest.raises(ValueError, match="window must be at least 1"):
        F.windows([[0, 0.1]], 0)


def test_the_modules_examples_hold():
    """The docstring examples give the stated output."""
    result = doctest.testmod(F)
    assert result.attempted > 0 and result.failed == 0
