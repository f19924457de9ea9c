"""Tests of theory.evaluate: published optima, best responses, brute-force agreement."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory.evaluate import (
    AgentPolicy,
    best_response,
    enumerate_policies,
    expected_return,
    expected_return_bruteforce,
    optimum_by_enumeration,
    solve,
)
from theory.problems import broadcast_channel, dec_tiger
from theory.strategies import agent_policies, decpomdps, joint_policies


def _with_policies(models, *, stochastic=False):
    return models.flatmap(lambda m: st.tuples(st.just(m), joint_policies(m, stochastic=stochastic)))


# ------------------------------------------------------------------ published values
@pytest.mark.parametrize(
    "horizon, published",
    [(2, -4.000000), (3, 5.190812), (4, 4.802755)],
)
def test_dec_tiger_optimum_matches_published(horizon, published):
    """The exact Dec-Tiger optimum agrees with the published values to 1e-6 (Fraction model:
    the returned policy's value is an exact rational)."""
    sol = solve(dec_tiger(horizon=horizon, exact=True))
    assert isinstance(sol.exact_value, Fraction)
    assert abs(float(sol.exact_value) - published) < 1e-6
    assert abs(sol.value - float(sol.exact_value)) < 1e-9


@pytest.mark.parametrize("horizon, published", [(2, 2.00), (3, 2.99), (4, 3.89)])
def test_broadcast_channel_optimum_matches_published(horizon, published):
    """The broadcast-channel optimum agrees with the published two-decimal values to the
    digits given (|v - p| < 0.005), and it is exactly a two-decimal rational here."""
    sol = solve(broadcast_channel(horizon=horizon, exact=True))
    assert abs(float(sol.exact_value) - published) < 0.005
    assert (sol.exact_value * 100).denominator == 1


def test_enumeration_agrees_on_dec_tiger_h2():
    """Enumeration plus best response finds the same Dec-Tiger h=2 optimum (27 policies)."""
    sol = optimum_by_enumeration(dec_tiger(horizon=2, exact=True))
    assert sol.exact_value == -4 and sol.stats["policies_enumerated"] == 27


def test_listening_value_exact():
    """Both agents always listening in Dec-Tiger earns exactly -2 per step."""
    m = dec_tiger(horizon=3, exact=True)
    listen = AgentPolicy(actions={}, default_action=0)
    assert expected_return(m, (listen, listen)) == -6


# ------------------------------------------------------------------ properties
@settings(max_examples=30)
@given(_with_policies(decpomdps(exact=True, max_messages=2, horizons=(1, 3))))
def test_forward_evaluation_equals_bruteforce_sum(case):
    """On tiny random instances (with channels), forward propagation equals the exact sum over
    every trajectory."""
    model, pols = case
    assert expected_return(model, pols) == expected_return_bruteforce(model, pols)


@settings(max_examples=15)
@given(_with_policies(decpomdps(exact=True, max_messages=2, horizons=(1, 2)), stochastic=True))
def test_forward_evaluation_equals_bruteforce_randomised(case):
    """The same agreement holds for randomised messages and actions."""
    model, pols = case
    assert expected_return(model, pols) == expected_return_bruteforce(model, pols)


@settings(max_examples=30)
@given(
    _with_policies(decpomdps(exact=True, max_messages=2, horizons=(1, 3))),
    st.integers(0, 1),
)
def test_best_response_dominates_every_policy(case, agent):
    """A best response is at least as good as the agent's given policy, and its reported value
    is the value of the joint policy it forms."""
    model, pols = case
    br = best_response(model, pols, agent)
    pair = list(pols)
    pair[agent] = br.policy
    assert br.value == expected_return(model, pair)
    assert br.value >= expected_return(model, pols)


@settings(max_examples=10)
@given(decpomdps(exact=True, max_messages=1, horizons=(1, 2)), st.data())
def test_best_response_beats_all_enumerated_policies(model, data):
    """Against a fixed partner, the best response is at least every enumerated policy."""
    partner = data.draw(agent_policies(model, 1))
    br = best_response(model, (None, partner), 0)
    for pol in enumerate_policies(model, 0):
        assert br.value >= expected_return(model, (pol, partner))


@settings(max_examples=25)
@given(
    decpomdps(max_states=2, max_actions=2, max_observations=2, max_messages=2, horizons=(1, 2)),
    st.booleans(),
)
def test_solver_equals_enumeration(model, both_talk):
    """The clustered-statistic DP attains the enumeration optimum on tiny random instances
    (with and without channels; when both agents may talk, only at horizon 1, as enumeration
    is otherwise too slow)."""
    if not both_talk or model.horizon > 1:
        model = model.with_channel((model.messages[0], 1))
    sol = solve(model)
    ref = optimum_by_enumeration(model)
    assert sol.value == pytest.approx(ref.value, abs=1e-9)
    assert float(sol.exact_value) == pytest.approx(ref.value, abs=1e-9)


@settings(max_examples=15)
@given(
    decpomdps(max_states=2, max_actions=2, max_observations=2, horizons=(2, 2)).filter(
        lambda m: m.n_actions[1] == 1
    )
)
def test_solver_equals_enumeration_both_talk(model):
    """With both agents talking at horizon 2 (agent 1 an informer with one action, so that its
    policies can be enumerated), the solver attains the enumeration optimum."""
    model = model.with_channel((2, 2))
    ref = optimum_by_enumeration(model, agent=1)
    assert solve(model).value == pytest.approx(ref.value, abs=1e-9)


@settings(max_examples=10)
@given(decpomdps(max_states=2, max_actions=2, max_observations=2, horizons=(3, 3)))
def test_solver_equals_enumeration_h3(model):
    """The same at horizon 3 (silent agents)."""
    assert solve(model).value == pytest.approx(optimum_by_enumeration(model).value, abs=1e-9)


@settings(max_examples=10)
@given(decpomdps(max_states=2, max_actions=2, max_observations=2, horizons=(1, 2)))
def test_a_channel_never_hurts(model):
    """Adding a 1-bit channel for agent 0 cannot lower the optimum (it may stay silent)."""
    assert solve(model.with_channel((2, 1))).value >= solve(model).value - 1e-9


def test_messages_help_in_dec_tiger():
    """With one bit from each agent per step, Dec-Tiger h=2 is worth more than silent play,
    and the solver agrees with enumeration."""
    m = dec_tiger(horizon=2).with_channel((2, 1))
    sol = solve(m)
    assert sol.value > solve(dec_tiger(horizon=2)).value + 1
    assert sol.value == pytest.approx(optimum_by_enumeration(m).value, abs=1e-9)


# ------------------------------------------------------------------ bad input
def test_policy_errors_are_clear():
    """An action out of range, a bad distribution, or a missing history raise clear errors."""
    m = dec_tiger(horizon=1)
    bad = AgentPolicy(actions={((), ((0, 0),)): 5})
    ok = AgentPolicy(actions={}, default_action=0)
    with pytest.raises(ValueError, match="index 5 out of range"):
        expected_return(m, (bad, ok))
    dist = AgentPolicy(actions={((), ((0, 0),)): (0.5, 0.6, 0.0)})
    with pytest.raises(ValueError, match="sum to"):
        expected_return(m, (ok, dist))
    with pytest.raises(KeyError, match="no action for private history"):
        expected_return(m, (ok, AgentPolicy(actions={})))
    with pytest.raises(ValueError, match="agent must be 0 or 1"):
        best_response(m, (ok, ok), 2)


def test_docstring_examples():
    """The module's docstring examples hold."""
    import doctest

    import theory.evaluate as module

    assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0


@pytest.mark.slow
def test_enumeration_agrees_on_dec_tiger_h3():
    """Enumerating all 3^7 = 2187 Dec-Tiger h=3 policies of one agent with exact best
    responses reproduces the solver's optimum (an independent check of the search)."""
    m = dec_tiger(horizon=3)
    ref = optimum_by_enumeration(m)
    assert ref.stats["policies_enumerated"] == 2187
    assert ref.value == pytest.approx(solve(m).value, abs=1e-9)


@pytest.mark.slow
def test_dec_tiger_h5_matches_published():
    """Dec-Tiger h=5: the optimum agrees with the value 7.026451 published by Oliehoek et al.
    (GMAA*-ICE, JAIR 2013) to 1e-6 (a few seconds here)."""
    sol = solve(dec_tiger(horizon=5, exact=True))
    assert abs(float(sol.exact_value) - 7.026451) < 1e-6
