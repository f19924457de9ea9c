r"""Method 1: Blahut–Arimoto with certified bounds.

For a slope :math:`\beta \ge 0` and an output law :math:`r_u`, the test channel
:math:`Q(y\mid u,x) \propto r_u(y) e^{-\beta d(u,x,y)}` and the certified line

.. math::

    R(D') \;\ge\; a(\beta, r) - \beta D',\qquad
    a(\beta, r) = \sum_u p(u)\Big[-\sum_x p(x\mid u)\log Z_u(x) - \log\max_y c_u(y)\Big],

with :math:`Z_u(x) = \sum_y r_u(y) e^{-\beta d}` and
:math:`c_u(y) = \sum_x p(x\mid u) e^{-\beta d(u,x,y)} / Z_u(x)`, holds for **every** :math:`D'`
(it is the dual bound of Blahut 1972, Thm. 8, obtained by scaling
:math:`\lambda(x) = 1/(Z(x)\max c)` into the dual feasible set). The iterate :math:`Q` itself is
feasible, so :math:`I(Q)` is an upper bound at its own distortion; the gap between the two at
:math:`D' = D_Q` is :math:`\sum_u p(u)[\log\max_y c_u - \sum_y q_u(y)\log c_u(y)] \ge 0` and the
iteration stops when it falls below the tolerance. :func:`rate_distortion` and
:func:`distortion_rate` search :math:`\beta` (chord steps safeguarded by bisection, and
bisection alone when the chord search does not certify) and certify the value at a *given*
``D`` (or ``R``) by time-sharing the two bracketing test channels (feasible, by linearity of
distortion and convexity of :math:`I`) against the better of the two lines.

Blahut–Arimoto is the EM iteration of the dual (see :func:`_newton_polish`) and slows down
critically where the curve changes character: on a linear piece (a slope with a whole face of
optimal codes), where an output letter enters or leaves the support, and where a dominated
letter nearly equals the letter that dominates it. Three measures keep it fast, none of which
touches the bounds, which are valid for any iterate: dominated letters are masked first
(:func:`~theory.rate_distortion.problem._without_dominated`, exact); the slope search tries
the chord's slope, which certifies a linear piece in one step (:func:`_certify`); and the
inner loop takes Newton steps on the output law every 32 iterations, with an active set for
letters that leave or re-enter the support. Timings are in
``results/benchmarks/rate_distortion.txt`` (``benchmarks/bench_rate_distortion.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from theory.rate_distortion.problem import (
    LN2,
    RDResult,
    _cond_mi_nats,
    _prepare,
    _Problem,
    _without_dominated,
)

__all__ = [
    "BAResult",
    "blahut_arimoto",
    "distortion_rate",
    "minimum_distortion_rate",
    "rate_distortion",
]


@dataclass(frozen=True)
class BAResult:
    r"""One Blahut–Arimoto solve at a fixed slope.

    Attributes
    ----------
    beta : the slope :math:`\beta` (nats per unit distortion).
    kernel : the test channel :math:`Q(y \mid [u,] x)`.
    output : the output law :math:`q_u(y)` of ``kernel`` (use to warm-start).
    rate : :math:`I(X; Y \mid U)` of ``kernel``, bits (an upper bound on :math:`R(D_Q)`).
    distortion : :math:`D_Q`, the expected distortion of ``kernel``.
    intercept : :math:`a` of the certified line :math:`R(D') \ge a - \beta D'`, in **nats**.
    gap : ``rate - (a - beta * distortion)`` in bits (certified suboptimality).
    iterations : iterations used.
    """

    beta: float
    kernel: np.ndarray
    output: np.ndarray
    rate: float
    distortion: float
    intercept: float
    gap: float
    iterations: int

    def line_bits(self, d: float) -> float:
        """The certified lower bound on :math:`R(d)` from this solve, in bits."""
        return (self.intercept - self.beta * d) / LN2


def _ba(prob: _Problem, beta: float, tol_bits: float, max_iter: int, init=None) -> BAResult:
    if beta < 0 or not np.isfinite(beta):
        raise ValueError(f"beta must be finite and >= 0, got {beta}")
    n_u, n_x, n_y = prob.dist.shape
    negbd = np.where(prob.mask, -beta * prob.dist, -np.inf)
    logr = np.full((n_u, n_y), -math.log(n_y)) if init is None else _safe_log(init)
    src = prob.source
    live = src > 0
    weights = prob.weights
    for it in range(1, max_iter + 1):
        logk = logr[:, None, :] + negbd
        peak = logk.max(axis=2, keepdims=True)
        peak = np.where(np.isfinite(peak), peak, 0.0)
        ek = np.exp(logk - peak)
        sums = ek.sum(axis=2, keepdims=True)
        kern = ek / sums
        logz = (np.log(sums) + peak)[:, :, 0]
        q = np.einsum("ux,uxy->uy", src, kern)
        # Checking the certificate costs about as much as an iteration; do it every 4th.
        if it % 4 and it != max_iter:
            logr = _safe_log(q)
            continue
        kern = np.where(live[:, :, None], kern, 1.0 / n_y)  # rows of probability 0: anything
        logz = np.where(live, logz, 0.0)
        c = np.einsum("ux,uxy->uy", src, np.exp(negbd - logz[:, :, None]))
        logc_max = np.log(c.max(axis=1))
        rate = _cond_mi_nats(weights, src, kern)
        dist = prob.distortion_of(kern)
        a = float(np.dot(weights, -(src * logz).sum(axis=1) - logc_max))
        gap = max(rate - (a - beta * dist), 0.0) / LN2
        if gap <= tol_bits or it == max_iter:
            return BAResult(beta, kern, q, rate / LN2, dist, a, gap, it)
        # Active set: Blahut-Arimoto removes an output letter that leaves the support only
        # geometrically slowly (with ratio c(y) -> 1 near a support transition). Drop letters
        # that are small and shrinking (c < 1); put back any dropped letter whose c exceeds 1.
        # The certificate above runs over every letter, so this changes speed, never bounds.
        drop = (q < 1e-5) & (c < 1.0)
        back = (q == 0) & (c > 1.0 + 1e-12)
        q = np.where(drop, 0.0, np.where(back, 1e-3, q))
        q = q / q.sum(axis=1, keepdims=True)
        if it % 32 == 0:
            q = _newton_polish(negbd, src, q)
        logr = _safe_log(q)
    raise AssertionError("unreachable")


def _newton_polish(negbd: np.ndarray, src: np.ndarray, q: np.ndarray, steps: int = 8):
    r"""A few damped Newton steps on the output law, on its current support, per context.

    Blahut–Arimoto is the EM iteration for :math:`\max_{r \in \Delta} \varphi(r)`,
    :math:`\varphi(r) = \sum_x p(x) \log \sum_y r(y) A(x, y)` with
    :math:`A = e^{-\beta d}`: its optimum is the optimal output law, where
    :math:`c(y) = \partial\varphi / \partial r(y) = 1` on the support. EM is critically slow
    where :math:`\varphi` is nearly flat, near a linear piece of the curve or a change of
    support. On the support :math:`S`, in an orthonormal basis :math:`B` of
    :math:`\{\delta : 1^\top\delta = 0\}`, the step is
    :math:`\delta = B (-B^\top H B)^{+}_{\epsilon} B^\top \nabla\varphi` with
    :math:`H = -\sum_x p(x)\, a_x a_x^\top / Z(x)^2`, its eigenvalues floored at
    :math:`\epsilon = 10^{-12}` of the largest: along a flat direction :math:`\varphi` is
    linear, and the step runs to the boundary, where a letter leaves the support. Steps stop
    at the simplex's boundary and are halved until :math:`\varphi` does not decrease. Only
    speed depends on this: the caller certifies whatever law results.
    """
    out = q.copy()
    for u in range(q.shape[0]):
        r = q[u].copy()
        live = src[u] > 0
        # each row scaled by its largest entry (phi moves by a constant, the step not at
        # all): exp(-beta d) underflows to 0 for large slopes otherwise
        rows = negbd[u][live]
        p, a_all = src[u][live], np.exp(rows - rows.max(axis=1, keepdims=True))

        def phi(r_, p=p, a_all=a_all):
            z = a_all @ r_
            return -np.inf if np.any(z <= 0) else float(p @ np.log(z))

        f = phi(r)
        for _ in range(steps):
            support = np.flatnonzero(r > 1e-12)
            k = support.size
            if k < 2 or k > 256:
                break
            a = a_all[:, support]
            w = a / (a @ r[support])[:, None]
            basis = np.linalg.svd(np.eye(k) - 1.0 / k)[0][:, : k - 1]
            curv = basis.T @ ((w.T * p) @ w) @ basis  # -B^T H B, positive semidefinite
            lam, vec = np.linalg.eigh(curv)
            lam = np.maximum(lam, 1e-12 * max(float(lam.max()), 1e-300))
            delta = basis @ (vec @ ((vec.T @ (basis.T @ (p @ w))) / lam))
            shrinking = delta < 0
            to_edge = (
                float(np.min(r[support][shrinking] / -delta[shrinking]))
                if shrinking.any()
                else np.inf
            )
            alpha = min(1.0, to_edge)
            # a letter within 1e-10 of leaving still gets its step to the edge, where it
            # leaves the support (else a law with a stray 1e-11 never moves)
            while alpha > min(1e-10, 0.5 * to_edge):
                trial = r.copy()
                trial[support] = np.clip(r[support] + alpha * delta, 0.0, None)
                trial /= trial.sum()
                f_trial = phi(trial)
                if f_trial >= f:
                    break
                alpha /= 2
            else:
                break
            r, gain, f = trial, f_trial - f, f_trial
            if gain <= 1e-15 * max(abs(f), 1.0) and alpha < to_edge:
                break
        out[u] = r
    return out


def _safe_log(x: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return np.log(np.asarray(x, float))


def blahut_arimoto(
    source,
    distortion,
    beta: float,
    *,
    weights=None,
    mask=None,
    tol: float = 1e-10,
    max_iter: int = 100_000,
) -> BAResult:
    r"""Blahut–Arimoto at slope ``beta``, stopped when the certified gap is below ``tol`` bits.

    Parameters
    ----------
    source : :math:`p(x)` of shape ``(n_x,)`` or :math:`p(x \mid u)` of shape ``(n_u, n_x)``.
    distortion : :math:`d(x, y)` ``(n_x, n_y)`` or :math:`d(u, x, y)` ``(n_u, n_x, n_y)``;
        ``inf`` marks a forbidden pair.
    beta : slope :math:`\beta \ge 0` (nats per unit distortion); ``0`` with a ``mask``
        minimises :math:`I` over channels supported on the mask.
    weights : :math:`p(u)`, required with several contexts.
    mask : optional boolean array of allowed ``(x, y)`` pairs.

    Returns
    -------
    BAResult
        The test channel, its rate and distortion, and the certified line.

    Examples
    --------
    A fair bit at :math:`\beta = \ln 9` has :math:`D = 0.1` and
    :math:`R = 1 - h(0.1) \approx 0.531` bits:

    >>> res = blahut_arimoto([0.5, 0.5], 1 - np.eye(2), math.log(9.0))
    >>> round(res.distortion, 12), round(res.rate, 9)
    (0.1, 0.531004406)
    """
    prob = _without_dominated(_prepare(source, distortion, weights, mask))
    res = _ba(prob, float(beta), tol, max_iter)
    if res.gap > tol:
        raise RuntimeError(
            f"Blahut-Arimoto did not certify gap <= {tol} bits in {max_iter} iterations "
            f"(gap {res.gap:.3g})"
        )
    return _squeeze_ba(prob, res)


def _squeeze_ba(prob: _Problem, res: BAResult) -> BAResult:
    if not prob.squeeze:
        return res
    return BAResult(
        res.beta,
        res.kernel[0],
        res.output[0],
        res.rate,
        res.distortion,
        res.intercept,
        res.gap,
        res.iterations,
    )


def minimum_distortion_rate(
    source,
    distortion,
    *,
    weights=None,
    mask=None,
    tol: float = 1e-10,
    max_iter: int = 200_000,
    atol: float = 1e-12,
) -> RDResult:
    r""":math:`R(D_{\min})`: the least rate of a code of least distortion, certified.

    The minimum distortion is reached exactly by channels supported on the per-symbol argmins
    :math:`\{y : d(u,x,y) = \min_{y'} d(u,x,y')\}`, so :math:`R(D_{\min})` is
    :math:`\min I(X;Y\mid U)` over that support: Blahut–Arimoto at :math:`\beta = 0` with the
    support as mask (the :math:`\beta\to\infty` limit of the iteration).

    >>> res = minimum_distortion_rate([0.25, 0.25, 0.5], [[0, 1], [0, 1], [1, 0]])
    >>> round(res.value, 9)
    1.0
    """
    prob = _prepare(source, distortion, weights, mask)
    res = _min_distortion(prob, tol, max_iter, atol)
    return res


def _argmin_mask(prob: _Problem, atol: float) -> np.ndarray:
    per_x = np.where(prob.mask, prob.dist, np.inf).min(axis=2, keepdims=True)
    return prob.mask & (prob.dist <= per_x + atol * prob.scale)


def _min_distortion(prob: _Problem, tol: float, max_iter: int, atol: float) -> RDResult:
    sub = _Problem(prob.weights, prob.source, prob.dist, _argmin_mask(prob, atol), prob.squeeze)
    res = _ba(_without_dominated(sub), 0.0, tol, max_iter)
    if res.gap > tol:
        raise RuntimeError(f"R(D_min) not certified to {tol} bits (gap {res.gap:.3g})")
    lower = max(res.line_bits(0.0), 0.0)
    return RDResult(
        value=0.5 * (lower + res.rate),
        lower=lower,
        upper=res.rate,
        rate=res.rate,
        distortion=prob.distortion_of(res.kernel),
        kernel=prob.out(res.kernel),
        beta=math.inf,
        method="blahut-arimoto",
        iterations=res.iterations,
    )


def _certify(
    prob: _Problem,
    key: str,
    target: float,
    tol: float,
    max_iter: int,
    max_steps: int,
    use_chord: bool = True,
):
    r"""A safeguarded search on the slope with certified bounds at ``target``.

    ``key="distortion"``: bound :math:`R(D)` at ``D = target`` (bits); ``key="rate"``: bound
    :math:`D(R)` at ``R = target`` (bits). The two bracketing iterates ``lo`` (low slope: more
    distortion, less rate) and ``hi`` are time-shared into a feasible code meeting the target
    exactly (the upper bound); the lower bound is the better of their certified lines. The
    bounds are valid whether or not an inner iteration has converged, so inner solves are
    capped. Each step runs one slope from *both* bracketing output laws: on a linear piece of
    the curve (a slope with a whole face of optimal codes, where Blahut–Arimoto slows down
    critically) the two runs land on either side of the target at the same slope, and the
    time-sharing of the two is optimal.

    The slope tried is the chord's: :math:`\beta = \ln 2\,(R_{hi} - R_{lo}) / (D_{lo} -
    D_{hi})` for the two codes whose time-sharing gives the upper bound. Its certified line
    is parallel to that chord, so on a linear piece one step closes the gap, where halving
    the slope bracket would need about :math:`\log_2(1/\text{tol})` steps, each slowed down
    near the critical slope. A chord slope outside the bracket, or a second chord step that
    moves the same end of the bracket (regula falsi's stall on a strictly convex piece), is
    replaced by the bracket's geometric midpoint. ``use_chord=False`` bisects only: the
    callers fall back to it when the chord search does not certify (it can stall when every
    run lands on one side of a loosely solved end).
    """
    scale = prob.scale
    by_d = key == "distortion"

    def low_side(res: BAResult) -> bool:
        return res.distortion > target if by_d else res.rate < target

    def line(res: BAResult) -> float:
        if by_d:
            return res.line_bits(target)
        return (res.intercept - target * LN2) / res.beta if res.beta > 0 else -math.inf

    def upper_of(lo: BAResult, hi: BAResult):
        if by_d:
            span = lo.distortion - hi.distortion
            theta = 1.0 if span <= 0 else (lo.distortion - target) / span
        else:
            span = hi.rate - lo.rate
            theta = 1.0 if span <= 0 or hi.rate <= target else (target - lo.rate) / span
        theta = min(max(theta, 0.0), 1.0)
        mix = theta * hi.kernel + (1 - theta) * lo.kernel
        if by_d:
            return _cond_mi_nats(prob.weights, prob.source, mix) / LN2, mix
        return prob.distortion_of(mix), mix

    tol_inner = tol / 8 if by_d else tol / (8 * scale)
    step_iter = max_iter
    # Bracket: a slope on each side of the target.
    lo = hi = _ba(prob, 1.0 / scale, tol_inner, max_iter)
    while low_side(hi):
        if hi.beta > 1e9 / scale:
            raise RuntimeError(f"no slope reaches {key} {target}: too close to the curve's end")
        lo, hi = hi, _ba(prob, hi.beta * 4.0, tol_inner, max_iter, init=hi.output)
    while not low_side(lo):
        if lo.beta < 1e-9 / scale:
            raise RuntimeError(f"no slope reaches {key} {target}: too close to rate 0")
        lo, hi = _ba(prob, lo.beta / 4.0, tol_inner, max_iter, init=lo.output), lo

    def best_pair():
        return min(((*upper_of(l_, h_), l_, h_) for l_ in lows for h_ in highs), key=lambda t: t[0])

    def chord_slope(lo: BAResult, hi: BAResult) -> float:
        span = lo.distortion - hi.distortion
        return LN2 * (hi.rate - lo.rate) / span if span > 0 else math.nan

    beta_lo, beta_hi = lo.beta, hi.beta
    lows, highs = [lo], [hi]  # recent feasible codes on either side of the target
    lower = max(line(lo), line(hi), 0.0 if by_d else prob.d_min)
    iters = lo.iterations + hi.iterations
    upper, mix, best_lo, best_hi = best_pair()
    last_chord_moved = None  # which end the previous step moved, if it was a chord step
    force_midpoint = False
    for _ in range(max_steps):
        if upper - lower <= tol:
            return upper, lower, mix, math.sqrt(beta_lo * beta_hi), iters
        inner = max(tol_inner, (upper - lower) / (32 if by_d else 32 * scale))
        beta = math.nan if force_midpoint or not use_chord else chord_slope(best_lo, best_hi)
        chord = beta_lo < beta < beta_hi  # False for nan
        if not chord:
            beta = math.sqrt(beta_lo * beta_hi)
        cands = [_ba(prob, beta, inner, step_iter, init=r.output) for r in (lows[-1], highs[-1])]
        iters += sum(c.iterations for c in cands)
        while True:
            lower = max(lower, *(line(c) for c in cands))
            for c in cands:
                (lows if low_side(c) else highs).append(c)
            del lows[:-4], highs[:-4]
            upper, mix, best_lo, best_hi = best_pair()
            agree = low_side(cands[0]) == low_side(cands[1])
            # Two loosely converged runs that land on opposite sides may both still be short
            # of the optimum, and a wrong side leaves the bracket without the target's slope.
            # At a midpoint, tighten them until they agree, unless their lines already close
            # the gap (on a linear piece they disagree down to tol_inner). At a chord slope
            # the disagreement is expected near a linear piece, and tightening there is the
            # critically slow drift across the face: leave the bracket alone instead, and let
            # the next chord come from the codes just found.
            if agree or chord or upper - lower <= tol or inner <= tol_inner:
                break
            inner = max(tol_inner, inner / 32)
            cands = [_ba(prob, beta, inner, step_iter, init=c.output) for c in cands]
            iters += sum(c.iterations for c in cands)
        if chord and not agree:
            last_chord_moved = None
            continue
        # The slope's side is decided by the better-converged of the two runs.
        moved = "lo" if low_side(min(cands, key=lambda r: r.gap)) else "hi"
        if moved == "lo":
            beta_lo = beta
        else:
            beta_hi = beta
        # regula falsi stalls when one end never moves: after two such chord steps, bisect
        force_midpoint = chord and moved == last_chord_moved
        last_chord_moved = moved if chord else None
    raise RuntimeError(
        f"{key} target {target} not certified to {tol} in {max_steps} bisection steps "
        f"(gap {upper - lower:.3g})"
    )


def _certify_or_bisect(prob: _Problem, key: str, target: float, tol, max_iter, max_steps):
    """:func:`_certify` with chord steps; if that does not certify, bisection only."""
    try:
        return _certify(prob, key, target, tol, max_iter, max_steps)
    except RuntimeError:
        return _certify(prob, key, target, tol, max_iter, max_steps, use_chord=False)


def rate_distortion(
    source,
    distortion,
    D: float,
    *,
    weights=None,
    mask=None,
    tol: float = 1e-10,
    max_iter: int = 100_000,
    max_steps: int = 200,
) -> RDResult:
    r"""Certified :math:`R(D)` in bits by Blahut–Arimoto, to ``upper - lower <= tol``.

    The code returned (``kernel``) has distortion exactly ``D`` (or the rate-0 code when
    :math:`D \ge D_{\max}`) and rate ``upper``.

    Examples
    --------
    Binary source :math:`p = 0.3`, Hamming distortion: :math:`R(0.1) = h(0.3) - h(0.1)`.

    >>> from theory.rate_distortion.closed_forms import binary_hamming_rate
    >>> res = rate_distortion([0.3, 0.7], 1 - np.eye(2), 0.1)
    >>> abs(res.value - binary_hamming_rate(0.3, 0.1)) < 1e-10
    True
    """
    prob = _without_dominated(_prepare(source, distortion, weights, mask))
    D = float(D)
    d_min, d_max = prob.d_min, prob.d_max
    if D < d_min - 1e-12 * prob.scale:
        raise ValueError(f"distortion {D} is below the minimum achievable {d_min}")
    if D >= d_max:
        k = prob.zero_rate_kernel()
        return RDResult(
            0.0, 0.0, 0.0, 0.0, prob.distortion_of(k), prob.out(k), 0.0, "blahut-arimoto"
        )
    if D <= d_min + 1e-14 * prob.scale:
        return _min_distortion(prob, tol, 4 * max_iter, 1e-12)
    upper, lower, mix, beta, iters = _certify_or_bisect(
        prob, "distortion", D, tol, max_iter, max_steps
    )
    return RDResult(
        0.5 * (upper + lower),
        lower,
        upper,
        upper,
        prob.distortion_of(mix),
        prob.out(mix),
        beta,
        "blahut-arimoto",
        iters,
    )


def distortion_rate(
    source,
    distortion,
    R: float,
    *,
    weights=None,
    mask=None,
    tol: float = 1e-10,
    max_iter: int = 100_000,
    max_steps: int = 200,
) -> RDResult:
    r"""Certified :math:`D(R)` by Blahut–Arimoto, to ``upper - lower <= tol``.

    ``R`` is in bits. The returned ``kernel`` has rate at most ``R`` and distortion ``upper``.
    The lower bound is :math:`\max_\beta (a_\beta - R\ln 2)/\beta` over the bracketing slopes.

    Examples
    --------
    Uniform ternary source, Hamming distortion, one bit: :math:`\log_2 3 - h(D) - D = 1`.

    >>> from theory.rate_distortion.closed_forms import uniform_hamming_rate
    >>> res = distortion_rate(np.ones(3) / 3, 1 - np.eye(3), 1.0)
    >>> abs(uniform_hamming_rate(3, res.value) - 1.0) < 1e-9
    True
    """
    prob = _without_dominated(_prepare(source, distortion, weights, mask))
    R = float(R)
    if R < 0 or not np.isfinite(R):
        raise ValueError(f"rate must be finite and >= 0, got {R}")
    if R == 0:
        k = prob.zero_rate_kernel()
        dk = prob.distortion_of(k)
        return RDResult(dk, dk, dk, 0.0, dk, prob.out(k), 0.0, "blahut-arimoto")
    top = _min_distortion(prob, tol / 8, 4 * max_iter, 1e-12)
    d_min = prob.d_min
    if R >= top.upper:
        return RDResult(
            d_min,
            d_min,
            top.distortion,
            top.rate,
            top.distortion,
            top.kernel,
            math.inf,
            "blahut-arimoto",
            top.iterations,
        )
    upper, lower, mix, beta, iters = _certify_or_bisect(prob, "rate", R, tol, max_iter, max_steps)
    return RDResult(
        0.5 * (upper + lower),
        lower,
        upper,
        _cond_mi_nats(prob.weights, prob.source, mix) / LN2,
        upper,
        prob.out(mix),
        beta,
        "blahut-arimoto",
        iters,
    )
