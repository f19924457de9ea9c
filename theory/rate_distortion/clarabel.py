r"""Method 2: the same programs as exponential-cone programs in cvxpy, solved by Clarabel and
certified from Clarabel's own primal and dual.

The joint :math:`P(x,y\mid u)` is the variable, the rate is
:math:`\sum_{x,y} \mathrm{rel\_entr}(P_{xy}, p_x q_y)` with :math:`q = \sum_x P` affine (jointly
convex: exponential cone). Clarabel's default tolerances leave errors of order
:math:`10^{-8}` on these problems, which is not enough to match closed forms to
:math:`10^{-8}`; :data:`CLARABEL_SETTINGS` tightens the gap and feasibility tolerances to
:math:`10^{-12}`. When Clarabel reports those as not quite reached (``optimal_inaccurate``,
seen on programs whose optimum sits on the cone boundary) the solve is repeated with each
later entry of :data:`CLARABEL_TIERS` in turn (on some programs with an output letter nearly
unused the primal residual stalls near ``1.6e-10`` unless the static regularisation is made
smaller); any other status raises. Each tier is a fresh Clarabel solve (cvxpy's warm start
would carry the last tier's settings and state into the next). Forbidden pairs are left out
of the variables altogether.

Clarabel's answers are certified, so neither method is taken on trust: its code bounds the
value from above (time-shared with a least-distortion or a zero-rate code where it overshoots
the budget by the solver's tolerance), and the certified line of :mod:`.blahut`
bounds it from below, at the slope of Clarabel's multiplier (refined by maximising the bound
within a factor e of it) and at Clarabel's output law after Newton steps on the dual
(:func:`_line_intercept`; the line is first-order sensitive to the law, which Clarabel gives
to about 1e-8). The objective is moved into that bracket. If every tier ends inaccurate, the
solve with the tightest certificate is kept when its gap is at most
:data:`CLARABEL_INACCURATE_GAP`; otherwise the solve raises. ``extras`` names the settings and
the status. How often each tier answers, and the certificates' widths, are in
``results/benchmarks/clarabel_survey.txt`` (``benchmarks/survey_clarabel.py``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from theory.rate_distortion.blahut import _argmin_mask, _ba, _newton_polish
from theory.rate_distortion.problem import LN2, RDResult, _cond_mi_nats, _prepare, _Problem

#: Clarabel settings used by every cvxpy program here. The defaults (gap tolerances 1e-8)
#: leave ~1e-8 errors on the closed-form checks; these reach ~1e-13.
CLARABEL_SETTINGS: dict[str, float | int] = {
    "tol_gap_abs": 1e-12,
    "tol_gap_rel": 1e-12,
    "tol_feas": 1e-12,
    "tol_ktratio": 1e-10,
    "max_iter": 400,
}
_LOOSER = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}
_SMALL_REGULARISATION = {"static_regularization_constant": 1e-10}  # Clarabel's default: 1e-8
#: The settings :func:`_solve` tries, in order, while Clarabel reports the ones before as not
#: quite reached (``optimal_inaccurate``); ``extras["settings"]`` is the one that succeeded.
#: After :data:`CLARABEL_SETTINGS`: a smaller static regularisation, which lets the primal
#: residual fall below 1e-10 where an output letter is nearly unused; then tolerances 1e-10
#: with it and, last, without it.
CLARABEL_TIERS: tuple[dict[str, float | int], ...] = (
    CLARABEL_SETTINGS,
    {**CLARABEL_SETTINGS, **_SMALL_REGULARISATION},
    {**CLARABEL_SETTINGS, **_SMALL_REGULARISATION, **_LOOSER},
    {**CLARABEL_SETTINGS, **_LOOSER},
)
#: When every tier ends ``optimal_inaccurate``, the solve with the tightest certificate is
#: kept if that certificate's gap is at most this (bits for a rate, a share of the curve's
#: distortion span for a distortion); otherwise the solve raises.
CLARABEL_INACCURATE_GAP = 1e-8

__all__ = [
    "CLARABEL_INACCURATE_GAP",
    "CLARABEL_SETTINGS",
    "CLARABEL_TIERS",
    "distortion_rate_cvxpy",
    "minimum_distortion_rate_cvxpy",
    "rate_distortion_cvxpy",
]


def _cvx_program(prob: _Problem):
    """Per context, a variable over the *allowed* (x, y) pairs only (forbidden pairs are not
    variables at all, which keeps the cone program well conditioned)."""
    import cvxpy as cp

    n_u, n_x, n_y = prob.dist.shape
    joints, rates, dists, cons = [], [], [], []
    for u in range(n_u):
        xs, ys = np.nonzero(prob.mask[u])
        n = xs.size
        z = cp.Variable(n, nonneg=True)
        p = prob.source[u]
        rows = np.zeros((n_x, n))
        rows[xs, np.arange(n)] = 1.0
        cols = np.zeros((n_y, n))
        cols[ys, np.arange(n)] = 1.0
        # (p ⊗ q) at the allowed pairs: p[x_i] * sum_{j: y_j = y_i} z_j, affine in z.
        prod = (p[xs][:, None] * cols[ys]) @ z
        rates.append(prob.weights[u] * cp.sum(cp.rel_entr(z, prod)) / LN2)
        dists.append(prob.weights[u] * (prob.dist[u][xs, ys] @ z))
        cons.append(rows @ z == p)
        joints.append((xs, ys, z))
    return joints, sum(rates), sum(dists), cons


@dataclass(frozen=True)
class _Certified:
    """Clarabel's answer with its certificate: ``lower <= truth <= upper`` by construction,
    ``kernel`` a feasible code attaining ``upper``, ``value`` the objective clipped to the
    bracket, ``beta`` the slope of the certified line (nats per unit distortion)."""

    value: float
    lower: float
    upper: float
    kernel: np.ndarray
    beta: float

    @property
    def gap(self) -> float:
        return self.upper - self.lower


def _solve(problem, what: str, certify, gap_tol: float) -> tuple[_Certified, dict, str]:
    """Solve with each of :data:`CLARABEL_TIERS` in turn while Clarabel reports the tolerances
    as not quite reached (``optimal_inaccurate``), certifying every solve with ``certify()``.

    Returns the certified answer, the settings that produced it and the final status. The
    first ``optimal`` solve is returned as it is; if every tier ends inaccurate, the solve with
    the tightest certificate is returned when its gap is at most ``gap_tol``. Any other status,
    or a wider gap, raises."""
    import cvxpy as cp

    best = None
    for settings in CLARABEL_TIERS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            # warm_start=False: cvxpy would otherwise update the cached solver of the last
            # tier, whose settings and state then leak into this one.
            problem.solve(solver=cp.CLARABEL, warm_start=False, **settings)
        if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            raise RuntimeError(f"Clarabel did not solve {what}: status {problem.status}")
        answer = certify()
        if problem.status == cp.OPTIMAL:
            return answer, dict(settings), cp.OPTIMAL
        if best is None or answer.gap < best[0].gap:
            best = (answer, dict(settings))
    answer, settings = best
    if answer.gap <= gap_tol:
        return answer, settings, cp.OPTIMAL_INACCURATE
    raise RuntimeError(
        f"Clarabel did not solve {what} to optimality: status optimal_inaccurate at every "
        f"tier, and the tightest certificate leaves a gap of {answer.gap:.3g} "
        f"(more than {gap_tol:.3g})"
    )


def _kernel_from_joints(prob: _Problem, joints) -> np.ndarray:
    n_u, n_x, n_y = prob.dist.shape
    kern = np.empty((n_u, n_x, n_y))
    for u, (xs, ys, z) in enumerate(joints):
        J = np.zeros((n_x, n_y))
        J[xs, ys] = np.clip(np.asarray(z.value, float), 0.0, None)
        rows = J.sum(axis=1, keepdims=True)
        kern[u] = np.where(rows > 0, J / np.where(rows > 0, rows, 1.0), 1.0 / n_y)
    return kern


def _line_intercept(prob: _Problem, beta: float, law: np.ndarray) -> float:
    r""":math:`a(\beta, r)` in nats of the certified line :math:`R(D') \ge (a - \beta D')/\ln 2`
    (:mod:`.blahut`), at an output law :math:`r` near ``law`` (Clarabel's, per context).

    The line holds for every :math:`r`, but it is first-order sensitive to it and Clarabel's
    law is good to about 1e-8 (measured: lines 4e-8 bits short of the code's rate), so
    :math:`r` is ``law`` after Newton steps on Blahut's dual at this slope
    (:func:`_newton_polish`), floored at 1e-15 to keep :math:`Z(x) > 0`. The intercept is that
    of one Blahut–Arimoto step from :math:`r`, whose certificate is computed before any
    update."""
    negbd = np.where(prob.mask, -beta * prob.dist, -np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        polished = _newton_polish(negbd, prob.source, law)
    # a law that leaves some state no allowed letter has no Newton step: keep it as it is
    r = np.maximum(polished if np.isfinite(polished).all() else law, 1e-15)
    r /= r.sum(axis=1, keepdims=True)
    return _ba(prob, beta, math.inf, 1, init=r).intercept


def _output_law(prob: _Problem, kernel: np.ndarray) -> np.ndarray:
    return np.einsum("ux,uxy->uy", prob.source, kernel)


def _best_line(bound, beta0: float) -> tuple[float, float]:
    """The best of the certified lower bounds ``bound(beta)`` over slopes within a factor e of
    Clarabel's multiplier ``beta0``, with its slope. Every slope gives a valid bound, but a
    multiplier solved loosely gives a loose one (measured: gaps of 1e-6 bits where the
    primal code is good to 1e-9), so the bound is maximised over the slope."""
    from scipy.optimize import minimize_scalar

    best = (bound(beta0), beta0)
    if not 0 < beta0 < math.inf:
        return best
    log0 = math.log(beta0)
    found = minimize_scalar(
        lambda s: -bound(math.exp(s)),
        bounds=(log0 - 1.0, log0 + 1.0),
        method="bounded",
        options={"xatol": 1e-10},
    )
    return (-found.fun, math.exp(found.x)) if -found.fun > best[0] else best


def _slope(dual) -> float:
    """A multiplier as a finite slope >= 0 (0 when the solver gives none)."""
    value = math.nan if dual is None else float(dual)
    return max(value, 0.0) if np.isfinite(value) else 0.0


def _feasible_at_distortion(prob: _Problem, kernel: np.ndarray, D: float) -> np.ndarray:
    """``kernel`` if its distortion is at most ``D``; else its time-sharing with a least-
    distortion code that meets ``D`` exactly (feasible, by linearity of distortion)."""
    dk = prob.distortion_of(kernel)
    if dk <= D or dk <= prob.d_min:
        return kernel
    # at most 1: a D within rounding below D_min (which the callers let through) gets D_min
    theta = min((dk - D) / (dk - prob.d_min), 1.0)
    return (1.0 - theta) * kernel + theta * prob.least_distortion_kernel()


def _feasible_at_rate(prob: _Problem, kernel: np.ndarray, R: float) -> np.ndarray:
    """``kernel`` if its rate is at most ``R`` bits; else its time-sharing with a zero-rate code,
    weighted so that the rate is at most ``R`` by convexity of :math:`I` in the channel."""
    rk = _cond_mi_nats(prob.weights, prob.source, kernel) / LN2
    if rk <= R:
        return kernel
    keep = R / rk
    return keep * kernel + (1.0 - keep) * prob.zero_rate_kernel()


def rate_distortion_cvxpy(source, distortion, D: float, *, weights=None, mask=None) -> RDResult:
    r""":math:`R(D)` in bits as an exponential-cone program solved by Clarabel, certified.

    Minimise :math:`\sum_u p(u)\sum_{x,y}\mathrm{rel\_entr}(P_u(x,y), p(x\mid u) q_u(y))/\ln 2`
    over joints :math:`P_u \ge 0` with :math:`\sum_y P_u(x,y) = p(x\mid u)`,
    :math:`q_u = \sum_x P_u(x,\cdot)`, subject to :math:`\sum_u p(u)\langle P_u, d_u\rangle \le D`.
    The slope ``beta`` reported is that of the certified line, the distortion constraint's
    multiplier (in nats) refined by maximising the line.

    The bracket is Clarabel's own: ``upper`` is the rate of its code (time-shared with a
    least-distortion code where it overshoots ``D``), ``lower`` the certified line at
    ``beta`` through the code's output law after Newton steps on the dual
    (:func:`_line_intercept`).

    >>> from theory.rate_distortion.closed_forms import binary_hamming_rate
    >>> res = rate_distortion_cvxpy([0.3, 0.7], 1 - np.eye(2), 0.1)
    >>> abs(res.value - binary_hamming_rate(0.3, 0.1)) < 1e-9
    True
    """
    import cvxpy as cp

    prob = _prepare(source, distortion, weights, mask)
    D = float(D)
    if D < prob.d_min - 1e-12 * prob.scale:
        raise ValueError(f"distortion {D} is below the minimum achievable {prob.d_min}")
    joints, rate, dist, cons = _cvx_program(prob)
    budget = dist <= D
    problem = cp.Problem(cp.Minimize(rate), [*cons, budget])

    def certify() -> _Certified:
        solved = _kernel_from_joints(prob, joints)
        law = _output_law(prob, solved)
        kern = _feasible_at_distortion(prob, solved, D)
        upper = _cond_mi_nats(prob.weights, prob.source, kern) / LN2
        line, beta = _best_line(
            lambda b: (_line_intercept(prob, b, law) - b * D) / LN2,
            _slope(budget.dual_value) * LN2,
        )
        return _certified(problem.value, max(line, 0.0), upper, kern, beta)

    answer, used, status = _solve(problem, f"R({D})", certify, CLARABEL_INACCURATE_GAP)
    return _rd_result(prob, answer, used, status)


def distortion_rate_cvxpy(source, distortion, R: float, *, weights=None, mask=None) -> RDResult:
    r""":math:`D(R)` as an exponential-cone program solved by Clarabel (``R`` in bits), certified.

    Minimise :math:`\sum_u p(u)\langle P_u, d_u\rangle` subject to the rate of
    :func:`rate_distortion_cvxpy` being at most ``R``. ``upper`` is the distortion of
    Clarabel's code (time-shared with a zero-rate code where it overshoots ``R``), ``lower`` is
    :math:`(a - R\ln 2)/\beta` from the certified line at slope ``beta`` (nats per unit
    distortion): :math:`\ln 2` over the rate constraint's multiplier, refined by maximising
    the bound; ``lower`` is :math:`D_{\min}` and ``beta`` is ``inf`` when the multiplier
    is 0. ``extras["multiplier"]`` is :math:`\ln 2/\beta`.

    >>> from theory.rate_distortion.closed_forms import uniform_hamming_rate
    >>> res = distortion_rate_cvxpy(np.ones(3) / 3, 1 - np.eye(3), 1.0)
    >>> abs(uniform_hamming_rate(3, res.value) - 1.0) < 1e-8
    True
    """
    import cvxpy as cp

    prob = _prepare(source, distortion, weights, mask)
    R = float(R)
    if R < 0 or not np.isfinite(R):
        raise ValueError(f"rate must be finite and >= 0, got {R}")
    joints, rate, dist, cons = _cvx_program(prob)
    budget = rate <= R
    problem = cp.Problem(cp.Minimize(dist), [*cons, budget])

    def certify() -> _Certified:
        mult = _slope(budget.dual_value)
        solved = _kernel_from_joints(prob, joints)
        law = _output_law(prob, solved)
        kern = _feasible_at_rate(prob, solved, R)
        upper = prob.distortion_of(kern)
        lower, beta = prob.d_min, math.inf
        if mult > 0:
            line, beta = _best_line(
                lambda b: (_line_intercept(prob, b, law) - R * LN2) / b, LN2 / mult
            )
            lower = max(lower, line)
        return _certified(problem.value, lower, upper, kern, beta)

    answer, used, status = _solve(problem, f"D({R})", certify, CLARABEL_INACCURATE_GAP * prob.scale)
    multiplier = LN2 / answer.beta if np.isfinite(answer.beta) else 0.0
    return _rd_result(prob, answer, used, status, multiplier=multiplier)


def minimum_distortion_rate_cvxpy(
    source, distortion, *, weights=None, mask=None, atol: float = 1e-12
) -> RDResult:
    r""":math:`R(D_{\min})` in bits by Clarabel: minimum rate over the argmin support, certified
    by the line at slope 0 on that support (as :func:`minimum_distortion_rate`).

    >>> res = minimum_distortion_rate_cvxpy([0.25, 0.25, 0.5], [[0, 1], [0, 1], [1, 0]])
    >>> round(res.value, 8)
    1.0
    """
    import cvxpy as cp

    prob = _prepare(source, distortion, weights, mask)
    sub = _Problem(prob.weights, prob.source, prob.dist, _argmin_mask(prob, atol), prob.squeeze)
    joints, rate, _, cons = _cvx_program(sub)
    problem = cp.Problem(cp.Minimize(rate), cons)

    def certify() -> _Certified:
        kern = _kernel_from_joints(sub, joints)
        upper = _cond_mi_nats(sub.weights, sub.source, kern) / LN2
        line = _line_intercept(sub, 0.0, _output_law(sub, kern)) / LN2
        return _certified(problem.value, max(line, 0.0), upper, kern, math.inf)

    answer, used, status = _solve(problem, "R(D_min)", certify, CLARABEL_INACCURATE_GAP)
    return _rd_result(prob, answer, used, status)


def _certified(objective, lower: float, upper: float, kernel, beta: float) -> _Certified:
    """The bracket ``[min(lower, upper), upper]`` (a line above the code only by rounding), with
    the solver's objective moved into it (it can stray by the solver's own tolerance)."""
    lower = min(lower, upper)
    return _Certified(min(max(float(objective), lower), upper), lower, upper, kernel, beta)


def _rd_result(prob: _Problem, answer: _Certified, settings: dict, status: str, **extras):
    """An :class:`RDResult` from a certified Clarabel answer; ``extras`` join the settings
    and the status."""
    kern = answer.kernel
    return RDResult(
        answer.value,
        answer.lower,
        answer.upper,
        _cond_mi_nats(prob.weights, prob.source, kern) / LN2,
        prob.distortion_of(kern),
        prob.out(kern),
        answer.beta,
        "clarabel",
        extras={"settings": settings, "status": status, **extras},
    )
