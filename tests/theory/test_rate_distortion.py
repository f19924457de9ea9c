"""Tests of theory.rate_distortion: Blahut–Arimoto and Clarabel against closed forms and each
other, the certificates, the decision problem, and input validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory import info
from theory import rate_distortion as rd
from theory.rate_distortion import blahut as rd_ba
from theory.rate_distortion import clarabel as rd_cl
from theory.rate_distortion import problem as rd_problem
from theory.rd_strategies import decision_problems, probability_vectors, rd_instances


@settings(max_examples=6)
@given(p=st.floats(0.1, 0.9), t=st.floats(0.05, 0.8))
def test_binary_hamming_closed_form(p, t):
    """Both methods give R(D) = h(p) - h(D) for a binary source with Hamming distortion, and
    D(R) inverts it, to 1e-8."""
    D = t * min(p, 1 - p)
    exact = rd.binary_hamming_rate(p, D)
    ba = rd.rate_distortion([p, 1 - p], rd.hamming_distortion(2), D)
    cv = rd.rate_distortion_cvxpy([p, 1 - p], rd.hamming_distortion(2), D)
    assert abs(ba.value - exact) < 1e-8 and ba.lower <= exact + 1e-12 <= ba.upper + 2e-12
    assert abs(cv.value - exact) < 1e-8 and cv.lower - 1e-12 <= exact <= cv.upper + 1e-12
    if exact > 0.05:
        dr = rd.distortion_rate([p, 1 - p], rd.hamming_distortion(2), exact)
        dc = rd.distortion_rate_cvxpy([p, 1 - p], rd.hamming_distortion(2), exact)
        assert abs(dr.value - D) < 1e-8 and abs(dc.value - D) < 1e-8


@settings(max_examples=6)
@given(k=st.integers(2, 5), t=st.floats(0.05, 0.8))
def test_uniform_hamming_closed_form(k, t):
    """Both methods give R(D) = log k - h(D) - D log(k-1) for a uniform k-ary source with
    Hamming distortion, and D(R) inverts it, to 1e-8."""
    D = t * (1 - 1 / k)
    exact = rd.uniform_hamming_rate(k, D)
    src, dist = np.full(k, 1 / k), rd.hamming_distortion(k)
    assert abs(rd.rate_distortion(src, dist, D).value - exact) < 1e-8
    assert abs(rd.rate_distortion_cvxpy(src, dist, D).value - exact) < 1e-8
    if exact > 0.05:
        assert abs(rd.distortion_rate(src, dist, exact).value - D) < 1e-8
        assert abs(rd.distortion_rate_cvxpy(src, dist, exact).value - D) < 1e-8


@settings(max_examples=20)
@given(inst=rd_instances(max_source=3, max_output=3))
def test_ba_and_clarabel_agree_on_random_instances(inst):
    """On random sources and distortions, R(D) and D(R) by Blahut–Arimoto and by Clarabel agree
    to 1e-6, the Clarabel value lies in Blahut-Arimoto's certified bracket, the two certified
    brackets overlap, and the returned codes are feasible."""
    _check_ba_against_clarabel(inst)


@pytest.mark.slow
@settings(max_examples=300)
@given(inst=rd_instances(max_source=5, max_output=5))
def test_ba_and_clarabel_agree_on_many_larger_instances(inst):
    """The same agreement on 300 draws of up to 5 source and 5 output letters (where both
    solvers first met the instances that the chord fallback and Clarabel's fallback tiers
    are for)."""
    _check_ba_against_clarabel(inst)


def _check_ba_against_clarabel(inst):
    p, d, t = inst
    d_min = float((p * d.min(axis=1)).sum())
    d_max = float((p @ d).min())
    D = d_min + t * (d_max - d_min)
    ba = rd.rate_distortion(p, d, D, tol=1e-8)
    cv = rd.rate_distortion_cvxpy(p, d, D)
    assert abs(ba.value - cv.value) < 1e-6
    assert ba.lower - 1e-8 <= cv.value <= ba.upper + 1e-8
    assert ba.distortion <= D + 1e-12 and cv.distortion <= D + 1e-12
    _assert_brackets_meet(ba, cv, 1e-12)
    if ba.value < 0.1:
        return
    R = 0.5 * ba.value
    dr, dc = rd.distortion_rate(p, d, R, tol=1e-8), rd.distortion_rate_cvxpy(p, d, R)
    assert abs(dr.value - dc.value) < 1e-6
    assert dr.rate <= R + 1e-12 and dc.rate <= R + 1e-12
    _assert_brackets_meet(dr, dc, 1e-12)


def _assert_brackets_meet(ba, cv, slack):
    """Blahut-Arimoto's bracket and Clarabel's are certified independently (each from its own
    code and its own line), so both hold the true value and must overlap."""
    assert cv.lower <= ba.upper + slack and ba.lower <= cv.upper + slack


def test_clarabel_certificate_pieces_on_the_binary_hamming_source():
    """The pieces of Clarabel's certificate, on a source with a closed form (p = 0.3, D = 0.1):
    a code that overshoots D (or R) is time-shared back to exactly D (to at most R); and the
    line at the optimal slope ln((1 - D)/D) through the optimal output law
    q(1) = (p - D)/(1 - 2D) touches the curve, R(D) = h(p) - h(D), to 1e-12 bits."""
    p, D = 0.3, 0.1
    prob = rd_problem._prepare([p, 1 - p], rd.hamming_distortion(2))
    exact = rd.binary_hamming_rate(p, D)
    silent = prob.zero_rate_kernel()  # distortion 0.3, rate 0
    time_shared = rd_cl._feasible_at_distortion(prob, silent, D)
    assert abs(prob.distortion_of(time_shared) - D) < 1e-15
    assert rd_cl._feasible_at_distortion(prob, time_shared, D) is time_shared
    identity = np.eye(2)[None]  # distortion 0, rate h(p) = 0.88 bits
    at_rate = rd_cl._feasible_at_rate(prob, identity, 0.5)
    assert rd_problem._cond_mi_nats(prob.weights, prob.source, at_rate) / rd.LN2 <= 0.5 + 1e-15
    beta = math.log((1 - D) / D)
    q1 = (p - D) / (1 - 2 * D)
    line = (rd_cl._line_intercept(prob, beta, np.array([[q1, 1 - q1]])) - beta * D) / rd.LN2
    assert abs(line - exact) < 1e-12
    # a slope off the optimum gives a valid bound, strictly below the curve
    off = (
        rd_cl._line_intercept(prob, 1.5 * beta, np.array([[q1, 1 - q1]])) - 1.5 * beta * D
    ) / rd.LN2
    assert off < exact - 1e-6


def test_distortion_rate_survives_a_loosely_judged_slope():
    """A case hypothesis found: at a loose inner tolerance the two bisection runs at one slope
    land on opposite sides of the rate target, and trusting the better-converged one put the
    wrong end on the bracket. D(R) is now certified and agrees with Clarabel to 1e-8."""
    p = np.array([0.14669927, 0.85330073])
    d = np.array([[1.0, 0.25, 0.75], [0.0, 1.0, 0.0]])
    R = 0.06081941098804722
    ba, cv = rd.distortion_rate(p, d, R, tol=1e-8), rd.distortion_rate_cvxpy(p, d, R)
    assert ba.upper - ba.lower <= 1e-8 and ba.rate <= R + 1e-12
    assert abs(ba.value - cv.value) < 1e-8


def test_nearly_equal_dominated_letter_does_not_stall_the_certificate():
    """A case hypothesis found: letter 1 is dominated by letter 2 but differs from it by only
    0.0016 in one row. Blahut–Arimoto moves mass off it at a ratio of about 1 - 1e-6 per
    iteration, so the certificate stalled near 1e-6 bits for millions of iterations. With
    dominated letters masked, R(D) is certified to 1e-8 within 2,000 iterations a solve, and
    D(R) likewise, both agreeing with Clarabel on the full alphabet."""
    p = np.array([0.5005113400675665, 0.4994886599324335])
    d = np.array(
        [[0.16678165601454767, 1.3e-169, 2.4e-209], [0.0, 0.7739178958454482, 0.7723365721172022]]
    )
    D = 0.013922283888558045
    ba = rd.rate_distortion(p, d, D, tol=1e-8, max_iter=2000, max_steps=60)
    cv = rd.rate_distortion_cvxpy(p, d, D)
    assert ba.upper - ba.lower <= 1e-8 and ba.lower - 1e-9 <= cv.value <= ba.upper + 1e-9
    assert ba.kernel[:, 1].max() == 0.0  # the dominated letter carries nothing
    R = 0.5 * ba.value
    dr = rd.distortion_rate(p, d, R, tol=1e-8, max_iter=2000, max_steps=60)
    assert abs(dr.value - rd.distortion_rate_cvxpy(p, d, R).value) < 1e-8


SLOW_FOR_PLAIN_BA = [
    # (p, d, kind, target): hypothesis draws on which plain Blahut-Arimoto took 15-240 s
    (  # a D(R) target on a linear piece of the curve
        [0.5, 0.5],
        [
            [0.80453144272884, 0.24050099663137, 0.14257096095688],
            [6.1e-208, 0.24050099663137, 0.58056715851356],
        ],
        "D(R)",
        0.4092416880867056,
    ),
    (  # R(D) at a slope where a third letter enters the support
        [0.3850757728894556, 0.48046089753967824, 0.13446332957086618],
        [
            [0.03283275466044722, 4.3e-256, 1.7e-175],
            [0.07377443933948681, 0.3572333618676114, 0.14204268224892494],
            [0.5949568123633228, 0.04162584142471371, 0.31547709593606094],
        ],
        "R(D)",
        0.08579262986446293,
    ),
    (  # a D(R) slope just off a linear piece, one run starting mid-face
        [0.7198698907762664, 0.2801301092237337],
        [
            [0.22475497152589125, 0.35115350224095626, 1.0],
            [0.858195951720953, 0.3057264895604495, 7.7e-234],
        ],
        "D(R)",
        0.28594497941093133,
    ),
]


@pytest.mark.parametrize("p, d, kind, target", SLOW_FOR_PLAIN_BA)
def test_nearly_flat_duals_certify_within_a_small_iteration_cap(p, d, kind, target):
    """Where the dual is nearly flat (a linear piece, a change of support), EM-style
    Blahut-Arimoto is critically slow: plain iterations spent 10^5 iterations and more on each
    of these. With chord slopes and Newton polishing each is certified to 1e-8 within 1,500
    iterations in all, the bracket holding Clarabel's value."""
    p, d = np.array(p), np.array(d)
    if kind == "R(D)":
        ba = rd.rate_distortion(p, d, target, tol=1e-8, max_iter=2000, max_steps=60)
        cv = rd.rate_distortion_cvxpy(p, d, target)
    else:
        ba = rd.distortion_rate(p, d, target, tol=1e-8, max_iter=2000, max_steps=60)
        cv = rd.distortion_rate_cvxpy(p, d, target)
    assert ba.upper - ba.lower <= 1e-8 and ba.iterations <= 1500
    assert ba.lower - 1e-9 <= cv.value <= ba.upper + 1e-9


