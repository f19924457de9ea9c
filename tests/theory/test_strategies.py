"""Tests of theory.strategies: drawn objects are valid and cover what they claim."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from theory.decpomdp import DecPOMDP
from theory.evaluate import enumerate_policies, expected_return
from theory.strategies import (
    agent_policies,
    decpomdps,
    probability_vectors,
    stochastic_matrices,
)


@settings(max_examples=50)
@given(st.integers(1, 6).flatmap(lambda n: probability_vectors(n, exact=True)))
def test_exact_vectors_sum_to_one(v):
    """Exact probability vectors are Fractions, non-negative, summing to exactly one."""
    assert all(isinstance(x, Fraction) and x >= 0 for x in v) and sum(v) == 1


@settings(max_examples=30)
@given(stochastic_matrices(3, 4))
def test_float_matrices_are_stochastic(m):
    """Float stochastic matrices have rows summing to one within 1e-12."""
    assert m.shape == (3, 4) and np.all(m >= 0)
    np.testing.assert_allclose(m.sum(axis=1), 1.0, atol=1e-12)


@settings(max_examples=30)
@given(decpomdps(exact=True, max_messages=2))
def test_models_are_valid_and_exact(m):
    """Drawn models are validated DecPOMDPs (exact when asked) within the size caps."""
    assert isinstance(m, DecPOMDP) and m.exact
    assert m.n_states <= 3 and max(m.n_actions) <= 2 and 1 <= m.horizon <= 3
    assert all(k <= 2**r + 1e-9 for k, r in zip(m.messages, m.rates))


@settings(max_examples=20)
@given(decpomdps(max_messages=2, horizons=(1, 2)), st.data())
def test_policies_cover_every_reachable_history(m, data):
    """A drawn policy has no default, yet evaluates (no missing history) against any partner;
    it has as many action entries as an enumerated policy."""
    p0 = data.draw(agent_policies(m, 0))
    p1 = data.draw(agent_policies(m, 1, stochastic=True))
    assert p0.default_action is None and p1.default_action is None
    expected_return(m, (p0, p1))
    assert len(p0.actions) == len(next(enumerate_policies(m, 0)).actions)
