r"""T2's sweep: the compression loss :math:`J^\star(H) - J(H)` against horizon, and its exponent.

For a passive T2 family (:mod:`enumerate.family_t2`) the receiver's best policy under any
information structure is greedy on its belief, so the value of receiving signals :math:`y_t`
with likelihood :math:`L[s, y]` is

.. math::

    V_L(H) = \sum_{t=0}^{H-1} \mathbb E\big[\max_a \beta^L_t \cdot r_a\big],
    \qquad \beta^L_t = P(s_t \mid y_{1:t}).

:math:`J^\star(H) = V_Z(H)` (the omniscient receiver: the sender's whole view) and
:math:`J(H) = V_{Zq}(H)` (the deployed common belief: only the code's messages). Each is
computed by propagating the finite law of the belief: an unnormalised weight vector
:math:`w = P(s_t, y_{1:t})` per distinct belief, :math:`w \mapsto (wT) \odot L[:, y]`, merging
weights with the same direction (the future depends on a history only through its belief)
and scoring :math:`\sum_w \max_a w \cdot r_a`. One pass gives every horizon at once.

Exactness. With ``exact=True`` the weights are Fractions and the loss is exact. The float64
path merges beliefs that agree to :data:`MERGE_DECIMALS` decimals; a merge moves a belief by at
most :math:`S \cdot 10^{-12}` in :math:`\ell_1`, and the value-to-go after step :math:`t` is
Lipschitz with constant :math:`(H - t)\max|r|` in :math:`\ell_1`, so the merged value differs
from the exact one by at most :math:`\tfrac12 H^2 S \max|r| 10^{-12}` (plus float64
round-off), the ``error_bound`` each curve reports. The tests check the float path against
the exact one.

The exponent is the least-squares slope of :math:`\log(J^\star - J)` on :math:`\log H` over a
stated window of horizons (a log-spaced grid, :func:`horizon_grid`), reported with the window
and the root-mean-square residual of the fit in natural-log units.

Comparison with the paper. Our families are our own constructions (see
:mod:`enumerate.family_t2`) and the paper does not state its horizon window, so the numbers
differ while the shape agrees: about 1 for every ρ < 1 row and for chain at every ρ, about 2 for
the flag, healing rising with ρ. A finite window measures a *local* slope, and
:func:`window_sensitivity` shows how it moves: the stable rows sit above 1 because step 0 loses
nothing and the loss starts from a short transient (the loss is about :math:`c(H - 1) - c'`),
an offset that fades as the window moves right (measured: 1.096 on [4, 64], 1.045 on [8, 128],
1.022 on [16, 256] for healing at ρ = 0.2); healing at small λ is quadratic for
:math:`H \lesssim 1/\lambda` and linear after, so its slope depends on where the window sits
relative to :math:`1/\lambda`; the flag is quadratic while :math:`\varepsilon H \ll 1`. The
window [8, 128] was chosen on the rationale at :data:`DEFAULT_H_RANGE`, not by comparison with
the paper's numbers, and is not adjusted to match them. One observation, reported rather than
acted on: refitted over [8, 32] (``ratebound theory t2 --h-max 32``) our ρ ≤ 1 healing rows and
all chain rows land within about 0.001 of the paper's, which suggests the paper fitted a window
about that short; the ρ > 1 healing rows and the flag still differ there, as they depend on the
hazard ε, which the paper does not state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from enumerate import family_t2
from enumerate.family_t2 import T2Family

__all__ = [
    "DEFAULT_H_RANGE",
    "PAPER_T2",
    "ExponentFit",
    "LossCurve",
    "T2Row",
    "compression_loss",
    "fit_exponent",
    "horizon_grid",
    "information_values",
    "table_families",
    "t2_table",
    "window_sensitivity",
]

#: Decimals to which float beliefs are rounded before merging.
MERGE_DECIMALS = 12

#: Horizon window of the fit. It starts past the first few steps (where the zero-loss decision
#: at t = 0 distorts the log-log slope the most) and stops where the flag (ε = 1/1000) is still
#: far from saturation.
DEFAULT_H_RANGE = (8, 128)

#: The paper's reported values, for the reference column only; never an output of this module.
PAPER_T2 = {
    "healing": [
        (0.200, 1.079),
        (0.500, 1.097),
        (1.000, 1.152),
        (1.600, 1.356),
        (1.900, 1.732),
        (1.980, 1.946),
    ],
    "chain": [(0.088, 1.071), (0.875, 1.082), (1.137, 1.086), (1.662, 1.096)],
    "flag": [(2.000, 2.013)],
}

#: ρ of the healing rows in the paper's table (the table's parameters: λ = 1 - ρ/2).
HEALING_RHOS = ("1/5", "1/2", "1", "8/5", "19/10", "99/50")
#: (λ, η) of the chain rows: η = 1/4 throughout and λ chosen so that ρ = (1-λ)(2-η) lands on the
#: table's ρ column (0.0875, 0.875, 1.1375, 1.6625).
CHAIN_SETTINGS = (("19/20", "1/4"), ("1/2", "1/4"), ("7/20", "1/4"), ("1/20", "1/4"))


def horizon_grid(lo: int, hi: int, per_octave: int = 4) -> tuple[int, ...]:
    """Distinct integers ``round(lo * 2**(k / per_octave))`` from ``lo`` up to ``hi``.

    >>> horizon_grid(8, 16)
    (8, 10, 11, 13, 16)
    """
    if not (isinstance(lo, int) and isinstance(hi, int)) or lo < 1 or hi < lo:
        raise ValueError(f"horizon_grid: need integers 1 <= lo <= hi, got {lo!r}, {hi!r}")
    out = []
    k = 0
    while True:
        h = round(lo * 2 ** (k / per_octave))
        if h > hi:
            break
        if not out or h != out[-1]:
            out.append(h)
        k += 1
    if out[-1] != hi:
        out.append(hi)
    return tuple(out)


def _exact_values(b0, T, L, R, n_steps: int) -> list[Fraction]:
    S = len(b0)
    nodes: dict[tuple, Fraction] = {tuple(b0): Fraction(1)}
    values = []
    for t in range(n_steps):
        if t:
            new: dict[tuple, Fraction] = {}
            for direction, mass in nodes.items():
                pred = [
                    sum((direction[s] * T[s, j] for s in range(S)), Fraction(0)) for j in range(S)
                ]
                for y in range(L.shape[1]):
                    unnorm = [pred[j] * L[j, y] for j in range(S)]
                    z = sum(unnorm, Fraction(0))
                    if z == 0:
                        continue
                    key = tuple(u / z for u in unnorm)
                    new[key] = new.get(key, Fraction(0)) + mass * z
            nodes = new
        v = Fraction(0)
        for direction, mass in nodes.items():
            v += mass * max(
                sum((direction[s] * R[s, a] for s in range(S)), Fraction(0))
                for a in range(R.shape[1])
            )
        values.append(v)
    return values


def _float_values(b0, T, L, R, n_steps: int) -> list[float]:
    W = np.asarray(b0, dtype=np.float64)[None, :]
    T = np.asarray(T, dtype=np.float64)
    L = np.asarray(L, dtype=np.float64)
    R = np.asarray(R, dtype=np.float64)
    values = []
    for t in range(n_steps):
        if t:
            P = W @ T
            cand = (P[:, None, :] * L.T[None, :, :]).reshape(-1, P.shape[1])
            mass = cand.sum(axis=1)
            keep = mass > 0
            cand, mass = cand[keep], mass[keep]
            direction = cand / mass[:, None]
            keys = np.round(direction, MERGE_DECIMALS)
            _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
            merged = np.zeros(len(first))
            np.add.at(merged, inverse.reshape(-1), mass)
            W = direction[first] * merged[:, None]
        values.append(float(np.max(W @ R, axis=1).sum()))
    return values


def information_values(b0: Any, T: Any, L: Any, reward: Any, n_steps: int, *, exact: bool) -> list:
    r"""Per-step values :math:`\mathbb E[\max_a \beta_t \cdot r_a]`, :math:`t = 0..n-1`.

    Parameters
    ----------
    b0 : (S,) initial law; T : (S, S) transition; L : (S, Y) signal likelihood;
    reward : (S, A); n_steps : number of decisions; exact : Fractions (True) or float64.

    >>> from fractions import Fraction as F
    >>> I = np.array([[F(1), F(0)], [F(0), F(1)]], dtype=object)
    >>> b0 = [F(1, 2), F(1, 2)]
    >>> information_values(b0, I, I, I, 2, exact=True)   # guess a coin, then see it
    [Fraction(1, 2), Fraction(1, 1)]
    """
    if n_steps < 1:
        raise ValueError(f"information_values: n_steps must be at least 1, got {n_steps}")
    if exact:
        conv = np.vectorize(Fraction, otypes=[object])
        return _exact_values(
            [Fraction(x) for x in b0],
            conv(np.asarray(T)),
            conv(np.asarray(L)),
            conv(np.asarray(reward)),
            n_steps,
        )
    return _float_values(b0, T, L, reward, n_steps)


@dataclass(frozen=True)
class LossCurve:
    """:math:`J^\\star(H)`, :math:`J(H)` and their gap at each horizon.

    ``error_bound`` is 0 for exact curves, else the merge bound of the module docstring at the
    largest horizon (it bounds every entry).
    """

    horizons: tuple[int, ...]
    j_star: tuple
    j: tuple
    loss: tuple
    exact: bool
    error_bound: float


def compression_loss(family: T2Family, horizons: Sequence[int], *, exact: bool = True) -> LossCurve:
    r""":math:`J^\star(H) - J(H)` for each ``H`` in ``horizons`` (exact Fractions by default).

    >>> c = compression_loss(family_t2.flag(), [1, 2, 3])
    >>> [str(x) for x in c.loss]                    # 0, then (1/2)·ε, then (1/2)(ε + 1 - (1-ε)²)
    ['0', '1/2000', '2999/2000000']
    """
    hs = tuple(int(h) for h in horizons)
    if not hs or min(hs) < 1:
        raise ValueError(f"compression_loss: horizons must be positive integers, got {horizons}")
    inst = family.filter_instance()
    n = max(hs)
    args = (inst.initial, inst.transition)
    omni = information_values(*args, inst.observation, inst.reward, n, exact=exact)
    dep = information_values(*args, inst.message_likelihood, inst.reward, n, exact=exact)
    zero = Fraction(0) if exact else 0.0
    cum_o, cum_d = [zero], [zero]
    for a, b in zip(omni, dep):
        cum_o.append(cum_o[-1] + a)
        cum_d.append(cum_d[-1] + b)
    js = tuple(cum_o[h] for h in hs)
    jd = tuple(cum_d[h] for h in hs)
    loss = tuple(a - b for a, b in zip(js, jd))
    if exact:
        bound = 0.0
    else:
        r_max = float(np.max(np.abs(np.asarray(inst.reward, dtype=float))))
        S = inst.transition.shape[0]
        bound = 0.5 * n * n * S * r_max * 10.0 ** (-MERGE_DECIMALS) + 1e-12 * n
    return LossCurve(hs, js, jd, loss, exact, bound)


@dataclass(frozen=True)
class ExponentFit:
    """Least-squares fit :math:`\\log \\ell = c + k \\log H` over ``h_range``.

    ``residual`` is the root-mean-square residual in natural-log units.
    """

    exponent: float
    intercept: float
    h_range: tuple[int, int]
    residual: float
    n_points: int


def fit_exponent(
    horizons: Sequence[int], losses: Sequence[Any], h_range: tuple[int, int] | None = None
) -> ExponentFit:
    """The log-log slope of ``losses`` against ``horizons`` within ``h_range`` (inclusive).

    >>> round(fit_exponent([2, 4, 8], [12, 48, 192]).exponent, 12)
    2.0

    Raises
    ------
    ValueError
        Fewer than two horizons in the window, or a non-positive loss in it.
    """
    if len(horizons) != len(losses):
        raise ValueError("fit_exponent: horizons and losses differ in length")
    lo, hi = h_range if h_range is not None else (min(horizons), max(horizons))
    pts = [(h, float(v)) for h, v in zip(horizons, losses) if lo <= h <= hi]
    if len({h for h, _ in pts}) < 2:
        raise ValueError(f"fit_exponent: need two distinct horizons in [{lo}, {hi}], got {pts}")
    bad = [(h, v) for h, v in pts if not v > 0]
    if bad:
        raise ValueError(f"fit_exponent: non-positive loss in the window: {bad}")
    x = np.log([h for h, _ in pts])
    y = np.log([v for _, v in pts])
    k, c = np.polyfit(x, y, 1)
    res = y - (c + k * x)
    return ExponentFit(
        float(k), float(c), (int(lo), int(hi)), float(np.sqrt(np.mean(res**2))), len(pts)
    )


@dataclass(frozen=True)
class T2Row:
    """One row of the exponent tables, with the paper's row beside it."""

    family: str
    params: dict
    rho: Fraction
    exponent: float
    h_range: tuple[int, int]
    residual: float
    n_points: int
    exact: bool
    error_bound: float
    paper_rho: float | None
    paper_exponent: float | None

    def as_json(self) -> dict:
        """A JSON-ready dict (ρ as a float and as an exact string)."""
        return {
            "family": self.family,
            "params": self.params,
            "rho": float(self.rho),
            "rho_exact": str(self.rho),
            "exponent": self.exponent,
            "h_range": list(self.h_range),
            "residual": self.residual,
            "n_points": self.n_points,
            "exact": self.exact,
            "error_bound": self.error_bound,
            "paper": {"rho": self.paper_rho, "exponent": self.paper_exponent},
        }