@settings(max_examples=20)
@given(inst=rd_instances(max_source=4, max_output=4), beta=st.floats(0.1, 30.0), data=st.data())
def test_newton_polish_stays_in_the_simplex_and_never_lowers_the_dual(inst, beta, data):
    """The polish maps an output law in the simplex to one in the simplex with phi(r) =
    sum_x p(x) log sum_y r(y) exp(-beta d(x, y)) no lower, up to the rounding of phi itself
    (16 ulps of its magnitude: at |phi| = 7 one ulp is 9e-16, and a polish that returns the
    optimum bit-for-bit differently can move phi by two), and leaves the optimum (the law
    Blahut-Arimoto certifies to 1e-12 bits) where it is, up to 1e-11."""
    p, d, _ = inst
    prob = rd_problem._prepare(p, d)
    negbd = np.where(prob.mask, -beta * prob.dist, -np.inf)
    start = np.array(data.draw(probability_vectors(d.shape[1])))[None]

    def phi(r):
        return float(p @ np.log(np.exp(negbd[0]) @ r[0]))

    def rounding(value):
        return 16 * np.finfo(float).eps * max(1.0, abs(value))

    polished = rd_ba._newton_polish(negbd, prob.source, start)
    assert np.all(polished >= 0) and abs(polished.sum() - 1.0) < 1e-12
    assert phi(polished) >= phi(start) - rounding(phi(start))
    best = rd_ba._ba(prob, beta, 1e-12, 200_000)
    again = rd_ba._newton_polish(negbd, prob.source, best.output)
    top = phi(best.output)
    assert top - rounding(top) <= phi(again) <= top + 1e-11


