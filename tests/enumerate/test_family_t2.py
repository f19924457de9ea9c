"""Tests of enumerate/family_t2.py: the healing, flag and chain constructions."""

from __future__ import annotations

import math
from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from enumerate import family_t2, sweep_t2
from theory.decpomdp import DecPOMDP
from theory.dobrushin import overlap

TABLE_LAMBDAS = [F(9, 10), F(3, 4), F(1, 2), F(1, 5), F(1, 20), F(1, 100), F(0)]


@pytest.mark.parametrize("lam", TABLE_LAMBDAS)
def test_healing_rho_is_its_formula(lam):
    """healing(lam) has rho = 2(1 - lam) exactly (d(T) = lam, d(Z) = 0)."""
    fam = family_t2.healing(lam)
    assert fam.rho == 2 * (1 - lam) == fam.rho_formula
    T = np.array(fam.model.transition[:, 0, 0, :])
    assert overlap(T) == lam


@settings(max_examples=25)
@given(st.fractions(0, 1, max_denominator=200), st.fractions(F(1, 200), 1, max_denominator=200))
def test_healing_rho_formula_on_its_domain(lam, eps):
    """For every 0 <= lam <= 1 - eps, rho = 2(1 - lam) exactly; beyond, the constructor refuses."""
    if lam > 1 - eps:
        with pytest.raises(ValueError, match="1 - eps"):
            family_t2.healing(lam, eps)
    else:
        assert family_t2.healing(lam, eps).rho == 2 * (1 - lam)


@settings(max_examples=25)
@given(st.fractions(0, 1, max_denominator=100), st.fractions(0, F(99, 100), max_denominator=100))
def test_chain_rho_is_its_formula(lam, eta):
    """chain(lam, eta) has rho = (1 - lam)(2 - eta) exactly."""
    fam = family_t2.chain(lam, eta)
    assert fam.rho == (1 - lam) * (2 - eta) == fam.rho_formula


def test_flag_is_healing_at_zero():
    """flag() is healing(0): named 'flag', never repairs, rho = 2."""
    fam = family_t2.flag()
    assert fam.name == "flag" and fam.params["lam"] == 0 and fam.rho == 2
    T = fam.model.transition[:, 0, 0, :]
    assert T[3, 3] == 1 and T[4, 4] == 1 and T[1, 3] == 1  # failures are absorbing


@pytest.mark.parametrize(
    "fam",
    [
        family_t2.healing("1/2"),
        family_t2.flag(),
        family_t2.chain("1/2", "1/4"),
        family_t2.chain("1/3", "1/5", n_cells=6, n_blocks=3),
    ],
    ids=lambda f: f.name,
)
def test_models_are_exact_rate_limited_decpomdps(fam):
    """Each family is an exact DecPOMDP whose sender alphabet is the code's, within its rate,
    and smaller than the sender's view (the channel cannot carry the view)."""
    m = fam.model
    assert isinstance(m, DecPOMDP) and m.exact
    K = fam.code.shape[1]
    assert m.messages == (K, 1) and math.log2(K) <= m.rates[0] + 1e-12
    assert K < m.n_observations[0]
    assert all(sum(row) == 1 for row in fam.code)
    assert fam.cannot_carry  # documented
    inst = fam.filter_instance()
    assert inst.exact and inst.code.shape == fam.code.shape


def test_flag_per_step_loss_closed_form():
    """The flag's per-step loss is (1/2)(1 - (1-eps)^t): the deployed belief never learns the
    failure mode, and P(failed by t) = 1 - (1-eps)^t."""
    fam = family_t2.flag("1/50")
    inst = fam.filter_instance()
    o = sweep_t2.information_values(
        inst.initial, inst.transition, inst.observation, inst.reward, 8, exact=True
    )
    d = sweep_t2.information_values(
        inst.initial, inst.transition, inst.message_likelihood, inst.reward, 8, exact=True
    )
    eps = F(1, 50)
    assert [a - b for a, b in zip(o, d)] == [(1 - (1 - eps) ** t) / 2 for t in range(8)]


def test_chain_per_step_loss_closed_form():
    """Chain's per-step loss is (1/2)(1-eta) sum_{k<t} (eta(1-lam))^k: the lost within-block
    position is re-injected at each sighting but shrinks by eta(1-lam) per step, not by rho."""
    lam, eta = F(1, 20), F(1, 4)
    inst = family_t2.chain(lam, eta).filter_instance()
    o = sweep_t2.information_values(
        inst.initial, inst.transition, inst.observation, inst.reward, 6, exact=True
    )
    d = sweep_t2.information_values(
        inst.initial, inst.transition, inst.message_likelihood, inst.reward, 6, exact=True
    )
    want = [F(1, 2) * (1 - eta) * sum((eta * (1 - lam)) ** k for k in range(t)) for t in range(6)]
    assert [a - b for a, b in zip(o, d)] == want


def test_distortion_and_propagation_mechanisms():
    """Exact recursion terms: healing propagates its error with factor 1 - lam and injects at
    most eps/2 per step; chain injects (1-eta)/2 per step and propagates with eta(1-lam) < 1
    although its rho = (1-lam)(2-eta) > 1."""
    from theory.dobrushin import error_profile

    lam, eps = F(1, 10), F(1, 50)
    prof = error_profile(family_t2.healing(lam, eps).filter_instance(), 6)
    assert prof.propagated[0] == 0
    assert all(p == (1 - lam) * e for p, e in zip(prof.propagated[1:], prof.error))
    assert all(0 < d <= eps / 2 for d in prof.distortion)
    assert all(e == p + d for e, p, d in zip(prof.error, prof.propagated, prof.distortion))
    lam, eta = F(1, 20), F(1, 4)
    fam = family_t2.chain(lam, eta)
    assert fam.rho > 1
    prof = error_profile(fam.filter_instance(), 6)
    assert prof.distortion == ((1 - eta) / 2,) * 6
    assert all(p == eta * (1 - lam) * e for p, e in zip(prof.propagated[1:], prof.error))


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: family_t2.healing(F(3, 2)), "lam must lie"),
        (lambda: family_t2.healing("1/2", 0), "eps must lie"),
        (lambda: family_t2.chain("1/2", 1), "eta=1"),
        (lambda: family_t2.chain("1/2", "1/4", n_cells=5, n_blocks=2), "multiple"),
        (lambda: family_t2.healing("abc"), "cannot read"),
    ],
)
def test_bad_parameters_raise(call, match):
    """Out-of-range or malformed parameters raise ValueError naming the parameter."""
    with pytest.raises(ValueError, match=match):
        call()


def test_float_parameters_become_decimal_fractions():
    """A float 0.9 is read as 9/10, so rho stays exact."""
    assert family_t2.healing(0.9).rho == F(1, 5)