def table_families() -> list[tuple[T2Family, tuple[float, float] | None]]:
    """The families of both tables in the paper's row order, each with its paper row."""
    out: list[tuple[T2Family, tuple[float, float] | None]] = []
    for rho, paper in zip(HEALING_RHOS, PAPER_T2["healing"]):
        out.append((family_t2.healing(1 - Fraction(rho) / 2), paper))
    for (lam, eta), paper in zip(CHAIN_SETTINGS, PAPER_T2["chain"]):
        out.append((family_t2.chain(lam, eta), paper))
    out.append((family_t2.flag(), PAPER_T2["flag"][0]))
    return out


def t2_table(
    h_range: tuple[int, int] = DEFAULT_H_RANGE,
    *,
    exact: bool | None = None,
    per_octave: int = 4,
) -> list[T2Row]:
    """Fit every table row over ``h_range``.

    ``exact=None`` uses Fractions for healing/flag (a handful of beliefs) and float64 for
    chain (hundreds of beliefs with growing denominators), each row stating which.
    """
    grid = horizon_grid(*h_range, per_octave=per_octave)
    rows = []
    for fam, paper in table_families():
        ex = (fam.name != "chain") if exact is None else exact
        curve = compression_loss(fam, grid, exact=ex)
        fit = fit_exponent(curve.horizons, curve.loss, h_range)
        rows.append(
            T2Row(
                family=fam.name,
                params=fam.params_json(),
                rho=fam.rho,
                exponent=fit.exponent,
                h_range=fit.h_range,
                residual=fit.residual,
                n_points=fit.n_points,
                exact=ex,
                error_bound=curve.error_bound,
                paper_rho=None if paper is None else paper[0],
                paper_exponent=None if paper is None else paper[1],
            )
        )
    return rows


def window_sensitivity(
    windows: Sequence[tuple[int, int]] = ((4, 64), (8, 128), (16, 256)), *, exact: bool = False
) -> dict[tuple[int, int], list[T2Row]]:
    """The table refitted over each window (float64 by default): how the local slope moves."""
    return {tuple(w): t2_table(tuple(w), exact=exact) for w in windows}
