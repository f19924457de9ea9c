"""Tests of theory/dobrushin.py: overlap coefficients, composite rho, beliefs and errors."""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory.dobrushin import (
    FilterInstance,
    bayes_filter,
    belief_path,
    composite_rho,
    contraction,
    error_profile,
    overlap,
    rho_of_model,
    smooth,
    tv,
)
from theory.hmm_strategies import filter_instances, probability_vectors, stochastic_matrices


def _obj(rows):
    return np.array([[F(x) for x in r] for r in rows], dtype=object)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_identity_and_uniform_are_exact(n):
    """d(I) = 0 and d(U) = 1 exactly, so rho(I, I) = 2, rho(U, .) = 0, rho(I, U) = 1."""
    eye = _obj(np.eye(n, dtype=int).tolist())
    uni = np.full((n, n), F(1, n), dtype=object)
    assert overlap(eye) == 0 and isinstance(overlap(eye), F)
    assert overlap(uni) == 1
    assert contraction(eye) == 1 and contraction(uni) == 0
    assert composite_rho([eye], [eye]) == 2
    assert composite_rho([uni], [eye]) == 0
    assert composite_rho([eye], [uni]) == 1
    assert composite_rho([uni, eye], [eye, eye]) == 2  # the sup over actions


def test_overlap_small_exact_values():
    """Hand-computed overlaps: a single row is 1; a 2x2 kernel shares min-mass 3/4."""
    assert overlap([[F(1, 3), F(2, 3)]]) == 1
    assert overlap(_obj([[F(1, 2), F(1, 2)], [F(1, 4), F(3, 4)]])) == F(3, 4)
    P = _obj([[1, 0, 0], [F(1, 2), F(1, 2), 0], [0, F(1, 2), F(1, 2)]])
    assert overlap(P) == 0  # rows 0 and 2 are disjoint


@settings(max_examples=30)
@given(st.integers(1, 4), st.integers(1, 4), st.data())
def test_contraction_is_max_row_tv(n, m, data):
    """1 - d(P) equals the largest TV distance between two rows (exact Fractions)."""
    P = data.draw(stochastic_matrices(n, m, exact=True))
    best = max(tv(P[i], P[j]) for i in range(n) for j in range(n))
    assert contraction(P) == best


@settings(max_examples=30)
@given(st.integers(2, 4), st.integers(1, 4), st.data())
def test_dobrushin_contracts_tv(n, m, data):
    """||pP - qP||_TV <= (1 - d(P)) ||p - q||_TV for random exact p, q, P."""
    P = data.draw(stochastic_matrices(n, m, exact=True))
    p = data.draw(probability_vectors(n, exact=True))
    q = data.draw(probability_vectors(n, exact=True))
    assert tv(p @ P, q @ P) <= contraction(P) * tv(p, q)


def test_float_and_exact_agree():
    """The float path of overlap returns the float of the exact overlap."""
    P = _obj([[F(1, 5), F(4, 5)], [F(7, 10), F(3, 10)]])
    assert overlap(P) == F(1, 2)
    assert overlap(np.array(P, dtype=float)) == pytest.approx(0.5, abs=1e-15)


@pytest.mark.parametrize(
    "bad, match",
    [
        ([[0.5, 0.6]], "sums to"),
        ([[-0.5, 1.5]], "negative"),
        ([0.5, 0.5], "2-D"),
        ([[F(1, 2), F(1, 3)]], "sums to"),
    ],
)
def test_bad_kernels_raise(bad, match):
    """Non-stochastic or non-2-D kernels raise ValueError naming the problem."""
    with pytest.raises(ValueError, match=match):
        overlap(bad)


def test_composite_rho_needs_paired_kernels():
    """Unequal numbers of transition and observation kernels are refused."""
    with pytest.raises(ValueError, match="as many"):
        composite_rho([np.eye(2)], [])


