r"""Rate–distortion and information-constrained decisions, solved two independent ways.

Everything here is one convex program in two guises,

.. math::

    R(D) = \min_{Q(y\mid u,x)} I(X; Y \mid U)
           \quad\text{s.t.}\quad \mathbb{E}\,d(U, X, Y) \le D,
    \qquad
    D(R) = \min_{Q} \mathbb{E}\,d \quad\text{s.t.}\quad I(X; Y \mid U) \le R,

where the context :math:`U` is known to both ends (common randomness / public history) and
:math:`I(X; Y \mid U) = \sum_u p(u)\, I(X; Y \mid U = u)`. A context-free problem is the case
of one context. Rates are in **bits** throughout the public API.

Method 1 — Blahut–Arimoto (:func:`blahut_arimoto`). For a slope :math:`\beta \ge 0` and an
output law :math:`r_u`, the test channel :math:`Q(y\mid u,x) \propto r_u(y) e^{-\beta d(u,x,y)}`
and the certified line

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

Method 2 — the same programs in cvxpy (:func:`rate_distortion_cvxpy`,
:func:`distortion_rate_cvxpy`): the joint :math:`P(x,y\mid u)` is the variable, the rate is
:math:`\sum_{x,y} \mathrm{rel\_entr}(P_{xy}, p_x q_y)` with :math:`q = \sum_x P` affine (jointly
convex: exponential cone), solved by Clarabel. Clarabel's default tolerances leave errors of
order :math:`10^{-8}` on these problems, which is not enough to match closed forms to
:math:`10^{-8}`; :data:`CLARABEL_SETTINGS` tightens the gap and feasibility tolerances to
:math:`10^{-12}` (measured: errors :math:`\sim 10^{-13}` on the Hamming closed forms). When
Clarabel reports those as not quite reached (``optimal_inaccurate``, seen on programs whose
optimum sits on the cone boundary) the solve is repeated with each later entry of
:data:`CLARABEL_TIERS` in turn (on some programs with an output letter nearly unused the
primal residual stalls near ``1.6e-10`` unless the static regularisation is made smaller); any
other status raises. Each tier is a fresh Clarabel solve (cvxpy's warm start would carry the
last tier's settings and state into the next).

Clarabel's answers are certified too, from its own primal and dual, so neither method is taken
on trust: its code bounds the value from above (time-shared with a least-distortion or a
zero-rate code where it overshoots the budget by the solver's tolerance), and the certified
line above bounds it from below, at the slope of Clarabel's multiplier (refined by maximising
the bound within a factor e of it) and at Clarabel's output law after Newton steps on the dual
(:func:`_line_intercept`; the line is first-order sensitive to the law, which Clarabel gives to
about 1e-8). The objective is moved into that bracket. If every tier ends inaccurate, the solve
with the tightest certificate is kept when its gap is at most :data:`CLARABEL_INACCURATE_GAP`;
otherwise the solve raises. ``extras`` names the settings and the status. On 3,000 draws of up
to 5×5 (``benchmarks/survey_clarabel.py``, ``results/benchmarks/clarabel_survey.txt``), 21% of
the R(D) and 36% of the D(R) programs needed a fallback, 2 reached the last tier, none ended
inaccurate at every tier, and the widest certificate was 8.1e-9 bits. A draw of ``.ci/run``'s
property did end inaccurate at every tier; it is kept on a certificate of 6e-11 bits (the tests
pin it). Forbidden pairs are left out of the variables altogether.

Blahut–Arimoto is the EM iteration of the dual (see :func:`_newton_polish`) and slows down
critically where the curve changes character: on a linear piece (a slope with a whole face of
optimal codes), where an output letter enters or leaves the support, and where a dominated
letter nearly equals the letter that dominates it. Three measures keep it fast, none of which
touches the bounds, which are valid for any iterate: dominated letters are masked first
(:func:`_without_dominated`, exact); the slope search tries the chord's slope, which certifies
a linear piece in one step (:func:`_certify`); and the inner loop takes Newton steps on the
output law every 32 iterations, with an active set for letters that leave or re-enter the
support. On the T1 family below its zero-loss rate, where :math:`V^*(R)` is linear, a tolerance
of 1e-10 takes seconds (before these measures: 30–43 s at 1e-6; at 1e-8 one solve had not
finished after 227 s).

The decision problem (:class:`DecisionProblem`): a sender sees :math:`(u, x)`, the receiver sees
:math:`(u, y)` and the message and picks :math:`a`; value :math:`v(u,x,y,a)`. Maximising
expected value subject to :math:`I(X; M\mid U) \le R` is exactly :math:`D(R)` with
reproduction alphabet the receiver's decision rules :math:`f: \mathcal Y \to \mathcal A` and
:math:`d = -v'(u,x,f) = -\sum_y p(y\mid u,x)\, v(u,x,y,f(y))`: any code's receiver reply is a
function of the message, so recommending the rule itself loses no value and, by data
processing, costs no more information. The message alphabet is not bounded here (this is the
information-constrained relaxation); the solution's support is reported.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

LN2 = math.log(2.0)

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
    "CLARABEL_SETTINGS",
    "CLARABEL_TIERS",
    "CLARABEL_INACCURATE_GAP",
    "BAResult",
    "RDResult",
    "DecisionProblem",
    "DecisionSolution",
    "blahut_arimoto",
    "rate_distortion",
    "distortion_rate",
    "minimum_distortion_rate",
    "rate_distortion_cvxpy",
    "distortion_rate_cvxpy",
    "minimum_distortion_rate_cvxpy",
    "binary_hamming_rate",
    "uniform_hamming_rate",
    "hamming_distortion",
    "conditional_mutual_information_bits",
    "optimal_value",
    "value_curve",
    "zero_loss_rate",
]


# --------------------------------------------------------------------------------------------
# information helpers: a vectorised I(X; Y | U) for the Blahut-Arimoto inner loop, kept
# here for speed and checked against theory.info in tests/theory/test_rate_distortion.py
# --------------------------------------------------------------------------------------------


def _xlogy(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``x * log(y)`` with the convention ``0 log 0 = 0``."""
    out = np.zeros(np.broadcast(x, y).shape)
    pos = np.broadcast_to(x > 0, out.shape)
    xb = np.broadcast_to(x, out.shape)
    yb = np.broadcast_to(y, out.shape)
    out[pos] = xb[pos] * np.log(yb[pos])
    return out


