"""Tests of enumerate/sweep_t2.py: exact compression loss, exponent fits, the T2 tables."""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest

from enumerate import family_t2, sweep_t2


def test_information_values_coin():
    """Guessing a fair coin: 1/2 before seeing it, 1 once it is observed."""
    eye = np.array([[F(1), F(0)], [F(0), F(1)]], dtype=object)
    vals = sweep_t2.information_values([F(1, 2), F(1, 2)], eye, eye, eye, 3, exact=True)
    assert vals == [F(1, 2), F(1), F(1)]


def test_flag_loss_exact_small_horizons():
    """The flag's loss at H = 1, 2, 3 is 0, eps/2, (eps + 1 - (1-eps)^2)/2, as Fractions."""
    eps = F(1, 1000)
    c = sweep_t2.compression_loss(family_t2.flag(), [1, 2, 3])
    assert c.exact and c.error_bound == 0
    assert c.loss == (0, eps / 2, (eps + 1 - (1 - eps) ** 2) / 2)
    assert all(isinstance(x, F) for x in c.loss)
    assert c.j_star == (1, 2, 3)  # the omniscient receiver always names the state


@pytest.mark.parametrize(
    "fam, H",
    [
        (family_t2.healing("1/2", "1/10"), 4),
        (family_t2.flag("1/10"), 4),
        (family_t2.chain("1/2", "1/4"), 3),
    ],
    ids=["healing", "flag", "chain"],
)
def test_values_match_the_independent_evaluator(fam, H):
    """J(H) and J*(H) equal theory.evaluate's exact best-response values of the receiver
    against the per-step code sender and against a sender forwarding its whole view."""
    from theory import evaluate

    model = fam.model.with_horizon(H)
    j = evaluate.best_response(model, (fam.sender_policy(), None), 1).value
    n_obs = model.n_observations[0]
    full = model.with_channel((n_obs, 1))
    forward = family_t2.PerStepCodeSender.identity(n_obs)
    j_star = evaluate.best_response(full, (forward, None), 1).value
    curve = sweep_t2.compression_loss(fam, [H])
    assert (j, j_star) == (curve.j[0], curve.j_star[0])


@pytest.mark.parametrize(
    "fam",
    [family_t2.healing("1/20"), family_t2.chain("1/20", "1/4"), family_t2.chain("7/20", "1/4")],
    ids=["healing", "chain-slow", "chain"],
)
def test_float_path_within_stated_bound(fam):
    """The float64 path (merged beliefs) is within its stated error bound of the exact loss."""
    hs = [2, 5, 9, 16]
    ex = sweep_t2.compression_loss(fam, hs, exact=True)
    fl = sweep_t2.compression_loss(fam, hs, exact=False)
    assert fl.error_bound > 0
    for a, b in zip(ex.loss, fl.loss):
        assert abs(float(a) - b) <= fl.error_bound


def test_fit_recovers_power_laws():
    """The log-log fit returns the exponent of an exact power law with zero residual, and
    respects the window."""
    hs = sweep_t2.horizon_grid(4, 64)
    fit = sweep_t2.fit_exponent(hs, [3 * h**1.5 for h in hs])
    assert fit.exponent == pytest.approx(1.5, abs=1e-12) and fit.residual < 1e-12
    mixed = [h if h < 16 else h**2 for h in hs]
    assert sweep_t2.fit_exponent(hs, mixed, (16, 64)).exponent == pytest.approx(2, abs=1e-12)
    assert sweep_t2.fit_exponent(hs, mixed, (4, 15)).exponent == pytest.approx(1, abs=1e-12)


def test_fit_rejects_bad_windows():
    """A window with under two horizons, or a zero loss in it, raises ValueError."""
    with pytest.raises(ValueError, match="two distinct"):
        sweep_t2.fit_exponent([2, 4], [1, 2], (3, 3))
    with pytest.raises(ValueError, match="non-positive"):
        sweep_t2.fit_exponent([1, 2, 4], [0, 1, 2])


def test_horizon_grid():
    """The grid is log-spaced, increasing, and includes both ends."""
    g = sweep_t2.horizon_grid(8, 128)
    assert g[0] == 8 and g[-1] == 128 and list(g) == sorted(set(g))
    with pytest.raises(ValueError):
        sweep_t2.horizon_grid(0, 4)


@pytest.fixture(scope="module")
def rows():
    """The full T2 table at the default window, float64 path (computed once for this module;
    test_exact_and_float_rows_agree ties it to the exact path)."""
    return sweep_t2.t2_table(exact=False)


def test_exact_and_float_rows_agree(rows):
    """An exact (Fraction) healing row fits the same exponent as the float64 row, and every
    float row's error bound is negligible against its losses."""
    fam = sweep_t2.table_families()[4][0]  # healing at rho = 1.9
    grid = sweep_t2.horizon_grid(*sweep_t2.DEFAULT_H_RANGE)
    exact = sweep_t2.compression_loss(fam, grid, exact=True)
    assert exact.exact and all(isinstance(x, F) for x in exact.loss)
    k = sweep_t2.fit_exponent(exact.horizons, exact.loss).exponent
    assert k == pytest.approx(rows[4].exponent, abs=1e-9)
    assert all(not r.exact and r.error_bound < 1e-7 for r in rows)


def test_flag_exponent_far_above_stable_families(rows):
    """The flag's fitted exponent is about 2 and exceeds every stable (rho < 1) healing row and
    every chain row (even chain at rho > 1.6) by more than 0.5; those sit about 1."""
    (flag,) = [r.exponent for r in rows if r.family == "flag"]
    others = [r.exponent for r in rows if r.family == "chain" or r.rho < 1]
    assert len(others) == 6
    assert abs(flag - 2) < 0.15
    assert all(abs(x - 1) < 0.15 for x in others)
    assert flag - max(others) > 0.5


def test_table_rows_and_shape(rows):
    """Both tables: 6 healing rows at the paper's rho values, 4 chain rows with rho from ~0.09
    to ~1.66, one flag row at rho = 2; the computed rows have the paper's shape (healing rising
    with rho)."""
    from proofs_checks.t2 import check_table_shape

    fams = [r.family for r in rows]
    assert fams == ["healing"] * 6 + ["chain"] * 4 + ["flag"]
    assert [r.rho for r in rows[:6]] == [F(1, 5), F(1, 2), F(1), F(8, 5), F(19, 10), F(99, 50)]
    chain = [float(r.rho) for r in rows[6:10]]
    assert chain[0] == pytest.approx(0.09, abs=0.01) and chain[-1] == pytest.approx(1.66, abs=0.01)
    assert rows[-1].rho == 2
    assert all(r.h_range == sweep_t2.DEFAULT_H_RANGE and r.residual < 0.2 for r in rows)
    heal = [r.exponent for r in rows[:6]]
    assert heal == sorted(heal) and heal[-1] - heal[0] > 0.5
    shape = check_table_shape(rows)
    assert shape.ok, shape.witness


@pytest.mark.slow
def test_window_sensitivity_trend():
    """Slow: moving the window right drives every stable (rho < 1) and chain exponent down
    towards 1, while the flag stays within 0.1 of 2 (its eps H is still small at H = 256)."""
    table = sweep_t2.window_sensitivity(((4, 64), (8, 128), (16, 256)))
    early, mid, late = (table[w] for w in ((4, 64), (8, 128), (16, 256)))
    for a, b, c in zip(early, mid, late):
        if a.family == "chain" or a.rho < 1:
            assert a.exponent > b.exponent > c.exponent > 1
        if a.family == "flag":
            assert all(abs(r.exponent - 2) < 0.1 for r in (a, b, c))