def test_bayes_filter_and_support_condition():
    """F is exact on a small case, and a zero-probability signal raises (support condition)."""
    T = _obj([[1, 0], [0, 1]])
    L = _obj([[F(3, 4), F(1, 4)], [F(1, 4), F(3, 4)]])
    assert list(bayes_filter([F(1, 2), F(1, 2)], T, L, 1)) == [F(1, 4), F(3, 4)]
    with pytest.raises(ValueError, match="support condition"):
        bayes_filter([F(1), F(0)], T, _obj([[1, 0], [0, 1]]), 1)
    assert list(smooth([F(1), F(0)], F(1, 10))) == [F(19, 20), F(1, 20)]


def test_error_profile_silent_channel_hand_values():
    """Silent code, sticky noisy HMM: e_t and eps_t equal hand-computed Fractions."""
    T = _obj([[F(9, 10), F(1, 10)], [F(1, 10), F(9, 10)]])
    Z = _obj([[F(3, 4), F(1, 4)], [F(1, 4), F(3, 4)]])
    inst = FilterInstance([F(1, 2), F(1, 2)], T, Z, _obj([[1], [1]]))
    prof = error_profile(inst, 3)
    # deployed belief stays (1/2, 1/2); one observation moves beta to (3/4, 1/4) or (1/4, 3/4)
    assert prof.error[0] == F(1, 4) and prof.distortion == (F(1, 4),) * 3
    assert prof.error[2] == F(7, 25)
    assert inst.rho == F(4, 5) * F(3, 2)


def test_error_profile_full_code_has_no_error():
    """An identity code carries everything: e_t = eps_t = 0 for all t."""
    T = _obj([[F(1, 2), F(1, 2)], [F(1, 3), F(2, 3)]])
    Z = _obj([[F(2, 3), F(1, 3)], [F(1, 5), F(4, 5)]])
    prof = error_profile(FilterInstance([F(1), F(0)], T, Z, _obj([[1, 0], [0, 1]])), 4)
    assert prof.error == (0,) * 4 and prof.distortion == (0,) * 4


@settings(max_examples=10)
@given(filter_instances(exact=True, max_states=2, max_observations=3, with_reward=True))
def test_error_profile_float_matches_exact(inst):
    """The float64 enumeration agrees with the exact one to 1e-12."""
    flo = FilterInstance(
        np.array(inst.initial, dtype=float),
        np.array(inst.transition, dtype=float),
        np.array(inst.observation, dtype=float),
        np.array(inst.code, dtype=float),
        smoothing=float(inst.smoothing),
        reward=np.array(inst.reward, dtype=float),
    )
    a, b = error_profile(inst, 3), error_profile(flo, 3)
    for xs, ys in [
        (a.error, b.error),
        (a.distortion, b.distortion),
        (a.deployed_value, b.deployed_value),
    ]:
        assert np.allclose([float(x) for x in xs], ys, atol=1e-12)


def test_rho_of_decpomdp_model():
    """rho_of_model reads the joint kernels of a DecPOMDP (here the flag: rho = 2 exactly)."""
    from enumerate import family_t2

    assert rho_of_model(family_t2.flag().model) == 2


def test_belief_path_flag_never_learns_the_mode():
    """Along a flag history (fail into mode a at step 2, then quiet) the omniscient belief knows
    mode a for good while the deployed belief stays split evenly between the two modes."""
    from enumerate import family_t2

    inst = family_t2.flag().filter_instance()
    obs = [0, 1, 3, 3, 3]  # see_ok, see_fail_a, see_failed x3
    msgs = [int(np.argmax([float(x) for x in inst.code[o]])) for o in obs]
    beta, beta_hat = belief_path(inst, obs, msgs)
    assert list(beta[-1]) == [0, 0, 0, 1, 0]
    assert beta_hat[-1][3] == beta_hat[-1][4] == F(1, 2)
    assert tv(beta[-1], beta_hat[-1]) == F(1, 2)
    with pytest.raises(ValueError, match="never sends"):
        belief_path(inst, [0], [1])