def _cond_mi_nats(weights: np.ndarray, source: np.ndarray, kernel: np.ndarray) -> float:
    """:math:`\\sum_u w_u I(X; Y\\mid U=u)` in nats for ``source[u,x]``, ``kernel[u,x,y]``."""
    joint = source[:, :, None] * kernel
    out = joint.sum(axis=1)
    ratio = np.where(joint > 0, kernel / np.where(out[:, None, :] > 0, out[:, None, :], 1.0), 1.0)
    per_u = _xlogy(joint, ratio).sum(axis=(1, 2))
    return float(max(np.dot(weights, per_u), 0.0))


def conditional_mutual_information_bits(
    weights: np.ndarray, source: np.ndarray, kernel: np.ndarray
) -> float:
    r""":math:`I(X; Y \mid U)` in bits, for ``weights`` :math:`p(u)`, ``source`` :math:`p(x\mid u)`
    and ``kernel`` :math:`Q(y \mid u, x)`.

    >>> w = np.array([1.0]); p = np.array([[0.5, 0.5]]); q = np.eye(2)[None]
    >>> conditional_mutual_information_bits(w, p, q)
    1.0
    """
    return (
        _cond_mi_nats(
            np.asarray(weights, float), np.asarray(source, float), np.asarray(kernel, float)
        )
        / LN2
    )


