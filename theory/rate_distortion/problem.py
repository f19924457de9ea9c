r"""The rate–distortion problem: its data, normalised once, and the rate it measures.

A problem is a source :math:`p(x \mid u)` in each context :math:`u` (weight :math:`p(u)`,
known to both ends), a distortion :math:`d(u, x, y)` with ``inf`` (or a ``mask``) marking
forbidden pairs, and the rate :math:`I(X; Y \mid U) = \sum_u p(u)\, I(X; Y \mid U = u)` of a
test channel :math:`Q(y \mid u, x)`. :func:`_prepare` checks and normalises the caller's arrays
(a context-free problem becomes one context; contexts of probability 0 are dropped) into a
:class:`_Problem`, whose properties give the curve's ends: :math:`D_{\min}` (every state sent
to an allowed letter of least distortion) and :math:`D_{\max}` (the best zero-rate code, one
letter per context). :func:`_without_dominated` masks letters that can never help. Both
solvers (:mod:`.blahut`, :mod:`.clarabel`) start here and return an :class:`RDResult`.
Rates are in bits in the public API, nats inside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

LN2 = math.log(2.0)

__all__ = ["LN2", "RDResult", "conditional_mutual_information_bits"]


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


@dataclass(frozen=True)
class RDResult:
    r"""A certified point of the rate–distortion curve.

    Attributes
    ----------
    value : the certified quantity (:math:`R(D)` in bits, or :math:`D(R)`); the midpoint of
        ``[lower, upper]`` for Blahut–Arimoto, the solver objective moved into
        ``[lower, upper]`` for Clarabel.
    lower, upper : certified bounds (for Clarabel, from its own code and multiplier; see
        :mod:`.clarabel`).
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