@settings(max_examples=8)
@given(inst=rd_instances(max_source=3, max_output=3), extra=st.floats(0.0, 0.2), copy=st.booleans())
def test_dominated_letters_are_masked_and_leave_the_curve_unchanged(inst, extra, copy):
    """Appending a copy of letter 0 (``copy``) or a letter worse than it by ``extra`` in every
    row masks the appended letter and leaves the original letters masked as before; R(D) on the
    enlarged alphabet equals R(D) on the original to the certificate's tolerance."""
    p, d, t = inst
    d_min, d_max = float((p * d.min(axis=1)).sum()), float((p @ d).min())
    D = d_min + t * (d_max - d_min)
    worse = d[:, :1] + (0.0 if copy else extra)
    big = np.concatenate([d, worse], axis=1)
    pruned, before = (
        rd_problem._without_dominated(rd_problem._prepare(p, m)).mask[0] for m in (big, d)
    )
    assert not pruned[:, -1].any()
    assert np.array_equal(pruned[:, :-1], before)
    a, b = rd.rate_distortion(p, d, D, tol=1e-8), rd.rate_distortion(p, big, D, tol=1e-8)
    assert abs(a.value - b.value) <= 1e-8
    assert b.kernel[:, -1].max() == 0.0


@settings(max_examples=4)
@given(
    prob=decision_problems(max_contexts=2, max_states=3, max_observations=2, max_actions=2),
    t=st.floats(0.2, 0.8),
)
def test_decision_problem_both_ways(prob, t):
    """The information-constrained decision problem solved by Blahut–Arimoto and by Clarabel
    agrees to 1e-6; its zero-loss rate agrees too, and below R0 the loss is positive."""
    r0_ba = rd.zero_loss_rate(prob)
    r0_cv = rd.zero_loss_rate(prob, method="clarabel")
    assert abs(r0_ba.value - r0_cv.value) < 1e-6
    rate = max(t * r0_ba.value, 0.02)
    ba = rd.optimal_value(prob, rate, tol=1e-8)
    cv = rd.optimal_value(prob, rate, method="clarabel")
    assert abs(ba.value - cv.value) < 1e-6
    assert ba.cost <= rate + 1e-9 and ba.value <= ba.upper
    assert prob.silent_value() - 1e-9 <= ba.value <= prob.envelope_value() + 1e-9
    if r0_ba.lower > rate + 1e-6:
        assert prob.envelope_value() - ba.upper > 0