# --------------------------------------------------------------------------------------------
# problem normalisation
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Problem:
    weights: np.ndarray  # (n_u,)
    source: np.ndarray  # (n_u, n_x), rows sum to 1
    dist: np.ndarray  # (n_u, n_x, n_y), finite, 0 where masked
    mask: np.ndarray  # (n_u, n_x, n_y) bool: allowed entries
    squeeze: bool  # the caller gave a context-free problem

    @property
    def d_min(self) -> float:
        per_x = np.where(self.mask, self.dist, np.inf).min(axis=2)
        return float(np.dot(self.weights, (self.source * per_x).sum(axis=1)))

    @property
    def d_max(self) -> float:
        """The least distortion of a zero-rate code (one output per context)."""
        ok = np.all(self.mask | (self.source[:, :, None] == 0), axis=1)  # (u, y) usable alone
        avg = np.einsum("ux,uxy->uy", self.source, self.dist)
        avg = np.where(ok, avg, np.inf)
        return float(np.dot(self.weights, avg.min(axis=1)))

    @property
    def scale(self) -> float:
        span = self.d_max - self.d_min
        if not np.isfinite(span) or span <= 0:
            return 1.0
        return span

    def out(self, kernel: np.ndarray) -> np.ndarray:
        return kernel[0] if self.squeeze else kernel

    def distortion_of(self, kernel: np.ndarray) -> float:
        return float(
            np.dot(self.weights, np.einsum("ux,uxy,uxy->u", self.source, kernel, self.dist))
        )

    def least_distortion_kernel(self) -> np.ndarray:
        """A deterministic code sending each (u, x) to an allowed letter of least distortion
        (distortion :attr:`d_min`)."""
        best = np.where(self.mask, self.dist, np.inf).argmin(axis=2)
        kernel = np.zeros_like(self.dist)
        np.put_along_axis(kernel, best[:, :, None], 1.0, axis=2)
        return kernel

    def zero_rate_kernel(self) -> np.ndarray:
        ok = np.all(self.mask | (self.source[:, :, None] == 0), axis=1)
        avg = np.where(ok, np.einsum("ux,uxy->uy", self.source, self.dist), np.inf)
        best = avg.argmin(axis=1)
        kernel = np.zeros_like(self.dist)
        kernel[np.arange(len(best)), :, best] = 1.0
        return kernel


def _prepare(source, distortion, weights=None, mask=None) -> _Problem:
    src = np.asarray(source, dtype=float)
    dist = np.asarray(distortion, dtype=float)
    squeeze = src.ndim == 1
    if squeeze:
        if dist.ndim != 2:
            raise ValueError(f"a 1-D source needs a 2-D distortion matrix, got shape {dist.shape}")
        src, dist = src[None], dist[None]
        if mask is not None:
            mask = np.asarray(mask, bool)[None]
    if src.ndim != 2 or dist.ndim != 3 or dist.shape[:2] != src.shape:
        raise ValueError(
            f"source must be (n_u, n_x) and distortion (n_u, n_x, n_y); got {src.shape}, "
            f"{dist.shape}"
        )
    if dist.shape[2] < 1:
        raise ValueError("the reproduction alphabet is empty")
    if np.any(src < 0) or not np.allclose(src.sum(axis=1), 1.0, atol=1e-9):
        raise ValueError("each source row must be a probability vector (nonnegative, sum 1)")
    n_u = src.shape[0]
    if weights is None:
        if n_u != 1:
            raise ValueError("a problem with several contexts needs weights p(u)")
        w = np.ones(1)
    else:
        w = np.asarray(weights, dtype=float).reshape(-1)
        if w.shape != (n_u,) or np.any(w < 0) or not np.isclose(w.sum(), 1.0, atol=1e-9):
            raise ValueError(f"weights must be a probability vector of length {n_u}")
    m = np.isfinite(dist) if mask is None else (np.asarray(mask, bool) & np.isfinite(dist))
    if m.shape != dist.shape:
        raise ValueError(f"mask shape {m.shape} differs from distortion shape {dist.shape}")
    if np.isnan(dist).any():
        raise ValueError("distortion contains NaN")
    if np.any(dist == -np.inf):
        raise ValueError("distortion contains -inf")
    live = src > 0
    if np.any(live & ~m.any(axis=2)):
        raise ValueError("some source symbol of positive probability has no allowed output")
    keep = w > 0
    return (
        _Problem(
            weights=w[keep] / w[keep].sum(),
            source=src[keep] / src[keep].sum(axis=1, keepdims=True),
            dist=np.where(m, dist, 0.0)[keep],
            mask=m[keep],
            squeeze=squeeze,
        )
        if not keep.all()
        else _Problem(w, src, np.where(m, dist, 0.0), m, squeeze)
    )


