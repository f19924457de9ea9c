"""Hypothesis strategies for valid theory objects (library code, used by the tests).

Everything is built by normalising drawn non-negative integer weights, so probability tables
are exactly stochastic as Fractions and stochastic to rounding as floats; nothing relies on
``assume`` to hit validity by chance.

* :func:`probability_vectors`, :func:`stochastic_matrices` -- rows summing to one;
* :func:`decpomdps` -- valid small :class:`~theory.decpomdp.DecPOMDP` models, optionally with a
  channel;
* :func:`agent_policies`, :func:`joint_policies` -- deterministic (or randomised) policies
  tabulated on every history an agent can reach;
* :func:`corruptions` -- a valid model's constructor arguments with one defect and the words the
  error must contain (for the bad-input properties).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
from hypothesis import strategies as st

from theory.decpomdp import DecPOMDP
from theory.evaluate import AgentPolicy

__all__ = [
    "agent_policies",
    "corruptions",
    "decpomdp_kwargs",
    "decpomdps",
    "joint_policies",
    "probability_vectors",
    "stochastic_matrices",
]

_WEIGHT = st.integers(min_value=0, max_value=4)


def _normalise(weights: list[int], exact: bool) -> list:
    total = sum(weights)
    if exact:
        return [Fraction(w, total) for w in weights]
    return [w / total for w in weights]


@st.composite
def probability_vectors(draw, n: int, *, exact: bool = False, full_support: bool = False):
    """A probability vector of length ``n`` (Fractions when ``exact``)."""
    lo = 1 if full_support else 0
    weights = draw(st.lists(st.integers(lo, 4), min_size=n, max_size=n))
    if sum(weights) == 0:
        weights[draw(st.integers(0, n - 1))] = 1
    return _normalise(weights, exact)


@st.composite
def stochastic_matrices(draw, rows: int, cols: int, *, exact: bool = False):
    """A ``rows x cols`` array whose rows are probability vectors."""
    data = [draw(probability_vectors(cols, exact=exact)) for _ in range(rows)]
    return np.array(data, dtype=object if exact else np.float64).reshape(rows, cols)


def _stochastic(draw, lead: tuple[int, ...], n: int, exact: bool) -> np.ndarray:
    rows = int(np.prod(lead)) if lead else 1
    m = draw(stochastic_matrices(rows, n, exact=exact))
    return m.reshape(*lead, n)


@st.composite
def decpomdp_kwargs(
    draw,
    *,
    max_states: int = 3,
    max_actions: int = 2,
    max_observations: int = 2,
    horizons: tuple[int, int] = (1, 3),
    exact: bool = False,
    max_messages: int = 1,
) -> dict[str, Any]:
    """Constructor arguments of a valid random model (see :func:`decpomdps`)."""
    S = draw(st.integers(1, max_states))
    A = (draw(st.integers(1, max_actions)), draw(st.integers(1, max_actions)))
    Ob = (draw(st.integers(1, max_observations)), draw(st.integers(1, max_observations)))
    dtype = object if exact else np.float64
    initial = np.array(draw(probability_vectors(S, exact=exact)), dtype=dtype)
    T = _stochastic(draw, (S, A[0], A[1]), S, exact)
    O = _stochastic(draw, (A[0], A[1], S), Ob[0] * Ob[1], exact).reshape(
        A[0], A[1], S, Ob[0], Ob[1]
    )
    rewards = draw(st.lists(st.integers(-5, 5), min_size=S * A[0] * A[1], max_size=S * A[0] * A[1]))
    R = np.array([Fraction(r) if exact else float(r) for r in rewards], dtype=dtype).reshape(
        S, A[0], A[1]
    )
    messages = (draw(st.integers(1, max_messages)), draw(st.integers(1, max_messages)))
    rates = tuple(math.log2(m) for m in messages)
    return dict(
        states=tuple(f"s{i}" for i in range(S)),
        actions=tuple(tuple(f"a{i}{k}" for k in range(A[i])) for i in range(2)),
        observations=tuple(tuple(f"o{i}{k}" for k in range(Ob[i])) for i in range(2)),
        initial=initial,
        transition=T,
        observation=O,
        reward=R,
        horizon=draw(st.integers(*horizons)),
        discount=draw(st.sampled_from([1, Fraction(1, 2), Fraction(9, 10)]))
        if exact
        else draw(st.sampled_from([1.0, 0.5, 0.9])),
        messages=messages,
        rates=rates,
        name="random",
    )


def decpomdps(**kwargs) -> st.SearchStrategy[DecPOMDP]:
    """Valid small models: up to ``max_states`` states, ``max_actions`` actions and
    ``max_observations`` observations per agent, a horizon in ``horizons``, integer rewards in
    [-5, 5], Fraction tables when ``exact``, message alphabets up to ``max_messages``."""
    return decpomdp_kwargs(**kwargs).map(lambda kw: DecPOMDP(**kw))


@st.composite
def agent_policies(draw, model: DecPOMDP, agent: int, *, stochastic: bool = False):
    """A policy of ``agent`` tabulated on all histories reachable under its own messages."""
    H = model.horizon
    Mi, Mj = model.messages[agent], model.messages[1 - agent]
    Ai, Oi = model.n_actions[agent], model.n_observations[agent]
    actions: dict = {}
    messages: dict = {}

    def choose(n: int):
        if stochastic:
            return tuple(draw(probability_vectors(n, exact=model.exact)))
        return draw(st.integers(0, n - 1))

    def pair(mine: int, theirs: int) -> tuple[int, int]:
        return (mine, theirs) if agent == 0 else (theirs, mine)

    def support(choice, n: int) -> list[int]:
        return [k for k in range(n) if choice[k] != 0] if stochastic else [choice]

    def message_node(t: int, x: tuple, c: tuple) -> None:
        m = choose(Mi)
        if Mi > 1:
            messages[(x, c)] = m
        for mi in support(m, Mi) if Mi > 1 else [0]:
            for mj in range(Mj):
                c2 = c + (pair(mi, mj),)
                actions[(x, c2)] = choose(Ai)
                if t + 1 < H:
                    for o in range(Oi):
                        message_node(t + 1, x + (o,), c2)

    message_node(0, (), ())
    return AgentPolicy(actions=actions, messages=messages, default_action=None, default_message=0)


@st.composite
def joint_policies(draw, model: DecPOMDP, *, stochastic: bool = False):
    """A pair of :func:`agent_policies`."""
    return (
        draw(agent_policies(model, 0, stochastic=stochastic)),
        draw(agent_policies(model, 1, stochastic=stochastic)),
    )


@st.composite
def corruptions(draw) -> tuple[dict[str, Any], type, str]:
    """``(kwargs, error type, words the message contains)`` for one defect of a valid model.

    Defects: a row not summing to one (initial, transition, observation), a negative
    probability, a shape mismatch, an alphabet larger than the rate allows, a horizon below
    one, a discount outside [0, 1].
    """
    kw = draw(decpomdp_kwargs(max_states=2, max_actions=2, max_observations=2))
    kind = draw(
        st.sampled_from(
            [
                "initial_sum",
                "transition_sum",
                "observation_sum",
                "negative",
                "shape",
                "alphabet",
                "horizon",
                "discount",
            ]
        )
    )
    if kind == "initial_sum":
        kw["initial"] = np.asarray(kw["initial"]) * 0.5
        return kw, ValueError, "initial row b0 sums to"
    if kind == "transition_sum":
        T = np.array(kw["transition"], dtype=np.float64)
        T[0, 0, 0, :] *= 1.5
        kw["transition"] = T
        return kw, ValueError, "transition row T[s=s0, a=(a00, a10), :] sums to"
    if kind == "observation_sum":
        O = np.array(kw["observation"], dtype=np.float64)
        O[0, 0, 0] *= 0.25
        kw["observation"] = O
        return kw, ValueError, "observation row O[a=(a00, a10), s'=s0, :, :] sums to"
    if kind == "negative":
        T = np.array(kw["transition"], dtype=np.float64)
        S = T.shape[-1]
        T[0, 0, 0, :] = 0.0
        T[0, 0, 0, 0] = -1.0
        T[0, 0, 0, S - 1] += 2.0 if S > 1 else 0.0
        kw["transition"] = T
        return kw, ValueError, "negative probability"
    if kind == "shape":
        kw["reward"] = np.zeros(np.asarray(kw["reward"]).shape + (1,))
        return kw, ValueError, "reward has shape"
    if kind == "alphabet":
        kw["messages"] = (4, 1)
        kw["rates"] = (1.5, 0.0)
        return kw, ValueError, "larger than its rate"
    if kind == "horizon":
        kw["horizon"] = draw(st.integers(-3, 0))
        return kw, ValueError, "it must be at least 1"
    kw["discount"] = draw(st.sampled_from([-0.5, 1.5, 2.0]))
    return kw, ValueError, "it must lie in [0, 1]"