def test_value_curve_and_zero_loss_rate_of_a_two_class_problem():
    """For a receiver that needs one fair bit of a 2-bit state, R0 = 1 bit, the loss vanishes
    at R0 and is positive and decreasing below it, with a positive multiplier."""
    prob = rd.DecisionProblem.simple([0.25] * 4, [[1, 0], [1, 0], [0, 1], [0, 1]])
    r0 = rd.zero_loss_rate(prob)
    assert abs(r0.value - 1.0) < 1e-9
    curve = rd.value_curve(prob, [0.2, 0.6, r0.upper])
    assert curve["loss"][-1] < 1e-12
    assert curve["loss"][0] > curve["loss"][1] > 0
    assert np.all(curve["multiplier"][:2] > 0)
    # binary symmetric loss: V*(R) = 1 - h^{-1}(1 - R) for this problem
    eps = rd.distortion_rate([0.5, 0.5], rd.hamming_distortion(2), 0.6).value
    assert abs(curve["value"][1] - (1 - eps)) < 1e-8


def test_certified_line_is_a_lower_bound_everywhere():
    """The Blahut–Arimoto line a - beta D' lies below the true R(D') at other D' too."""
    res = rd.blahut_arimoto([0.3, 0.7], rd.hamming_distortion(2), 2.0)
    for D in (0.0, 0.05, 0.1, 0.2, 0.29):
        assert res.line_bits(D) <= rd.binary_hamming_rate(0.3, D) + 1e-12
    assert res.gap <= 1e-10


