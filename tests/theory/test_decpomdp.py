"""Tests of theory.decpomdp: validation, immutability, conversions."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings

from theory.decpomdp import DecPOMDP, DecPOMDPError, as_table, expected_reward
from theory.strategies import corruptions, decpomdp_kwargs


def _tiny(**changes):
    kw = dict(
        states=("a", "b"),
        actions=(("x",), ("y", "z")),
        observations=(("o",), ("p", "q")),
        initial=[0.5, 0.5],
        transition=np.full((2, 1, 2, 2), 0.5),
        observation=np.full((1, 2, 2, 1, 2), 0.5),
        reward=np.arange(4.0).reshape(2, 1, 2),
        horizon=2,
        name="tiny",
    )
    kw.update(changes)
    return kw


def test_valid_model_views_and_immutability():
    """A valid model reports its sizes, is frozen and holds read-only copies of its tables."""
    T = np.full((2, 1, 2, 2), 0.5)
    m = DecPOMDP(**_tiny(transition=T))
    assert (m.n_states, m.n_actions, m.n_observations) == (2, (1, 2), (1, 2))
    assert m.messages == (1, 1) and m.rates == (0.0, 0.0) and m.discount == 1.0
    T[0, 0, 0, 0] = 0.9  # the caller's array is not the model's
    assert m.transition[0, 0, 0, 0] == 0.5
    with pytest.raises(ValueError):
        m.transition[0, 0, 0, 0] = 0.1
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.horizon = 3  # type: ignore[misc]


@settings(max_examples=60)
@given(corruptions())
def test_each_bad_input_raises_the_clear_error(case):
    """Every defect (row sums, negative probability, shape, alphabet vs rate, horizon, discount)
    raises a ValueError naming the model and the offending array or field."""
    kwargs, error, words = case
    with pytest.raises(error) as info:
        DecPOMDP(**kwargs)
    assert isinstance(info.value, DecPOMDPError)
    assert words in str(info.value)
    assert "'random'" in str(info.value)


def test_fraction_rows_must_sum_exactly_floats_within_tolerance():
    """Fraction rows must sum to exactly one; float rows to within 1e-9."""
    eps = Fraction(1, 10**12)
    with pytest.raises(DecPOMDPError, match="initial row b0 sums to"):
        DecPOMDP(**_tiny(initial=[Fraction(1, 2), Fraction(1, 2) - eps]))
    DecPOMDP(**_tiny(initial=[0.5, 0.5 - 1e-12]))
    with pytest.raises(DecPOMDPError, match="sums to"):
        DecPOMDP(**_tiny(initial=[0.5, 0.5 - 1e-6]))


def test_type_errors():
    """Mixing floats into a Fraction table, a non-integer horizon or a string of names is a
    TypeError naming the field."""
    with pytest.raises(TypeError, match="mixes Fractions"):
        DecPOMDP(**_tiny(initial=[Fraction(1, 2), 0.5]))
    with pytest.raises(TypeError, match="horizon must be an int"):
        DecPOMDP(**_tiny(horizon=2.0))
    with pytest.raises(TypeError, match="states must be a sequence"):
        DecPOMDP(**_tiny(states="ab"))
    with pytest.raises(DecPOMDPError, match="duplicate names"):
        DecPOMDP(**_tiny(states=("a", "a")))


def test_channel_and_rates():
    """|M^i| <= 2^R_i is enforced; with_channel defaults the rate to log2 |M^i|."""
    m = DecPOMDP(**_tiny())
    assert m.with_channel((4, 2)).rates == (2.0, 1.0)
    assert m.with_channel((3, 1)).rates[0] == pytest.approx(np.log2(3))
    with pytest.raises(DecPOMDPError, match=r"agent 1 has an alphabet of 3 messages"):
        m.with_channel((1, 3), rates=(0.0, 1.0))
    with pytest.raises(DecPOMDPError, match="at least one"):
        m.with_channel((0, 1), rates=(0.0, 0.0))


def test_full_reward_is_marginalised_exactly():
    """from_full_reward stores r(s,a) = sum T O R_full; an inconsistent pair is refused."""
    Rf = np.zeros((2, 1, 2, 2, 1, 2))
    Rf[0, 0, 1, :, 0, 0] = 4.0  # earned only on observation p of agent 1
    m = DecPOMDP.from_full_reward(
        reward_full=Rf, **{k: v for k, v in _tiny().items() if k != "reward"}
    )
    assert m.reward[0, 0, 1] == 2.0 and m.reward[1, 0, 1] == 0.0
    with pytest.raises(DecPOMDPError, match="not the expectation of reward_full"):
        DecPOMDP(**_tiny(reward_full=Rf))
    exact = m.as_fraction()
    assert exact.reward[0, 0, 1] == Fraction(2)
    np.testing.assert_array_equal(
        expected_reward(exact.transition, exact.observation, exact.reward_full).astype(float),
        m.reward,
    )


@settings(max_examples=25)
@given(decpomdp_kwargs(exact=True))
def test_fraction_float_conversions_round_trip(kwargs):
    """as_float then as_fraction(max_denominator) recovers the exact model (small
    denominators); float and exact versions compare equal within rounding."""
    m = DecPOMDP(**kwargs)
    assert m.exact
    f = m.as_float()
    assert not f.exact and f.equals(m, tol=1e-15)
    back = f.as_fraction(max_denominator=10**4)
    assert back.exact and back == m


def test_as_table_rules():
    """as_table keeps Fractions exact, turns plain numbers into float64 and refuses junk."""
    assert as_table([Fraction(1, 3), 1], "x").dtype == object
    assert as_table(np.array([1, 2]), "x").dtype == np.float64
    with pytest.raises(TypeError, match="non-numeric"):
        as_table(["a"], "x")


def test_docstring_examples():
    """The module's docstring examples hold."""
    import doctest

    import theory.decpomdp as module

    assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0
