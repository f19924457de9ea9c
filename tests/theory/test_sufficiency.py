"""Tests of theory.sufficiency: the statistic Psi, the garble, I(X; M | Psi, U) and the
state-reconstructing code."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from theory import info
from theory import sufficiency as suf
from theory.rate_distortion import DecisionProblem, optimal_value, zero_loss_rate
from theory.rd_strategies import codes, decision_problems

TWO_CLASS = DecisionProblem.simple([0.25] * 4, [[1, 0], [1, 0], [0, 1], [0, 1]])


def test_psi_partitions_by_posterior_and_response_profile():
    """Psi groups states with equal response profiles; a different receiver posterior splits
    an atom even when the payoffs agree."""
    assert suf.receiver_facing_statistic(TWO_CLASS).tolist() == [[0, 0, 1, 1]]
    lik = np.array([[[0.5, 0.5], [0.5, 0.5], [0.9, 0.1], [0.5, 0.5]]])
    val = np.broadcast_to(np.array([1.0, 0.0]), (1, 4, 2, 2)).copy()
    prob = DecisionProblem(np.full((1, 4), 0.25), val, lik)
    assert suf.receiver_facing_statistic(prob).tolist() == [[0, 0, 1, 0]]


def test_psi_entropy_is_the_zero_loss_rate_of_the_two_class_problem():
    """For the two-class problem H(Psi) = R0 = 1 bit, half the state entropy."""
    assert suf.psi_entropy(TWO_CLASS) == pytest.approx(1.0, abs=1e-12)
    assert zero_loss_rate(TWO_CLASS).value == pytest.approx(1.0, abs=1e-9)


@settings(max_examples=20)
@given(data=decision_problems().flatmap(lambda p: codes(p).map(lambda c: (p, c))))
def test_garble_preserves_law_and_value_and_drops_cost_by_the_conditional_information(data):
    """Garbling leaves the law of (U, Psi, Y, M) and the value unchanged and lowers
    I(X; M | U) by exactly I(X; M | Psi, U), leaving none of it."""
    prob, mu = data
    g = suf.garble(prob, mu)
    assert np.allclose(
        suf.receiver_facing_law(prob, mu), suf.receiver_facing_law(prob, g), atol=1e-12
    )
    assert prob.code_value(g) == pytest.approx(prob.code_value(mu), abs=1e-12)
    drop = prob.information_cost(mu) - prob.information_cost(g)
    assert drop == pytest.approx(suf.psi_conditional_information(prob, mu), abs=1e-10)
    assert suf.psi_conditional_information(prob, g) < 1e-10


@settings(max_examples=10)
@given(data=decision_problems(max_contexts=1).flatmap(lambda p: codes(p).map(lambda c: (p, c))))
def test_conditional_information_matches_theory_info(data):
    """I(X; M | Psi, U) computed here equals theory.info's CMI of the joint (psi, x, m)."""
    prob, mu = data
    lab = suf.receiver_facing_statistic(prob)
    n_k = lab.max() + 1
    joint = np.zeros((n_k, prob.shape[1], mu.shape[2]))
    for x in range(prob.shape[1]):
        joint[lab[0, x], x] = prob.prior[0, x] * mu[0, x]
    ref = float(info.conditional_mutual_information(joint, 1, 2, 0))
    assert suf.psi_conditional_information(prob, mu) == pytest.approx(ref, abs=1e-12)


def test_reconstruction_code_wastes_rate_on_the_nuisance():
    """At 1 bit the Hamming-optimal code of the 2-bit state is strictly worse than the optimum,
    carries information beyond Psi, and its garble keeps the value at lower cost."""
    rec = suf.reconstruction_code(TWO_CLASS, 1.0)
    opt = optimal_value(TWO_CLASS, zero_loss_rate(TWO_CLASS).upper)
    assert rec.cost <= 1.0 + 1e-9
    assert rec.value < opt.value - 1e-3
    assert suf.psi_conditional_information(TWO_CLASS, rec.kernel) > 0.1
    g = suf.garble(TWO_CLASS, rec.kernel)
    assert TWO_CLASS.code_value(g) == pytest.approx(rec.value, abs=1e-12)
    assert TWO_CLASS.information_cost(g) < rec.cost - 0.1


def test_bad_labels_raise():
    """Labels of the wrong shape are rejected with a clear error."""
    with pytest.raises(ValueError, match="labels"):
        suf.garble(TWO_CLASS, np.eye(4)[None], labels=[0, 1])