@settings(max_examples=10)
@given(p=probability_vectors(3), k=st.integers(2, 3), data=st.data())
def test_private_mi_helper_matches_theory_info(p, k, data):
    """The hot-loop helper conditional_mutual_information_bits equals theory.info's I(X;Y|U)."""
    kern = np.array([data.draw(probability_vectors(k, min_mass=0.0)) for _ in range(3)])
    w = np.array([0.4, 0.6])
    src = np.stack([p, p[::-1]])
    kernel = np.stack([kern, kern[::-1]])
    joint = w[:, None, None] * src[:, :, None] * kernel
    ref = float(info.conditional_mutual_information(joint, 1, 2, 0))
    assert abs(rd.conditional_mutual_information_bits(w, src, kernel) - ref) < 1e-12


def test_bad_inputs_raise():
    """Malformed sources, distortions, targets and decision problems raise ValueError."""
    with pytest.raises(ValueError, match="probability"):
        rd.rate_distortion([0.5, 0.6], rd.hamming_distortion(2), 0.1)
    with pytest.raises(ValueError, match="below the minimum"):
        rd.rate_distortion([0.5, 0.5], rd.hamming_distortion(2) + 0.5, 0.1)
    with pytest.raises(ValueError, match="rate"):
        rd.distortion_rate([0.5, 0.5], rd.hamming_distortion(2), -1.0)
    with pytest.raises(ValueError, match="2-D"):
        rd.rate_distortion([0.5, 0.5], np.zeros(2), 0.1)
    with pytest.raises(ValueError, match="weights"):
        rd.rate_distortion(np.full((2, 2), 0.5), np.zeros((2, 2, 2)), 0.1)
    with pytest.raises(ValueError, match="sum 1"):
        rd.DecisionProblem.simple([0.5, 0.4], [[1, 0], [0, 1]])
    with pytest.raises(ValueError, match="method"):
        rd.optimal_value(rd.DecisionProblem.simple([0.5, 0.5], np.eye(2)), 0.5, method="x")
    prob = rd.DecisionProblem.simple([0.5, 0.5], np.eye(2))
    with pytest.raises(ValueError, match="probability vector"):
        prob.code_value(np.array([[[0.5, 0.6], [1.0, 0.0]]]))


def test_trivial_rates():
    """At rate 0 D(R) is the best constant output; above R(D_min) it is D_min."""
    p, d = np.array([0.2, 0.8]), rd.hamming_distortion(2)
    assert math.isclose(rd.distortion_rate(p, d, 0.0).value, 0.2)
    assert rd.distortion_rate(p, d, 1.0).value == 0.0
    assert rd.rate_distortion(p, d, 0.5).value == 0.0


