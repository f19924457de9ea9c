r"""The information-constrained decision problem, solved as a distortion–rate problem.

A sender sees :math:`(u, x)`, the receiver sees :math:`(u, y)` and the message and picks
:math:`a`; value :math:`v(u,x,y,a)` (:class:`DecisionProblem`). Maximising expected value
subject to :math:`I(X; M\mid U) \le R` is exactly :math:`D(R)` with reproduction alphabet the
receiver's decision rules :math:`f: \mathcal Y \to \mathcal A` and
:math:`d = -v'(u,x,f) = -\sum_y p(y\mid u,x)\, v(u,x,y,f(y))`: any code's receiver reply is a
function of the message, so recommending the rule itself loses no value and, by data
processing, costs no more information. The message alphabet is not bounded here (this is the
information-constrained relaxation); the solution's support is reported.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from theory.rate_distortion.blahut import distortion_rate, minimum_distortion_rate
from theory.rate_distortion.clarabel import distortion_rate_cvxpy, minimum_distortion_rate_cvxpy
from theory.rate_distortion.problem import LN2, RDResult, conditional_mutual_information_bits

__all__ = ["DecisionProblem", "DecisionSolution", "optimal_value", "value_curve", "zero_loss_rate"]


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
