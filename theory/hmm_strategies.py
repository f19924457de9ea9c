r"""Hypothesis strategies for the objects T2's recursion is stated on.

Every strategy builds valid objects by construction (normalising non-negative weights), so
``assume`` is rarely needed:

* :func:`stochastic_matrices` — row-stochastic kernels, float64 or exact Fractions;
* :func:`filter_instances` — a :class:`theory.dobrushin.FilterInstance` (HMM + per-step code)
  satisfying the hypotheses of the recursion, including the *support condition*: the deployed
  decoder never rules out an observation the true system can produce. It is enforced either by
  a strictly positive observation kernel (``support="positive"``) or by
  :math:`\eta`-smoothing of the deployed belief (``support="smoothing"``), the two routes the
  proof overview names;
* ``stable=True`` additionally forces :math:`\rho < 1` (filter stability, A2) by mixing the
  transition kernel with the uniform one: :math:`T = (1 - \alpha) P + \alpha U` has
  :math:`\mathfrak d(T) \ge \alpha`, so :math:`\rho \le 2(1 - \alpha) < 1` for
  :math:`\alpha > 1/2`.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import strategies as st

from theory.dobrushin import FilterInstance

__all__ = ["filter_instances", "probability_vectors", "stochastic_matrices"]


def _normalise_rows(weights: list[list[int]], exact: bool) -> np.ndarray:
    rows = []
    for w in weights:
        total = sum(w)
        if exact:
            rows.append([Fraction(x, total) for x in w])
        else:
            rows.append([x / total for x in w])
    return np.array(rows, dtype=object if exact else np.float64)


@st.composite
def stochastic_matrices(
    draw, n_rows: int, n_cols: int, *, exact: bool = False, positive: bool = False
) -> np.ndarray:
    """Row-stochastic ``(n_rows, n_cols)`` arrays from integer weights in ``[0, 8]``.

    ``positive`` draws weights from ``[1, 8]`` (every entry > 0). Rows with zero total weight
    are redrawn as a point mass at a drawn column.
    """
    lo = 1 if positive else 0
    weights = draw(
        st.lists(
            st.lists(st.integers(lo, 8), min_size=n_cols, max_size=n_cols),
            min_size=n_rows,
            max_size=n_rows,
        )
    )
    for i, w in enumerate(weights):
        if sum(w) == 0:
            w = [0] * n_cols
            w[draw(st.integers(0, n_cols - 1))] = 1
            weights[i] = w
    return _normalise_rows(weights, exact)


@st.composite
def probability_vectors(draw, n: int, *, exact: bool = False, positive: bool = False):
    """A probability vector of length ``n``."""
    return draw(stochastic_matrices(1, n, exact=exact, positive=positive))[0]


@st.composite
def filter_instances(
    draw,
    *,
    max_states: int = 3,
    max_observations: int = 3,
    max_messages: int = 2,
    max_actions: int = 3,
    exact: bool = False,
    stable: bool = False,
    support: str | None = None,
    with_reward: bool = False,
) -> FilterInstance:
    """A random HMM with a per-step code of at most ``max_messages`` letters.

    Parameters
    ----------
    support : "positive", "smoothing" or None
        How the support condition is enforced; None draws one of the two.
    stable : bool
        Force :math:`\\rho < 1` (mix :math:`T` with the uniform kernel at weight
        :math:`\\alpha \\in \\{5/8, 3/4, 7/8\\}`).
    with_reward : bool
        Attach a receiver reward :math:`r(s, a)` with integer entries in ``[-2, 2]``.
    """
    if support is None:
        support = draw(st.sampled_from(["positive", "smoothing"]))
    if support not in ("positive", "smoothing"):
        raise ValueError(
            f"filter_instances: support must be 'positive' or 'smoothing', got {support!r}"
        )
    S = draw(st.integers(2, max_states))
    O = draw(st.integers(2, max_observations))
    K = draw(st.integers(1, max_messages))
    T = draw(stochastic_matrices(S, S, exact=exact))
    if stable:
        alpha = draw(st.sampled_from([Fraction(5, 8), Fraction(3, 4), Fraction(7, 8)]))
        if not exact:
            alpha = float(alpha)
        T = (1 - alpha) * T + alpha * _uniform(S, exact)
    Z = draw(stochastic_matrices(S, O, exact=exact, positive=support == "positive"))
    table = draw(st.lists(st.integers(0, K - 1), min_size=O, max_size=O))
    q = np.zeros((O, K), dtype=np.float64)
    for o, m in enumerate(table):
        q[o, m] = 1.0
    if exact:
        q = np.array([[Fraction(int(x)) for x in row] for row in q], dtype=object)
    b0 = draw(probability_vectors(S, exact=exact, positive=support == "smoothing"))
    if support == "smoothing":
        eta = draw(st.sampled_from([Fraction(1, 10), Fraction(1, 4)]))
        eta = eta if exact else float(eta)
    else:
        eta = Fraction(0) if exact else 0.0
    reward = None
    if with_reward:
        A = draw(st.integers(2, max_actions))
        r = draw(
            st.lists(st.lists(st.integers(-2, 2), min_size=A, max_size=A), min_size=S, max_size=S)
        )
        reward = np.array(
            [[Fraction(x) for x in row] for row in r] if exact else r,
            dtype=object if exact else np.float64,
        )
    return FilterInstance(b0, T, Z, q, smoothing=eta, reward=reward)


def _uniform(n: int, exact: bool) -> np.ndarray:
    if exact:
        return np.full((n, n), Fraction(1, n), dtype=object)
    return np.full((n, n), 1.0 / n)