def test_a_stalled_chord_search_falls_back_to_bisection():
    """A case a 300-draw run of the agreement property on up to 5x5 found: every chord step
    lands on the low side of a loosely solved high end, and the chord search alone stops at
    gap 8e-6 after 200 steps. distortion_rate then bisects only, and certifies D(R) to 1e-8
    around Clarabel's value."""
    p = np.array([0.16, 0.2, 0.16, 0.32, 0.16])
    d = np.array(
        [
            [0.5, 0.6875, 0.875],
            [0.28125, 0.75, 0.0],
            [1.0, 0.0, 0.9375],
            [0.625, 0.875, 0.3125],
            [0.484375, 0.75, 0.65625],
        ]
    )
    R = 0.3363574786379243
    prob = rd_problem._without_dominated(rd_problem._prepare(p, d))
    with pytest.raises(RuntimeError, match="not certified"):
        rd_ba._certify(prob, "rate", R, 1e-8, 100_000, 200)
    ba, cv = rd.distortion_rate(p, d, R, tol=1e-8), rd.distortion_rate_cvxpy(p, d, R)
    assert ba.upper - ba.lower <= 1e-8 and ba.lower - 1e-9 <= cv.value <= ba.upper + 1e-9


CLARABEL_NEEDS_A_FALLBACK = [
    # (p, d, t): R(D) at D = D_min + t (D_max - D_min); on both Clarabel 0.11.1 reports the
    # tight tolerances as not quite reached
    (
        [0.0948905109489051, 0.583941605839416, 0.32116788321167883],
        [[0.0, 1.0, 0.046875], [1.0, 0.515625, 0.609375], [1.0, 0.0, 0.0]],
        0.125,
    ),
    (  # found by .ci/run's 300-draw property; every tier ends not quite reached on Clarabel
        # 0.11.1, and the tightest certificate (the second tier's) closes to 6e-11 bits
        [0.24179672949409758, 0.24594672757190245, 0.3047383973825022, 0.20751814555149767],
        [
            [0.6488812676501502, 0.7953633292548481, 0.5404823522665448],
            [2.225073858507e-311, 0.09786918370965439, 0.8585589983321553],
            [0.10824579479028443, 0.0003, 0.13074745819392478],
            [0.0, 0.5883318397014502, 0.8089876470393054],
        ],
        0.17969322506267038,
    ),
    (  # found by .ci/run's 300-draw property; solved only by the third tier
        [0.20725373800184918, 0.07105331312018474, 0.6454967216714038]
        + [0.038098113603281095, 0.038098113603281095],
        [
            [0.991, 0.92390857475675348, 0.098901102095231536, 0.57017620299136629, 1.4e-45],
            [0.141, 0.28119404016897792, 0.85350528927498304, 8.5e-200, 0.18152603025876649],
            [0.24332004285921444, 0.76911919859078171, 0.58680671521257255]
            + [0.30358958197124869, 0.30358958197124869],
            [0.191, 0.38180647791233902, 4.96e-32, 0.34092500609533244, 0.9547806761614881],
            [0.272, 0.093250434732896417, 0.84715050250652335, 0.036723027738234222, 1.4e-45],
        ],
        0.1,
    ),
]


@pytest.mark.parametrize("p, d, t", CLARABEL_NEEDS_A_FALLBACK)
def test_clarabel_falls_back_when_its_residual_stalls(p, d, t):
    """Cases where, at the tight tolerances, Clarabel's primal residual stalls near 1e-10 (an
    output letter nearly unused) and it reports the solve as not quite reached. Whichever tier
    answers them (a smaller static regularisation first, each a fresh solve; or, where every
    tier ends not quite reached, the tightest certificate if it closes to
    CLARABEL_INACCURATE_GAP; the tier logic itself is checked on a scripted problem below),
    the value lies in Blahut-Arimoto's certified bracket to 2e-9 (the looser tiers stop at
    feasibility 1e-10), and the two certified brackets overlap."""
    p, d = np.array(p), np.array(d)
    D = float((p * d.min(axis=1)).sum()) + t * float((p @ d).min() - (p * d.min(axis=1)).sum())
    cv, ba = rd.rate_distortion_cvxpy(p, d, D), rd.rate_distortion(p, d, D, tol=1e-10)
    assert ba.lower - 2e-9 <= cv.value <= ba.upper + 2e-9
    _assert_brackets_meet(ba, cv, 1e-12)
    if cv.extras["status"] != "optimal":
        assert cv.gap <= rd.CLARABEL_INACCURATE_GAP