def _without_dominated(prob: _Problem) -> _Problem:
    r"""The same problem with every dominated output letter masked out, per context.

    Letter :math:`y'` is dominated in context :math:`u` by :math:`y` when
    :math:`d(u,x,y) \le d(u,x,y')` for every :math:`x` of positive probability (forbidden
    pairs count as :math:`+\infty`), strictly somewhere or with :math:`y` the lower index of
    two equal columns. Sending :math:`y` wherever a code sends :math:`y'` costs no distortion
    and, by data processing, no rate, so :math:`R(D)` and :math:`D(R)` are unchanged. The
    certified lines stay valid for the full alphabet: with :math:`y'` carrying no output mass
    the partition functions :math:`Z(x)` are the same, and
    :math:`c(y') = \sum_x p(x) e^{-\beta d(x,y')}/Z(x) \le c(y)`, so the maximum of
    :math:`c` is taken on a kept letter.

    Why: Blahut–Arimoto moves mass off a nearly equal dominated letter at a per-iteration
    ratio close to 1 (about :math:`1 - 10^{-6}` for columns differing by 0.002 in one row),
    which stalls the certificate for millions of iterations.
    """
    live = prob.source > 0
    d = np.where(prob.mask & live[:, :, None], prob.dist, np.inf)
    d = np.where(live[:, :, None], d, 0.0)  # rows of probability 0 never decide
    # no_worse[u, y, z]: y is at most z on every live row of context u
    no_worse = np.all(d[:, :, :, None] <= d[:, :, None, :], axis=1)
    equal = no_worse & np.swapaxes(no_worse, 1, 2)
    n_y = d.shape[2]
    lower_index = np.arange(n_y)[:, None] < np.arange(n_y)[None, :]
    beats = no_worse & (~equal | lower_index[None])
    dominated = beats.any(axis=1)  # (u, z): some letter beats z
    if not dominated.any():
        return prob
    mask = prob.mask & ~dominated[:, None, :]
    return _Problem(prob.weights, prob.source, np.where(mask, prob.dist, 0.0), mask, prob.squeeze)


# --------------------------------------------------------------------------------------------
# Blahut–Arimoto
# --------------------------------------------------------------------------------------------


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


@dataclass(frozen=True)
class RDResult:
    r"""A certified point of the rate–distortion curve.

    Attributes
    ----------
    value : the certified quantity (:math:`R(D)` in bits, or :math:`D(R)`); the midpoint of
        ``[lower, upper]`` for Blahut–Arimoto, the solver objective moved into
        ``[lower, upper]`` for Clarabel.
    lower, upper : certified bounds (for Clarabel, from its own code and multiplier; see the
        module docstring).
    rate : rate of ``kernel`` in bits. distortion : distortion of ``kernel``.
    kernel : a feasible code attaining ``upper`` (for :math:`R(D)`) or ``upper`` (for
        :math:`D(R)`): its distortion is ``<= D`` (resp. rate ``<= R``).
    beta : the slope (nats per unit distortion) at the solution (for Clarabel, the slope of
        the certified line); ``inf`` at minimum distortion.
    method : ``"blahut-arimoto"`` or ``"clarabel"``.
    extras : for Clarabel, ``settings`` (the entry of :data:`CLARABEL_TIERS` that answered)
        and ``status`` (``"optimal"``, or ``"optimal_inaccurate"`` for an answer kept on its
        certificate).
    """

    value: float
    lower: float
    upper: float
    rate: float
    distortion: float
    kernel: np.ndarray
    beta: float
    method: str
    iterations: int = 0
    extras: dict = field(default_factory=dict)

    @property
    def gap(self) -> float:
        return self.upper - self.lower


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


