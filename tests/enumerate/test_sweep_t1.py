"""Tests of enumerate.sweep_t1: the waste fraction is a property of the parameters."""

from __future__ import annotations

import pytest

from enumerate import sweep_t1


def test_waste_moves_with_the_parameters():
    """Across nuisance sizes and safe values the waste fraction spans a wide range: zero
    without a nuisance, growing with the nuisance entropy at fixed safe value."""
    rows = sweep_t1.sweep((1, 2, 3), (0.5,), (0.6, 0.8))
    lo, hi = sweep_t1.waste_range(rows)
    assert lo == pytest.approx(0.0, abs=1e-9) and hi > 0.5
    for s in (0.6, 0.8):
        w = [r["waste_fraction"] for r in rows if r["safe_value"] == s]
        assert w[0] < w[1] < w[2]
    by_safe = {r["safe_value"]: r["waste_fraction"] for r in rows if r["n_nuisance"] == 2}
    assert by_safe[0.6] != pytest.approx(by_safe[0.8], abs=1e-3)


def test_waste_range_needs_communication_value():
    """waste_range refuses rows without communication value."""
    with pytest.raises(ValueError):
        sweep_t1.waste_range([{"optimal_value": 1.0, "silent_value": 1.0, "waste_fraction": 0}])


def test_t3_family_zero_loss_rate():
    """The T3 paired-target family needs R0 = 2 bits (every target has its own best action),
    and the information-constrained value at log2 K bits is at least the K-letter optimum
    (0.95 at K = 2, 0.975 at K = 3, from the family's hand-derived table)."""
    from fractions import Fraction

    from enumerate import family_t3

    out = sweep_t1.t3_value_curve()
    assert out["zero_loss_rate"] == pytest.approx(2.0, abs=1e-9)
    for rate, value, k in zip(out["rate"][:2], out["value"][:2], (2, 3)):
        hand = float(family_t3.paired_targets_hand_value(k, Fraction(9, 10)))
        assert value >= hand - 1e-9
        assert out["loss"][out["rate"].index(rate)] > 0
    assert out["loss"][-1] == pytest.approx(0.0, abs=1e-12)
