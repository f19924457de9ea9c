"""Tests of theory.info: exact information quantities and their float counterparts."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory.info import (
    LogRational,
    conditional_mutual_information,
    entropy,
    factorize,
    log2_rational,
    marginal,
    mutual_information,
)
from theory.strategies import probability_vectors

F = Fraction


def _table(draw_vec, shape):
    return np.array(draw_vec, dtype=object).reshape(shape)


tables3 = st.tuples(st.integers(1, 3), st.integers(1, 3), st.integers(1, 3)).flatmap(
    lambda shape: probability_vectors(int(np.prod(shape)), exact=True).map(
        lambda v: _table(v, shape)
    )
)


def test_uniform_entropy_is_log_n():
    """The entropy of the uniform law on n points is exactly log2 n."""
    for n in (1, 2, 3, 6, 12):
        H = entropy(np.array([F(1, n)] * n, dtype=object))
        assert H == log2_rational(n)
    assert entropy(np.array([F(1, 4)] * 4, dtype=object)) == 2


def test_log_rational_is_unique():
    """log2 6 = 1 + log2 3 exactly; log2 of distinct rationals differ; zero tests are exact."""
    assert log2_rational(6) == 1 + log2_rational(3)
    assert log2_rational(F(9, 4)) == 2 * log2_rational(3) - 2
    assert log2_rational(3) != log2_rational(5)
    assert (log2_rational(15) - log2_rational(3) - log2_rational(5)).is_zero()
    assert not (log2_rational(3) - F(1585, 1000)).is_zero()
    assert math.isclose(float(log2_rational(F(7, 3))), math.log2(7 / 3), rel_tol=1e-15)
    assert log2_rational(3) > F(158, 100) and log2_rational(3) < F(159, 100)
    with pytest.raises(ValueError):
        log2_rational(0)
    assert factorize(2**4 * 3 * 101) == ((2, 4), (3, 1), (101, 1))


def test_independence_and_markov_chain_give_exact_zero():
    """I(X;Y) = 0 for a product law and I(X;Y|Z) = 0 for a chain X - Z - Y, exactly."""
    px, py = [F(1, 3), F(2, 3)], [F(1, 5), F(4, 5)]
    prod = np.array([[a * b for b in py] for a in px], dtype=object)
    assert mutual_information(prod, 0, 1) == 0
    pz = [F(1, 2), F(1, 2)]
    x_given_z = [[F(1, 3), F(2, 3)], [F(3, 4), F(1, 4)]]
    y_given_z = [[F(1, 7), F(6, 7)], [F(1, 2), F(1, 2)]]
    chain = np.empty((2, 2, 2), dtype=object)
    for x in range(2):
        for y in range(2):
            for z in range(2):
                chain[x, y, z] = pz[z] * x_given_z[z][x] * y_given_z[z][y]
    cmi = conditional_mutual_information(chain, 0, 1, 2)
    assert isinstance(cmi, LogRational) and cmi.is_zero()
    assert not mutual_information(chain, 0, 1).is_zero()


def test_perfect_correlation_float_and_exact():
    """A copied fair bit carries exactly one bit, in floats and in Fractions."""
    half = F(1, 2)
    p = np.array([[half, 0], [0, half]], dtype=object)
    assert mutual_information(p, 0, 1) == 1
    assert mutual_information(p.astype(float), 0, 1) == pytest.approx(1.0, abs=1e-15)


@settings(max_examples=40)
@given(tables3)
def test_exact_and_float_agree(p):
    """Exact values evaluate to the float computation within 1e-12."""
    q = p.astype(float)
    for exact, approx in [
        (entropy(p), entropy(q)),
        (mutual_information(p, 0, (1, 2)), mutual_information(q, 0, (1, 2))),
        (conditional_mutual_information(p, 0, 1, 2), conditional_mutual_information(q, 0, 1, 2)),
    ]:
        assert float(exact) == pytest.approx(approx, abs=1e-12)


@settings(max_examples=40)
@given(tables3)
def test_chain_rule_and_nonnegativity_exact(p):
    """I(X;YZ) = I(X;Z) + I(X;Y|Z) holds exactly; MI and CMI are >= 0; H(X,Y) >= H(X)."""
    lhs = mutual_information(p, 0, (1, 2))
    rhs = mutual_information(p, 0, 2) + conditional_mutual_information(p, 0, 1, 2)
    assert (lhs - rhs).is_zero()
    assert lhs >= 0 and conditional_mutual_information(p, 0, 1, 2) >= 0
    assert entropy(p, (0, 1)) >= entropy(p, 0)
    assert (conditional_mutual_information(p, 0, 1, ()) - mutual_information(p, 0, 1)).is_zero()


def test_marginal_and_bad_tables():
    """Marginals keep exactness; bad tables and axis sets raise clear errors."""
    p = np.array([[F(1, 4), F(1, 4)], [F(1, 2), 0]], dtype=object)
    assert marginal(p, 0).tolist() == [F(1, 2), F(1, 2)]
    with pytest.raises(ValueError, match="sums to"):
        entropy(np.array([0.5, 0.4]))
    with pytest.raises(ValueError, match="negative probability"):
        entropy(np.array([1.5, -0.5]))
    with pytest.raises(ValueError, match="sums to 5/4"):
        entropy(np.array([F(3, 4), F(1, 2)], dtype=object))
    with pytest.raises(ValueError, match="overlap"):
        mutual_information(p, 0, (0, 1))
    with pytest.raises(ValueError, match="out of range"):
        entropy(p, 2)
    with pytest.raises(TypeError, match="Fractions or ints"):
        entropy(np.array([F(1, 2), 0.5], dtype=object))


def test_docstring_examples():
    """The module's docstring examples hold."""
    import doctest

    import theory.info as module

    assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0
