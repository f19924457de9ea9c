"""The T1 parameter sweep: the wasted share of communication value moves with the parameters.

T1.C asserts only a direction (state reconstruction is strictly suboptimal when the state
carries distinctions the receiver's advantage does not); the *size* of the waste is a property
of the family. :func:`sweep` evaluates :func:`enumerate.family_t1.evaluate` on a grid of
``n_nuisance`` x ``class_prior`` x ``safe_value`` at the matched rate and returns one row per
setting. Expected structure, visible in the rows: no waste at ``n_nuisance = 1`` (the state is
the class, so reconstructing it *is* the optimal code), and waste growing with the nuisance
entropy the reconstruction code has to pay for.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable

from enumerate.family_t1 import T1Params, evaluate

__all__ = ["DEFAULT_GRID", "sweep", "waste_range"]

#: The default grid (36 settings).
DEFAULT_GRID: dict[str, tuple] = {
    "n_nuisance": (1, 2, 3, 4),
    "class_prior": (0.5, 0.3),
    "safe_value": (0.6, 0.7, 0.8),
}


def sweep(
    n_nuisance: Iterable[int] = DEFAULT_GRID["n_nuisance"],
    class_prior: Iterable[float] = DEFAULT_GRID["class_prior"],
    safe_value: Iterable[float] = DEFAULT_GRID["safe_value"],
    *,
    recover: bool = False,
) -> list[dict]:
    """One row per grid point: the parameters and every :class:`~enumerate.family_t1.T1Result`
    field (``recover_rate`` NaN unless ``recover``).

    >>> rows = sweep((1, 2), (0.5,), (0.8,))
    >>> [round(r["waste_fraction"], 6) for r in rows][0]
    0.0
    """
    rows = []
    for m, q, s in itertools.product(n_nuisance, class_prior, safe_value):
        res = evaluate(T1Params(n_nuisance=m, class_prior=q, safe_value=s), recover=recover)
        rows.append({"n_nuisance": m, "class_prior": q, "safe_value": s, **res.as_dict()})
    return rows


def waste_range(rows: list[dict]) -> tuple[float, float]:
    """The smallest and largest waste fraction over the rows that have communication value."""
    vals = [r["waste_fraction"] for r in rows if r["optimal_value"] > r["silent_value"]]
    if not vals:
        raise ValueError("no row has positive communication value")
    return min(vals), max(vals)


def t3_value_curve(rates: Iterable[float] = (1.0, 1.584962500721156, 2.0)) -> dict:
    r"""The value curve and zero-loss rate of the T3 paired-target family
    (:class:`enumerate.family_t3.PairedTargets`, one step, default credits), as an
    information-constrained decision problem.

    Returns ``{"zero_loss_rate": R0, "rate": [...], "value": [...], "loss": [...]}``. The
    information-constrained value is a relaxation of the K-letter alphabet constraint, so it is
    at least the K-letter optimum at :math:`R = \log_2 K`.
    """
    import numpy as np

    from enumerate import family_t3
    from theory.rate_distortion import DecisionProblem, optimal_value, zero_loss_rate

    fam = family_t3.PairedTargets(n_messages=4)
    prob = DecisionProblem.simple(
        np.array([float(p) for p in fam.prior]),
        np.array([[float(v) for v in row] for row in fam.reward]),
    )
    r0 = zero_loss_rate(prob)
    rates = [float(r) for r in rates]
    values = [
        prob.envelope_value() if r >= r0.upper else optimal_value(prob, r, tol=1e-8).value
        for r in rates
    ]
    return {
        "zero_loss_rate": float(r0.value),
        "rate": rates,
        "value": values,
        "loss": [prob.envelope_value() - v for v in values],
    }
