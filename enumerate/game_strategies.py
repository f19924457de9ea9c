"""Hypothesis strategies for small :class:`enumerate.protocols.TreeGame` instances.

Library code (tests import it). Games are drawn from small integer weights and rewards and
normalised; ``max_protocols`` rejects (``assume``) games whose brute-force enumeration would be
too large for a property test.
"""

from __future__ import annotations

from fractions import Fraction

from hypothesis import assume
from hypothesis import strategies as st

from enumerate.protocols import TreeGame, count_trimmed

__all__ = ["one_step_games", "tree_games"]


@st.composite
def tree_games(
    draw,
    max_horizon: int = 2,
    max_outcomes: int = 4,
    max_info: int = 3,
    max_actions: int = 3,
    max_messages: int = 3,
    max_protocols: int = 3000,
    zero_probability: bool = False,
) -> TreeGame:
    """A random sequential signalling game with at most ``max_protocols`` trimmed protocols."""
    horizon = draw(st.integers(1, max_horizon))
    n = draw(st.integers(1, max_outcomes))
    low = 0 if zero_probability else 1
    weights = draw(st.lists(st.integers(low, 4), min_size=n, max_size=n))
    if sum(weights) == 0:
        weights[0] = 1
    total = sum(weights)
    prob = tuple(Fraction(w, total) for w in weights)
    info = tuple(
        tuple(draw(st.lists(st.integers(0, max_info - 1), min_size=n, max_size=n)))
        for _ in range(horizon)
    )
    reward = []
    for _ in range(horizon):
        n_actions = draw(st.integers(1, max_actions))
        reward.append(
            tuple(
                tuple(
                    Fraction(v)
                    for v in draw(
                        st.lists(st.integers(-3, 3), min_size=n_actions, max_size=n_actions)
                    )
                )
                for _ in range(n)
            )
        )
    k = draw(st.integers(1, max_messages))
    game = TreeGame(prob, info, tuple(reward), k, name="random")
    assume(count_trimmed(game) <= max_protocols)
    return game


def one_step_games(**kw) -> st.SearchStrategy[TreeGame]:
    """A random one-step (H = 1) game."""
    return tree_games(max_horizon=1, **kw)
