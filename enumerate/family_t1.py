r"""The T1 family: a receiver that needs one bit of a state that carries more.

Construction (from the principle of T1.B, not fitted to any number). The sender observes
:math:`x = (c, n)`: a *class* :math:`c \in \{0, 1\}` with :math:`P(c = 1) = q`, and a
*nuisance* :math:`n` uniform on ``n_nuisance`` values, independent of the class. The receiver
has no observation of its own and chooses one of three actions: ``act-0`` or ``act-1``, worth
1 when they match the class and 0 otherwise, or ``safe``, worth ``safe_value`` whatever the
state. The response profile :math:`\tilde u(x) = v(x, \cdot)` depends on the class alone, so
the receiver-facing statistic is :math:`\Psi = c`: the zero-loss rate is
:math:`R_0 = H(c) = h(q)` bits, while reconstructing the state needs
:math:`H(X) = h(q) + \log_2(\text{n\_nuisance})` bits.

At the matched rate :math:`R = R_0` the optimal code sends the class and reaches the
envelope; the Hamming rate–distortion-optimal code at the same rate spreads its distortion
over nuisance and class alike, so the best-responding receiver sometimes acts on the wrong
class (or falls back to ``safe``). The *waste fraction* is the share of the communication
value :math:`V^*(R) - V_{\mathrm{silent}}` that the reconstruction code loses,
:math:`(V^*(R) - V_{\mathrm{rec}}(R)) / (V^*(R) - V_{\mathrm{silent}})`, and the *recover
rate* is the least rate at which the reconstruction code comes within ``recover_tol`` (a
fraction of the communication value) of :math:`V^*(R)`.

Defaults: ``n_nuisance = 2`` (the smallest state with a nuisance: one bit the receiver needs,
one it does not), ``class_prior = 1/2`` and ``safe_value = 0.8``. The safe value fixes the
silent value, hence the scale of the communication value, at the paper's silence level of
0.80 — that one choice is disclosed as matching the paper's scale; the waste fraction and the
recover rate are consequences of the construction, computed, and
:mod:`enumerate.sweep_t1` shows how they move with every parameter.

The paper's reference values (labelled columns only, never outputs) are in
:data:`PAPER_T1`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from theory.rate_distortion import DecisionProblem, optimal_value, zero_loss_rate
from theory.sufficiency import psi_entropy, reconstruction_code

__all__ = ["PAPER_T1", "T1Params", "T1Result", "build", "evaluate", "recover_rate"]

#: The paper's T1 numbers (seed-paper.tex, App. A, T1.B/T1.C), for labelled comparison only.
PAPER_T1: dict[str, float] = {
    "optimal_value": 1.0,
    "silent_value": 0.80,
    "reconstruction_value": 0.9064,
    "waste_fraction": 0.47,
    "recover_rate_ratio": 2.0,  # "roughly twice the rate"
}


@dataclass(frozen=True)
class T1Params:
    """Parameters of the T1 family (see the module docstring).

    Attributes
    ----------
    n_nuisance : values of the nuisance component (>= 1; 1 means the state *is* the class).
    class_prior : :math:`P(c = 1)`, in (0, 1).
    safe_value : value of the safe action, in [0, 1).
    rate : the budget in bits; ``None`` means the matched rate :math:`R_0`.
    """

    n_nuisance: int = 2
    class_prior: float = 0.5
    safe_value: float = 0.8
    rate: float | None = None

    def __post_init__(self) -> None:
        if int(self.n_nuisance) != self.n_nuisance or self.n_nuisance < 1:
            raise ValueError(f"n_nuisance must be a positive integer, got {self.n_nuisance}")
        if not 0 < self.class_prior < 1:
            raise ValueError(f"class_prior must lie in (0, 1), got {self.class_prior}")
        if not 0 <= self.safe_value < 1:
            raise ValueError(f"safe_value must lie in [0, 1), got {self.safe_value}")
        if self.rate is not None and not (self.rate > 0 and math.isfinite(self.rate)):
            raise ValueError(f"rate must be positive and finite, got {self.rate}")

    @property
    def name(self) -> str:
        return (
            f"t1(n_nuisance={self.n_nuisance}, class_prior={self.class_prior:g}, "
            f"safe_value={self.safe_value:g})"
        )


def build(params: T1Params = T1Params()) -> DecisionProblem:
    r"""The family's decision problem: states ``x = c * n_nuisance + n``, actions
    ``(act-0, act-1, safe)``.

    >>> prob = build(T1Params())
    >>> prob.shape, prob.silent_value(), prob.envelope_value()
    ((1, 4, 1, 3), 0.8, 1.0)
    """
    m = int(params.n_nuisance)
    q = float(params.class_prior)
    prior = np.repeat([1 - q, q], m) / m
    cls = np.repeat([0, 1], m)
    value = np.zeros((2 * m, 3))
    value[np.arange(2 * m), cls] = 1.0
    value[:, 2] = params.safe_value
    return DecisionProblem.simple(prior, value)


@dataclass(frozen=True)
class T1Result:
    """Our T1 numbers for one parameter setting (all rates in bits)."""

    family: str
    rate: float
    optimal_value: float
    silent_value: float
    reconstruction_value: float
    waste_fraction: float
    recover_rate: float
    zero_loss_rate: float
    psi_entropy: float
    state_entropy: float
    reconstruction_distortion: float
    multiplier: float
    recover_tol: float

    def summary(self) -> dict[str, float | str]:
        """The keys printed by ``ratebound theory t1 --json``."""
        keys = (
            "family",
            "rate",
            "optimal_value",
            "silent_value",
            "reconstruction_value",
            "waste_fraction",
            "recover_rate",
        )
        return {k: getattr(self, k) for k in keys}

    def as_dict(self) -> dict:
        return asdict(self)


def recover_rate(
    problem: DecisionProblem,
    target: float,
    lo: float,
    *,
    tol: float = 1e-6,
    rate_tol: float = 1e-7,
) -> float:
    r"""Least rate :math:`R \ge` ``lo`` at which the reconstruction code's value reaches
    ``target - tol``, by bisection up to :math:`H(X \mid U)` (where it is the identity code).

    Raises if the value at :math:`H(X\mid U)` itself falls short (then nothing recovers).
    """
    px = problem.prior
    w = problem.context_weights
    hi = float(
        -(px[px > 0] * np.log2((px / np.where(w[:, None] > 0, w[:, None], 1))[px > 0])).sum()
    )
    if (
        problem.code_value(np.broadcast_to(np.eye(px.shape[1]), px.shape + (px.shape[1],)))
        < target - tol
    ):
        raise ValueError("even the identity (full-rate) code does not reach the target value")
    if reconstruction_code(problem, lo).value >= target - tol:
        return float(lo)
    while hi - lo > rate_tol:
        mid = 0.5 * (lo + hi)
        if reconstruction_code(problem, mid).value >= target - tol:
            hi = mid
        else:
            lo = mid
    return float(hi)


def evaluate(
    params: T1Params = T1Params(), *, recover: bool = True, recover_tol: float = 1e-6
) -> T1Result:
    r"""Compute the optimum, silence, reconstruction value, waste fraction and recover rate.

    ``recover_tol`` is a fraction of the communication value. With ``recover=False`` the
    (slowest) recover-rate bisection is skipped and reported as NaN.

    >>> res = evaluate(T1Params(), recover=False)
    >>> round(res.rate, 9), round(res.optimal_value, 9), round(res.silent_value, 9)
    (1.0, 1.0, 0.8)
    """
    prob = build(params)
    r0 = zero_loss_rate(prob)
    rate = r0.upper if params.rate is None else float(params.rate)
    opt = optimal_value(prob, rate)
    silent = prob.silent_value()
    rec = reconstruction_code(prob, rate)
    comm = opt.value - silent
    waste = (opt.value - rec.value) / comm if comm > 0 else math.nan
    rr = math.nan
    if recover:
        rr = recover_rate(prob, opt.value, rate, tol=recover_tol * max(comm, 1e-300))
    p = prob.prior[0]
    return T1Result(
        family=params.name,
        rate=float(rate),
        optimal_value=opt.value,
        silent_value=silent,
        reconstruction_value=rec.value,
        waste_fraction=float(waste),
        recover_rate=rr,
        zero_loss_rate=float(r0.value),
        psi_entropy=psi_entropy(prob),
        state_entropy=float(-(p[p > 0] * np.log2(p[p > 0])).sum()),
        reconstruction_distortion=rec.distortion,
        multiplier=opt.multiplier,
        recover_tol=recover_tol,
    )