# --------------------------------------------------------------------------------------------
# cvxpy / Clarabel
# --------------------------------------------------------------------------------------------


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
    (module docstring), at an output law :math:`r` near ``law`` (Clarabel's, per context).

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


# --------------------------------------------------------------------------------------------
# closed forms
# --------------------------------------------------------------------------------------------


def _h2(t: float) -> float:
    if t <= 0 or t >= 1:
        return 0.0
    return -(t * math.log2(t) + (1 - t) * math.log2(1 - t))


def binary_hamming_rate(p: float, D: float) -> float:
    r""":math:`R(D) = h(p) - h(D)` for :math:`D < \min(p, 1-p)`, else 0 (bits).

    >>> binary_hamming_rate(0.5, 0.0)
    1.0
    """
    if not 0 <= p <= 1 or D < 0:
        raise ValueError(f"need 0 <= p <= 1 and D >= 0, got p={p}, D={D}")
    return max(_h2(p) - _h2(D), 0.0) if D < min(p, 1 - p) else 0.0


def uniform_hamming_rate(k: int, D: float) -> float:
    r""":math:`R(D) = \log_2 k - h(D) - D\log_2(k-1)` for :math:`D < 1 - 1/k`, else 0.

    >>> uniform_hamming_rate(4, 0.0)
    2.0
    """
    if k < 2 or D < 0:
        raise ValueError(f"need k >= 2 and D >= 0, got k={k}, D={D}")
    if D >= 1 - 1 / k:
        return 0.0
    return math.log2(k) - _h2(D) - D * math.log2(k - 1)


def hamming_distortion(n: int) -> np.ndarray:
    """The ``n x n`` Hamming distortion ``1 - I``.

    >>> hamming_distortion(2).tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """
    return 1.0 - np.eye(n)


# --------------------------------------------------------------------------------------------
# the information-constrained decision problem
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DecisionProblem:
    r"""One sender-to-receiver decision with a rate-limited message.

    Attributes
    ----------
    prior : :math:`p(u, x)`, shape ``(n_u, n_x)``: context (common) and sender-private state.
    value : :math:`v(u, x, y, a)`, shape ``(n_u, n_x, n_y, n_a)``.
    likelihood : :math:`p(y \mid u, x)`, shape ``(n_u, n_x, n_y)``: the receiver's private
        observation (``n_y = 1`` when it has none).
    """

    prior: np.ndarray
    value: np.ndarray
    likelihood: np.ndarray

    def __post_init__(self) -> None:
        prior = np.array(self.prior, dtype=float)
        value = np.array(self.value, dtype=float)
        lik = np.array(self.likelihood, dtype=float)
        if prior.ndim != 2:
            raise ValueError(f"prior must be p(u, x) of shape (n_u, n_x), got {prior.shape}")
        if np.any(prior < 0) or not np.isclose(prior.sum(), 1.0, atol=1e-9):
            raise ValueError("prior must be a joint probability table (nonnegative, sum 1)")
        n_u, n_x = prior.shape
        if lik.ndim != 3 or lik.shape[:2] != (n_u, n_x):
            raise ValueError(f"likelihood must have shape ({n_u}, {n_x}, n_y), got {lik.shape}")
        if np.any(lik < 0) or not np.allclose(lik.sum(axis=2), 1.0, atol=1e-9):
            raise ValueError("each likelihood row p(y | u, x) must sum to 1")
        if value.ndim != 4 or value.shape[:3] != lik.shape or value.shape[3] < 1:
            raise ValueError(f"value must have shape {lik.shape + ('n_a',)}, got {value.shape}")
        if not np.all(np.isfinite(value)):
            raise ValueError("values must be finite")
        for name, arr in (("prior", prior), ("value", value), ("likelihood", lik)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @classmethod
    def simple(cls, prior, value) -> DecisionProblem:
        """No context and no receiver observation: ``prior[x]``, ``value[x, a]``."""
        prior = np.asarray(prior, float)
        value = np.asarray(value, float)
        if prior.ndim != 1 or value.ndim != 2 or value.shape[0] != prior.shape[0]:
            raise ValueError(
                f"need prior (n_x,) and value (n_x, n_a); got {prior.shape}, {value.shape}"
            )
        return cls(prior[None], value[None, :, None, :], np.ones((1, prior.size, 1)))

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return self.value.shape  # type: ignore[return-value]

    @property
    def context_weights(self) -> np.ndarray:
        return self.prior.sum(axis=1)

    @property
    def conditional_prior(self) -> np.ndarray:
        """:math:`p(x \\mid u)` (uniform in a context of probability 0)."""
        w = self.context_weights[:, None]
        return np.where(w > 0, self.prior / np.where(w > 0, w, 1.0), 1.0 / self.prior.shape[1])

    def policies(self) -> np.ndarray:
        """All receiver decision rules ``f[k, y]`` (action index per observation)."""
        n_y, n_a = self.shape[2], self.shape[3]
        return np.array(list(itertools.product(range(n_a), repeat=n_y)), dtype=int)

    def policy_values(self) -> np.ndarray:
        r""":math:`v'(u, x, f) = \sum_y p(y\mid u,x)\, v(u,x,y,f(y))`, shape ``(n_u, n_x, n_f)``."""
        f = self.policies()
        n_y = self.shape[2]
        picked = self.value[:, :, np.arange(n_y)[None, :], f]  # (u, x, n_f, n_y)
        return np.einsum("uxy,uxfy->uxf", self.likelihood, picked)

    def envelope_value(self) -> float:
        """Value with the receiver told everything the sender knows (no rate limit)."""
        return float((self.prior * self.policy_values().max(axis=2)).sum())

    def silent_value(self) -> float:
        """Value with no message: the receiver's best rule given the context alone."""
        vp = self.policy_values()
        return float(np.einsum("ux,uxf->uf", self.prior, vp).max(axis=1).sum())

    def code_value(self, kernel) -> float:
        r"""Value of a code :math:`\mu(m \mid u, x)` with the receiver best-responding.

        :math:`\sum_{u,m}\max_f \sum_x p(u,x)\,\mu(m\mid u,x)\,v'(u,x,f)`.
        """
        mu = self._kernel(kernel)
        score = np.einsum("ux,uxm,uxf->umf", self.prior, mu, self.policy_values())
        return float(score.max(axis=2).sum())

    def information_cost(self, kernel) -> float:
        """:math:`I(X; M \\mid U)` of a code, in bits."""
        return conditional_mutual_information_bits(
            self.context_weights, self.conditional_prior, self._kernel(kernel)
        )

    def _kernel(self, kernel) -> np.ndarray:
        mu = np.asarray(kernel, float)
        if mu.ndim == 2 and self.shape[0] == 1:
            mu = mu[None]
        if mu.ndim != 3 or mu.shape[:2] != self.prior.shape:
            raise ValueError(
                f"a code must have shape {self.prior.shape + ('n_m',)}, got {mu.shape}"
            )
        if np.any(mu < -1e-12) or not np.allclose(mu.sum(axis=2), 1.0, atol=1e-9):
            raise ValueError("each code row mu(. | u, x) must be a probability vector")
        return mu

    def rd_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(weights p(u), source p(x|u), distortion -v'(u,x,f))`` of the equivalent D(R)."""
        return self.context_weights, self.conditional_prior, -self.policy_values()


@dataclass(frozen=True)
class DecisionSolution:
    r"""The optimum of the information-constrained decision problem at one rate.

    Attributes
    ----------
    rate : the budget :math:`R` (bits).
    value : the value of ``kernel`` (a feasible code: a certified lower bound on :math:`V^*(R)`).
    upper : a certified upper bound on :math:`V^*(R)`, from either method's certificate.
    kernel : the optimal code over receiver decision rules, shape ``(n_u, n_x, n_f)``.
    multiplier : :math:`\lambda^* = \partial V^*/\partial R` at the solution, value per bit;
        0 when the rate does not bind.
    cost : :math:`I(X; M\mid U)` of ``kernel`` in bits.
    method : ``"blahut-arimoto"`` or ``"clarabel"``.
    """

    rate: float
    value: float
    upper: float
    kernel: np.ndarray
    multiplier: float
    cost: float
    method: str

    @property
    def gap(self) -> float:
        return self.upper - self.value


def optimal_value(
    problem: DecisionProblem, rate: float, *, method: str = "blahut-arimoto", tol: float = 1e-10
) -> DecisionSolution:
    r"""Maximise expected value subject to :math:`I(X; M \mid U) \le R` (``rate`` in bits).

    Solved as :math:`V^*(R) = -D(R)` for the distortion :math:`-v'` over decision rules
    (see the module docstring), by Blahut–Arimoto or Clarabel (each with a certified bracket).

    >>> prob = DecisionProblem.simple([0.5, 0.5], [[1.0, 0.0], [0.0, 1.0]])
    >>> sol = optimal_value(prob, 1.0)
    >>> round(sol.value, 9), round(prob.silent_value(), 9)
    (1.0, 0.5)
    """
    w, src, dist = problem.rd_form()
    if method == "blahut-arimoto":
        res = distortion_rate(src, dist, rate, weights=w, tol=tol)
    elif method == "clarabel":
        res = distortion_rate_cvxpy(src, dist, rate, weights=w)
    else:
        raise ValueError(f"unknown method {method!r}: use 'blahut-arimoto' or 'clarabel'")
    kern = res.kernel if res.kernel.ndim == 3 else res.kernel[None]
    kern = _full_contexts(problem, kern)
    if np.isinf(res.beta):
        mult = 0.0
    else:
        mult = LN2 / res.beta if res.beta > 0 else math.inf
    value = problem.code_value(kern)
    upper = -res.lower
    return DecisionSolution(
        float(rate),
        value,
        max(upper, value),
        kern,
        mult,
        problem.information_cost(kern),
        res.method,
    )


def _full_contexts(problem: DecisionProblem, kern: np.ndarray) -> np.ndarray:
    """Re-insert contexts of probability zero (dropped by the solvers) with a constant code."""
    live = problem.context_weights > 0
    if live.all():
        return kern
    full = np.zeros((problem.shape[0], problem.shape[1], kern.shape[2]))
    full[:, :, 0] = 1.0
    full[live] = kern
    return full


def zero_loss_rate(
    problem: DecisionProblem, *, method: str = "blahut-arimoto", tol: float = 1e-10
) -> RDResult:
    r"""The zero-loss rate :math:`R_0 = \inf\{R : \delta^*(R) = 0\}` in bits, with its code.

    :math:`\delta^*(R) = V_{\mathrm{env}} - V^*(R)` vanishes exactly when the code sends, for
    every state, a decision rule that is optimal for that state, so :math:`R_0` is the least
    :math:`I(X; F\mid U)` over kernels supported on the per-state optimal rules, i.e.
    :math:`R(D_{\min})` of :meth:`DecisionProblem.rd_form`.

    >>> prob = DecisionProblem.simple([0.25, 0.25, 0.5], [[1, 0], [1, 0], [0, 1]])
    >>> round(zero_loss_rate(prob).value, 9)
    1.0
    """
    w, src, dist = problem.rd_form()
    if method == "blahut-arimoto":
        return minimum_distortion_rate(src, dist, weights=w, tol=tol)
    if method == "clarabel":
        return minimum_distortion_rate_cvxpy(src, dist, weights=w)
    raise ValueError(f"unknown method {method!r}: use 'blahut-arimoto' or 'clarabel'")


def value_curve(
    problem: DecisionProblem, rates, *, method: str = "blahut-arimoto", tol: float = 1e-10
) -> dict[str, np.ndarray]:
    r"""The value curve: :math:`V^*(R)`, the loss :math:`\delta^*(R) = V_{\mathrm{env}} - V^*(R)`
    and the multiplier :math:`\lambda^*(R)` on a grid of rates (bits).

    Returns a dict of arrays ``rate``, ``value``, ``upper``, ``loss``, ``multiplier``.
    """
    rates = np.asarray(rates, dtype=float).reshape(-1)
    env = problem.envelope_value()
    sols = [optimal_value(problem, r, method=method, tol=tol) for r in rates]
    value = np.array([s.value for s in sols])
    return {
        "rate": rates,
        "value": value,
        "upper": np.array([s.upper for s in sols]),
        "loss": np.maximum(env - value, 0.0),
        "multiplier": np.array([s.multiplier for s in sols]),
    }