class _ScriptedProblem:
    """Stands in for a cvxpy problem: each solve takes the next status of a script and records
    the keyword arguments it was called with."""

    def __init__(self, statuses):
        self.statuses, self.calls, self.status = list(statuses), [], None

    def solve(self, **kwargs):
        self.calls.append(kwargs)
        self.status = self.statuses.pop(0)


def _scripted_certificates(gaps):
    """A ``certify`` callable handing out answers with the given gaps, in order."""
    answers = [rd_cl._Certified(1.0, 1.0 - g, 1.0, np.eye(2)[None], 1.0) for g in gaps]
    return lambda: answers.pop(0)


@pytest.mark.parametrize("n_inaccurate", range(len(rd.CLARABEL_TIERS)))
def test_solve_walks_the_tiers_in_order_each_from_a_fresh_start(n_inaccurate):
    """While Clarabel says ``optimal_inaccurate``, :func:`_solve` moves to the next tier, never
    warm-started from the one before, and returns the first optimal solve with the settings
    of its tier, even where an inaccurate one before it certified tighter. (The tier logic is
    checked here on a scripted problem because which tier a real instance needs depends on
    Clarabel's version.)"""
    import cvxpy as cp

    problem = _ScriptedProblem([cp.OPTIMAL_INACCURATE] * n_inaccurate + [cp.OPTIMAL])
    gaps = [1e-12] * n_inaccurate + [1e-3]
    answer, used, status = rd_cl._solve(problem, "R(D)", _scripted_certificates(gaps), 1e-8)
    assert status == cp.OPTIMAL and answer.gap == pytest.approx(1e-3)
    assert used == rd.CLARABEL_TIERS[n_inaccurate]
    assert len(problem.calls) == n_inaccurate + 1
    for call, tier in zip(problem.calls, rd.CLARABEL_TIERS):
        assert call.pop("warm_start") is False and call.pop("solver") == cp.CLARABEL
        assert call == tier


def test_solve_keeps_the_tightest_inaccurate_solve_only_when_its_certificate_closes():
    """Inaccurate at every tier: the solve with the smallest certified gap is returned, with its
    tier's settings and the status, when that gap is at most the tolerance; otherwise the
    error names the program, the status and the gap."""
    import cvxpy as cp

    n = len(rd.CLARABEL_TIERS)
    gaps = [3e-8, 5e-9, 2e-8, 1e-7][:n]
    answer, used, status = rd_cl._solve(
        _ScriptedProblem([cp.OPTIMAL_INACCURATE] * n), "R(D)", _scripted_certificates(gaps), 1e-8
    )
    assert status == cp.OPTIMAL_INACCURATE and answer.gap == pytest.approx(min(gaps))
    assert used == rd.CLARABEL_TIERS[int(np.argmin(gaps))]
    exhausted = _ScriptedProblem([cp.OPTIMAL_INACCURATE] * n)
    with pytest.raises(
        RuntimeError, match=r"did not solve D\(R\).*optimal_inaccurate.*gap of 5e-09"
    ):
        rd_cl._solve(exhausted, "D(R)", _scripted_certificates(gaps), 1e-9)
    assert len(exhausted.calls) == n


def test_solve_raises_at_once_when_a_solve_fails_outright():
    """Any status but optimal / optimal_inaccurate raises, naming it, without a retry and
    without a certificate."""
    import cvxpy as cp

    infeasible = _ScriptedProblem([cp.INFEASIBLE, cp.OPTIMAL])
    with pytest.raises(RuntimeError, match="infeasible"):
        rd_cl._solve(infeasible, "R(D)", _scripted_certificates([]), 1e-8)
    assert len(infeasible.calls) == 1


@pytest.mark.parametrize("module", ["problem", "blahut", "clarabel", "closed_forms", "decision"])
def test_doctests(module):
    """Every docstring example of the package's modules gives the stated output."""
    import doctest
    import importlib

    mod = importlib.import_module(f"theory.rate_distortion.{module}")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
