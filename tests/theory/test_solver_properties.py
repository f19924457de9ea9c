"""Property tests of theory.evaluate.solve on random small Dec-POMDPs under discount.

Three values must agree on every instance: the value the search reports, the exact
(Fraction) value of the joint policy it extracts, and -- where the joint policy space is
small -- the maximum over every deterministic joint policy (or, a little larger, the maximum
over one agent's policies of the other's exact best response).
"""

from __future__ import annotations

import itertools
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from theory.decpomdp import DecPOMDP
from theory.dpomdp_format import read_dpomdp
from theory.evaluate import enumerate_policies, expected_return, optimum_by_enumeration, solve

DISCOUNTS = (Fraction(1, 2), Fraction(9, 10), Fraction(19, 20), Fraction(1))
#: Largest number of deterministic joint policies enumerated pair by pair.
MAX_PAIRS = 1024
#: Largest number of one agent's policies enumerated against the other's best response.
MAX_ONE_SIDE = 128
DATA = Path(__file__).resolve().parents[1] / "data" / "madp"
#: MADP's recycling robots at horizon 5, discount 9/10: a pruned subtree's bound, rounded
#: back through reward and discount, once came out one ulp above the best value so far and
#: was taken as the value of its (worse) decision rule (extracted 13.32818284, optimum
#: 13.7642666). Random models rarely reach such a tie, so it is pinned as an example.
RECYCLING_H5 = read_dpomdp(DATA / "recycling.dpomdp", horizon=5, exact=True)


def _sparse_rows(draw, rows: int, n: int) -> list[list[Fraction]]:
    """``rows`` probability vectors of length ``n`` with many zeros and many ones, as in the
    MADP problems (deterministic moves and observations make ties and loose bounds)."""
    out = []
    for _ in range(rows):
        w = draw(st.lists(st.sampled_from((0, 0, 0, 1, 1, 2, 3, 7)), min_size=n, max_size=n))
        if sum(w) == 0:
            w[draw(st.integers(0, n - 1))] = 1
        out.append([Fraction(x, sum(w)) for x in w])
    return out


@st.composite
def discounted_models(
    draw,
    *,
    horizons: tuple[int, int],
    max_states: int = 4,
    max_actions: int = 3,
    max_observations: int = 2,
) -> DecPOMDP:
    """Exact random models: sparse Fraction tables, rewards on a 0.1 grid in [-5, 5] (decimal
    rewards, as in the MADP files, are not dyadic, so float sums round), and a discount from
    :data:`DISCOUNTS`."""
    S = draw(st.integers(1, max_states))
    A = (draw(st.integers(1, max_actions)), draw(st.integers(1, max_actions)))
    Ob = (draw(st.integers(1, max_observations)), draw(st.integers(1, max_observations)))

    def table(lead: tuple[int, ...], n: int) -> np.ndarray:
        out = np.empty((int(np.prod(lead)), n), dtype=object)
        for k, row in enumerate(_sparse_rows(draw, len(out), n)):
            out[k, :] = row
        return out.reshape(*lead, n)

    n_r = S * A[0] * A[1]
    tenths = draw(st.lists(st.integers(-50, 50), min_size=n_r, max_size=n_r))
    reward = np.empty(n_r, dtype=object)
    reward[:] = [Fraction(r, 10) for r in tenths]
    return DecPOMDP(
        states=tuple(f"s{i}" for i in range(S)),
        actions=tuple(tuple(f"a{i}{k}" for k in range(A[i])) for i in range(2)),
        observations=tuple(tuple(f"o{i}{k}" for k in range(Ob[i])) for i in range(2)),
        initial=table((), S),
        transition=table((S, A[0], A[1]), S),
        observation=table((A[0], A[1], S), Ob[0] * Ob[1]).reshape(A[0], A[1], S, *Ob),
        reward=reward.reshape(S, *A),
        horizon=draw(st.integers(*horizons)),
        discount=draw(st.sampled_from(DISCOUNTS)),
        name="random",
    )


def _policy_count(model: DecPOMDP, agent: int) -> int:
    """Deterministic policies of a silent ``agent``: |A| ** (number of its histories)."""
    o = model.n_observations[agent]
    histories = sum(o**t for t in range(model.horizon))
    return model.n_actions[agent] ** histories


def _reference_optimum(model: DecPOMDP):
    """The optimum by brute force where the joint policy space is small, else ``None``."""
    n0, n1 = _policy_count(model, 0), _policy_count(model, 1)
    if n0 * n1 <= MAX_PAIRS:
        pols0 = list(enumerate_policies(model, 0))
        pols1 = list(enumerate_policies(model, 1))
        return max(expected_return(model, pair) for pair in itertools.product(pols0, pols1))
    if min(n0, n1) <= MAX_ONE_SIDE:
        return optimum_by_enumeration(model, agent=0 if n0 <= n1 else 1).exact_value
    return None


def _check(model: DecPOMDP) -> None:
    sol = solve(model)
    exact = expected_return(model, sol.policies)
    assert isinstance(exact, Fraction)
    assert exact == sol.exact_value
    assert abs(sol.value - float(exact)) <= 1e-9 * max(1.0, abs(sol.value))
    ref = _reference_optimum(model)
    if ref is not None:
        assert abs(float(exact) - float(ref)) <= 1e-9 * max(1.0, abs(float(ref)))


@settings(max_examples=25, derandomize=True)
@given(discounted_models(horizons=(1, 3)))
@example(RECYCLING_H5.replace(horizon=2))
def test_search_extraction_and_brute_force_agree(model):
    """Search value == exact value of the extracted policy == brute-force optimum (over all
    deterministic joint policies where there are at most 1024 of them, else one agent's
    policies against exact best responses), on random discounted models up to horizon 3."""
    _check(model)


@settings(max_examples=10, derandomize=True)
@given(discounted_models(horizons=(4, 5), max_states=3, max_actions=2))
@example(RECYCLING_H5)
@example(RECYCLING_H5.replace(horizon=4))
def test_search_equals_extracted_value_h4_h5(model):
    """At horizons 4-5 (too many policies to enumerate) the search value still equals the
    exact value of the policy it extracts."""
    _check(model)


@pytest.mark.slow
@settings(max_examples=150)
@given(discounted_models(horizons=(1, 3)))
def test_search_extraction_and_brute_force_agree_many(model):
    """The same three-way agreement on 150 random (non-derandomised) instances."""
    _check(model)


@pytest.mark.slow
@settings(max_examples=60)
@given(discounted_models(horizons=(4, 5), max_states=3, max_actions=2))
def test_search_equals_extracted_value_h4_h5_many(model):
    """Search value == extracted policy's exact value on 60 instances at horizons 4-5."""
    _check(model)
