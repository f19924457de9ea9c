"""Hypothesis strategies for protocols, relabelings and small signalling games.

Library code (tests import it): every object drawn is valid by construction; exact objects
(``Fraction`` kernels) are drawn from small integer weights and normalised.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import strategies as st

from theory.protocol import Protocol, Relabeling

__all__ = [
    "deterministic_protocols",
    "exact_protocols",
    "protocol_shapes",
    "protocols_with_relabeling",
    "relabelings",
    "signalling_games",
    "supports",
]


def protocol_shapes(
    max_contexts: int = 3, max_private: int = 4, max_messages: int = 3
) -> st.SearchStrategy[tuple[int, int, int]]:
    """(C, X, K) with 1 <= C <= max_contexts, 1 <= X <= max_private, 1 <= K <= max_messages."""
    return st.tuples(
        st.integers(1, max_contexts), st.integers(1, max_private), st.integers(1, max_messages)
    )


@st.composite
def relabelings(draw, n_contexts: int, n_messages: int, group: str = "Ghat") -> Relabeling:
    """A relabeling in G (one permutation repeated) or Ĝ (one per context)."""
    perm = st.permutations(list(range(n_messages)))
    if group == "G":
        return Relabeling.constant(draw(perm), n_contexts)
    rows = [draw(perm) for _ in range(n_contexts)]
    return Relabeling(np.array(rows, dtype=np.int64).reshape(n_contexts, n_messages))


@st.composite
def supports(draw, n_contexts: int, n_private: int, full: bool = False) -> np.ndarray:
    """A support mask with at least one supported private value per context."""
    if full:
        return np.ones((n_contexts, n_private), dtype=bool)
    rows = []
    for _ in range(n_contexts):
        row = draw(st.lists(st.booleans(), min_size=n_private, max_size=n_private))
        if not any(row):
            row[draw(st.integers(0, n_private - 1))] = True
        rows.append(row)
    return np.array(rows, dtype=bool)


@st.composite
def deterministic_protocols(
    draw,
    shape: tuple[int, int, int] | None = None,
    trimmed: bool = False,
    exact: bool = True,
) -> Protocol:
    """A deterministic protocol; with ``trimmed`` some private values are unsupported."""
    n_c, n_x, n_m = shape if shape is not None else draw(protocol_shapes())
    support = draw(supports(n_c, n_x, full=not trimmed))
    table = np.array(
        draw(
            st.lists(
                st.lists(st.integers(0, n_m - 1), min_size=n_x, max_size=n_x),
                min_size=n_c,
                max_size=n_c,
            )
        ),
        dtype=np.int64,
    ).reshape(n_c, n_x)
    table[~support] = -1
    return Protocol.deterministic(table, n_m, support=support, exact=exact)


@st.composite
def exact_protocols(draw, shape: tuple[int, int, int] | None = None, max_weight: int = 3):
    """A randomised protocol with ``Fraction`` entries (integer weights, normalised per row)."""
    n_c, n_x, n_m = shape if shape is not None else draw(protocol_shapes())
    kernel = np.empty((n_c, n_x, n_m), dtype=object)
    for c in range(n_c):
        for x in range(n_x):
            w = draw(st.lists(st.integers(0, max_weight), min_size=n_m, max_size=n_m))
            if sum(w) == 0:
                w[draw(st.integers(0, n_m - 1))] = 1
            total = sum(w)
            kernel[c, x] = [Fraction(v, total) for v in w]
    return Protocol(kernel)


@st.composite
def protocols_with_relabeling(
    draw, group: str = "Ghat", deterministic: bool | None = None, **shape_kw
) -> tuple[Protocol, Relabeling]:
    """A protocol and a relabeling of matching shape; randomised or deterministic at random."""
    shape = draw(protocol_shapes(**shape_kw))
    det = draw(st.booleans()) if deterministic is None else deterministic
    p = draw(deterministic_protocols(shape, trimmed=True) if det else exact_protocols(shape))
    return p, draw(relabelings(shape[0], shape[2], group))


@st.composite
def signalling_games(
    draw, n_contexts: int, n_private: int, max_actions: int = 3, max_reward: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """(prior[c, x], reward[c, x, a]) as ``Fraction`` object arrays; the prior is positive."""
    n_a = draw(st.integers(1, max_actions))
    weights = draw(
        st.lists(
            st.integers(1, 5), min_size=n_contexts * n_private, max_size=n_contexts * n_private
        )
    )
    total = sum(weights)
    prior = np.array([Fraction(w, total) for w in weights], dtype=object).reshape(
        n_contexts, n_private
    )
    size = n_contexts * n_private * n_a
    rewards = draw(st.lists(st.integers(-max_reward, max_reward), min_size=size, max_size=size))
    reward = np.array([Fraction(r) for r in rewards], dtype=object).reshape(
        n_contexts, n_private, n_a
    )
    return prior, reward
