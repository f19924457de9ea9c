"""Hypothesis strategies for rate–distortion instances, decision problems and codes.

Library code (not under tests/) so every test module and notebook can draw the same objects.
Probabilities are built by normalising bounded positive draws, so every symbol has mass at
least ``min_mass`` — the instances are generic (no exact ties) unless a strategy says
otherwise. Decision problems are drawn *with atoms*: states are first assigned to a few
receiver-facing classes and states of one class share their receiver-posterior and
response-profile rows, so the statistic :math:`\\Psi` is nontrivial and the garble has
something to do.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from theory.rate_distortion import DecisionProblem

__all__ = [
    "probability_vectors",
    "rd_instances",
    "decision_problems",
    "codes",
]

_UNIT = st.floats(min_value=0.05, max_value=1.0, allow_nan=False, allow_infinity=False)


@st.composite
def probability_vectors(draw, n: int, min_mass: float = 0.02) -> np.ndarray:
    """A probability vector of length ``n`` with every entry at least ``min_mass``."""
    raw = np.array(draw(st.lists(_UNIT, min_size=n, max_size=n)))
    p = raw / raw.sum()
    assume(p.min() >= min_mass)
    return p


@st.composite
def rd_instances(
    draw, max_source: int = 4, max_output: int = 4
) -> tuple[np.ndarray, np.ndarray, float]:
    """``(p, d, t)``: a source, a distortion matrix in [0, 1] and a position ``t`` in [0.1, 0.75]
    (use it to place a rate or distortion target strictly inside the curve)."""
    n_x = draw(st.integers(2, max_source))
    n_y = draw(st.integers(2, max_output))
    p = draw(probability_vectors(n_x))
    d = np.array(draw(st.lists(st.floats(0.0, 1.0), min_size=n_x * n_y, max_size=n_x * n_y)))
    d = d.reshape(n_x, n_y)
    span = float((p @ d).min() - (p * d.min(axis=1)).sum())
    assume(span > 0.05)
    t = draw(st.floats(0.1, 0.75))
    return p, d, t


@st.composite
def decision_problems(
    draw,
    max_contexts: int = 2,
    max_states: int = 4,
    max_observations: int = 2,
    max_actions: int = 3,
) -> DecisionProblem:
    """A :class:`DecisionProblem` whose states fall into receiver-facing atoms.

    Within each context the states are split among ``k`` atoms (``1 <= k <= n_x``); all
    states of an atom share :math:`p(y \\mid u, x)` and :math:`v(u, x, \\cdot, \\cdot)`.
    """
    n_u = draw(st.integers(1, max_contexts))
    n_x = draw(st.integers(2, max_states))
    n_y = draw(st.integers(1, max_observations))
    n_a = draw(st.integers(2, max_actions))
    prior = draw(probability_vectors(n_u * n_x, min_mass=0.01)).reshape(n_u, n_x)
    lik = np.empty((n_u, n_x, n_y))
    val = np.empty((n_u, n_x, n_y, n_a))
    for u in range(n_u):
        atoms = draw(st.lists(st.integers(0, n_x - 1), min_size=n_x, max_size=n_x))
        for k in sorted(set(atoms)):
            members = [x for x in range(n_x) if atoms[x] == k]
            row = draw(probability_vectors(n_y, min_mass=0.05)) if n_y > 1 else np.ones(1)
            vals = draw(st.lists(st.floats(0.0, 1.0), min_size=n_y * n_a, max_size=n_y * n_a))
            for x in members:
                lik[u, x] = row
                val[u, x] = np.array(vals).reshape(n_y, n_a)
    return DecisionProblem(prior, val, lik)


@st.composite
def codes(draw, problem: DecisionProblem, max_messages: int = 4) -> np.ndarray:
    """A randomised code :math:`\\mu(m \\mid u, x)` for ``problem`` (rows are draws from the
    simplex, some of them deterministic)."""
    n_u, n_x = problem.prior.shape
    n_m = draw(st.integers(2, max_messages))
    kern = np.empty((n_u, n_x, n_m))
    for u in range(n_u):
        for x in range(n_x):
            if draw(st.booleans()):
                kern[u, x] = np.eye(n_m)[draw(st.integers(0, n_m - 1))]
            else:
                kern[u, x] = draw(probability_vectors(n_m, min_mass=0.0))
    return kern
