r"""T2 (horizon-free compression loss): checks of the proof's steps, and ``ratebound theory t2``.

Checks (each returns a :class:`Check` with its numbers and, on failure, a witness):

* :func:`check_contraction` — the filter contraction lemma
  :math:`\mathbb E_{o \sim pTZ}\|F(p,o) - F(q,o)\|_{TV} \le \rho\|p - q\|_{TV}` at one pair of
  beliefs (under the support condition);
* :func:`check_recursion` — on an HMM with a per-step code: :math:`e_1 \le \varepsilon_1`,
  :math:`e_t \le \rho e_{t-1} + \varepsilon_t`, its parts (triangle inequality and the
  propagated term :math:`\le \rho e_{t-1}`), the unrolled form :math:`e_t \le \sum_{k \le t}
  \rho^{t-k}\varepsilon_k`, and, when :math:`\rho \le 1`, :math:`e_t \le \bar\varepsilon
  \min(t, 1/(1-\rho))`. (For :math:`\rho > 1` the geometric sum exceeds :math:`t`, so the
  recursion alone gives no :math:`\bar\varepsilon t` bound; only the geometric sum is checked.)
* :func:`check_discounted_value_bound` — for a receiver acting greedily on its belief
  (actions do not move the state), :math:`J^\star - J \le \frac{2\kappa}{1-\gamma\rho}
  \sum_k \gamma^{k-1}\varepsilon_k`, with :math:`\kappa = \tfrac12\max_{a,a'}
  \mathrm{span}(r_a - r_{a'})`, the per-step sensitivity of a greedy receiver: a belief off by
  :math:`\delta` in TV loses at most :math:`2\kappa\delta` in one step. (The paper's general
  :math:`\kappa \le r_{\max}/(1-\gamma)` covers actions with consequences; here there are none.)
  Truncated at ``t_max`` the inequality still holds, since every dropped term is non-negative.
* :func:`check_lower_bound` — the flag family attains :math:`\Theta(\min(\varepsilon H^2, H))`:
  with :math:`P(\text{failed at } t) = 1 - (1-\varepsilon)^t \ge (1 - e^{-1})\min(\varepsilon t,
  1)` and the per-step loss half of it, :math:`\sum_{t=1}^{H-1}\min(\varepsilon t, 1) \ge
  \tfrac14 \min(\varepsilon H^2, H)` for :math:`H \ge 2` gives
  :math:`J^\star - J \ge \frac{1 - e^{-1}}{8}\min(\varepsilon H^2, H)`, and
  :math:`\min(\varepsilon t, 1) \le 1`, :math:`\sum_t \varepsilon t \le \varepsilon H^2/2` give
  :math:`J^\star - J \le \tfrac12\min(\varepsilon H^2, H)`. The check evaluates the loss
  exactly from the model, not from this formula.
* :func:`check_table_shape` — the qualitative claims of the exponent tables.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from proofs_checks.result import Check
from theory.dobrushin import FilterInstance, bayes_filter, composite_rho, error_profile, tv

__all__ = [
    "Check",
    "LOWER_CONSTANT",
    "UPPER_CONSTANT",
    "check_contraction",
    "check_discounted_value_bound",
    "check_lower_bound",
    "check_recursion",
    "check_table_shape",
    "configure_cli",
    "run_cli",
]

#: Float slack of the inequalities (0 for exact instances).
FLOAT_SLACK = 1e-9
#: Constants of the flag's two-sided bound c·min(εH², H) <= J* - J <= C·min(εH², H).
LOWER_CONSTANT = (1 - math.exp(-1)) / 8
UPPER_CONSTANT = 0.5


def _slack(exact: bool) -> Any:
    return 0 if exact else FLOAT_SLACK


def check_contraction(p: Any, q: Any, T: Any, Z: Any) -> Check:
    r"""One step of the filter from ``p`` and ``q`` contracts by ρ in expected TV.

    The observation is drawn from the ``p``-side predictive :math:`pTZ`. ``q`` must satisfy
    the support condition (:math:`qTZ(o) > 0` wherever :math:`pTZ(o) > 0`); a violation raises
    ``ValueError`` from :func:`theory.dobrushin.bayes_filter`.
    """
    T = np.asarray(T) if not isinstance(T, np.ndarray) else T
    Z = np.asarray(Z) if not isinstance(Z, np.ndarray) else Z
    exact = T.dtype == object
    rho = composite_rho([T], [Z])
    p = np.asarray(p, dtype=object if exact else np.float64)
    q = np.asarray(q, dtype=object if exact else np.float64)
    pred = p @ T @ Z
    lhs = Fraction(0) if exact else 0.0
    for o in range(Z.shape[1]):
        if pred[o] == 0:
            continue
        lhs += pred[o] * tv(bayes_filter(p, T, Z, o), bayes_filter(q, T, Z, o))
    rhs = rho * tv(p, q)
    ok = lhs <= rhs + _slack(exact)
    numbers = {"lhs": lhs, "rho": rho, "tv_pq": tv(p, q), "rhs": rhs}
    return Check(
        "E||F(p,o)-F(q,o)|| <= rho ||p-q||",
        bool(ok),
        numbers,
        None if ok else {"p": list(p), "q": list(q), **numbers},
    )


def check_recursion(instance: FilterInstance, t_max: int = 5, *, rho: Any = None) -> Check:
    r"""The one-step recursion and its unrolled forms on ``instance`` for :math:`t \le t_{\max}`.

    ``rho`` defaults to the instance's composite coefficient; passing a smaller value probes
    whether the inequalities are sharp (they then fail with a witness).

    >>> from fractions import Fraction as F
    >>> I = np.array([[F(1), F(0)], [F(0), F(1)]], dtype=object)
    >>> silent = np.array([[F(1)], [F(1)]], dtype=object)
    >>> check_recursion(FilterInstance([F(1, 2), F(1, 2)], I, I, silent), 3).ok
    True
    """
    prof = error_profile(instance, t_max)
    rho = instance.rho if rho is None else rho
    slack = _slack(instance.exact)
    e, eps, prop = prof.error, prof.distortion, prof.propagated
    failures = []
    bar = max(eps)
    for t in range(1, t_max + 1):
        i = t - 1
        prev = e[i - 1] if t > 1 else 0
        geometric = sum((rho ** (t - k) * eps[k - 1] for k in range(1, t + 1)), 0)
        tests = {
            "recursion e_t <= rho e_{t-1} + eps_t": (e[i], rho * prev + eps[i]),
            "triangle e_t <= prop_t + eps_t": (e[i], prop[i] + eps[i]),
            "contraction prop_t <= rho e_{t-1}": (prop[i], rho * prev),
            "unrolled e_t <= sum_k rho^(t-k) eps_k": (e[i], geometric),
        }
        if rho <= 1:
            cap = t if rho == 1 else min(t, 1 / (1 - rho))
            tests["e_t <= eps_bar min(t, 1/(1-rho))"] = (e[i], bar * cap)
        for name, (lhs, rhs) in tests.items():
            if not lhs <= rhs + slack:
                failures.append({"t": t, "inequality": name, "lhs": lhs, "rhs": rhs})
    numbers = {"rho": rho, "error": e, "distortion": eps, "propagated": prop, "eps_bar": bar}
    witness = None
    if failures:
        witness = {
            "first": failures[0],
            "n_failures": len(failures),
            "instance": _describe(instance),
        }
    return Check("e_t <= rho e_{t-1} + eps_t (and unrolled)", not failures, numbers, witness)


def sensitivity(reward: Any) -> Any:
    r""":math:`\kappa = \tfrac12 \max_{a, a'} \mathrm{span}(r_{\cdot a} - r_{\cdot a'})`.

    >>> sensitivity(np.array([[1.0, 0.0], [0.0, 1.0]]))
    1.0
    """
    r = np.asarray(reward)
    A = r.shape[1]
    best = 0
    for a in range(A):
        for b in range(A):
            d = r[:, a] - r[:, b]
            best = max(best, max(d) - min(d))
    return float(best) / 2 if r.dtype != object else Fraction(best) / 2


def check_discounted_value_bound(instance: FilterInstance, gamma: Any, t_max: int = 5) -> Check:
    r""":math:`J^\star - J \le \frac{2\kappa}{1-\gamma\rho}\sum_{k}\gamma^{k-1}\varepsilon_k`.

    Decisions at :math:`t = 0, \dots, t_{\max}` with discount :math:`\gamma^t` (step 0 is on the
    common prior and loses nothing). Also checks the per-step sensitivity
    :math:`\ell_t \le 2\kappa e_t` the bound rests on, and reports the sharper
    :math:`\sum_k \gamma^k \varepsilon_k` form.

    Raises
    ------
    ValueError
        No reward on the instance, or :math:`\gamma\rho \ge 1` (the bound is then void).
    """
    if instance.reward is None:
        raise ValueError("check_discounted_value_bound: the instance has no reward")
    rho = instance.rho
    if not 0 <= gamma < 1 or gamma * rho >= 1:
        raise ValueError(
            f"check_discounted_value_bound: need 0 <= gamma < 1 and gamma*rho < 1, got "
            f"gamma={gamma}, rho={rho}"
        )
    prof = error_profile(instance, t_max)
    kappa = sensitivity(instance.reward)
    slack = _slack(instance.exact)
    loss = [a - b for a, b in zip(prof.omniscient_value, prof.deployed_value)]
    failures = []
    for t in range(1, t_max + 1):
        if not loss[t] <= 2 * kappa * prof.error[t - 1] + slack:
            failures.append(
                {
                    "inequality": "l_t <= 2 kappa e_t",
                    "t": t,
                    "lhs": loss[t],
                    "rhs": 2 * kappa * prof.error[t - 1],
                }
            )
    if not loss[0] <= slack:
        failures.append({"inequality": "l_0 = 0", "lhs": loss[0]})
    gap = sum((gamma**t * loss[t] for t in range(t_max + 1)), 0)
    eps = prof.distortion
    paper_sum = sum((gamma ** (k - 1) * eps[k - 1] for k in range(1, t_max + 1)), 0)
    sharp_sum = sum((gamma**k * eps[k - 1] for k in range(1, t_max + 1)), 0)
    bound = 2 * kappa / (1 - gamma * rho) * paper_sum
    sharp = 2 * kappa / (1 - gamma * rho) * sharp_sum
    if not gap <= sharp + slack:
        failures.append(
            {"inequality": "J*-J <= 2k/(1-g rho) sum g^k eps_k", "lhs": gap, "rhs": sharp}
        )
    if not gap <= bound + slack:
        failures.append(
            {"inequality": "J*-J <= 2k/(1-g rho) sum g^(k-1) eps_k", "lhs": gap, "rhs": bound}
        )
    numbers = {
        "gap": gap,
        "bound": bound,
        "sharp_bound": sharp,
        "kappa": kappa,
        "rho": rho,
        "gamma": gamma,
        "per_step_loss": tuple(loss),
    }
    witness = None
    if failures:
        witness = {"first": failures[0], "instance": _describe(instance)}
    return Check(
        "discounted J*-J <= 2 kappa/(1-gamma rho) sum gamma^(k-1) eps_k",
        not failures,
        numbers,
        witness,
    )


def check_lower_bound(
    eps_values: Sequence[Any] = ("1/10", "1/100", "1/1000"),
    horizons: Sequence[int] = (2, 3, 4, 8, 16, 32, 64, 128, 256),
) -> Check:
    r"""The flag family's exact loss lies between :math:`c` and :math:`C` times
    :math:`\min(\varepsilon H^2, H)` (constants :data:`LOWER_CONSTANT`, :data:`UPPER_CONSTANT`).

    >>> check_lower_bound(["1/10"], [2, 10, 40]).ok
    True
    """
    from enumerate import family_t2, sweep_t2

    hs = sorted(int(h) for h in horizons)
    if hs[0] < 2:
        raise ValueError("check_lower_bound: the bound is stated for H >= 2")
    ratios = []
    failures = []
    for e in eps_values:
        fam = family_t2.flag(e, horizon=hs[-1])
        eps = fam.params["eps"]
        curve = sweep_t2.compression_loss(fam, hs, exact=True)
        for h, loss in zip(curve.horizons, curve.loss):
            scale = min(eps * h * h, Fraction(h))
            ratio = float(loss / scale)
            ratios.append(ratio)
            if not LOWER_CONSTANT <= ratio <= UPPER_CONSTANT:
                failures.append(
                    {
                        "eps": str(eps),
                        "H": h,
                        "loss": float(loss),
                        "min(eps H^2, H)": float(scale),
                        "ratio": ratio,
                    }
                )
    numbers = {
        "min_ratio": min(ratios),
        "max_ratio": max(ratios),
        "lower": LOWER_CONSTANT,
        "upper": UPPER_CONSTANT,
        "horizons": tuple(hs),
        "eps": tuple(str(e) for e in eps_values),
    }
    return Check(
        "flag: c min(eps H^2, H) <= J*-J <= C min(eps H^2, H)",
        not failures,
        numbers,
        failures[0] if failures else None,
    )


#: Tolerances of the qualitative shape: "about 1" and "about 2" in exponent units.
SHAPE_TOLERANCE = 0.15
#: The flag's exponent must exceed every stable (ρ < 1) and every chain exponent by this much.
SHAPE_MARGIN = 0.5


def check_table_shape(rows: Sequence[Any]) -> Check:
    """The tables' shape: ≈1 for ρ<1 and for chain, ≈2 for the flag, healing rising with ρ.

    ``rows`` are :class:`enumerate.sweep_t2.T2Row` objects.
    """
    heal = sorted((r for r in rows if r.family == "healing"), key=lambda r: r.rho)
    chain = [r for r in rows if r.family == "chain"]
    flag = [r for r in rows if r.family == "flag"]
    stable = [r for r in heal if r.rho < 1]
    near_one = stable + chain
    failures = []
    for r in near_one:
        if abs(r.exponent - 1) > SHAPE_TOLERANCE:
            failures.append(
                {
                    "claim": "exponent about 1",
                    "family": r.family,
                    "params": r.params,
                    "exponent": r.exponent,
                }
            )
    for r in flag:
        if abs(r.exponent - 2) > SHAPE_TOLERANCE:
            failures.append({"claim": "flag exponent about 2", "exponent": r.exponent})
        for s in near_one:
            if r.exponent - s.exponent < SHAPE_MARGIN:
                failures.append(
                    {
                        "claim": "flag far above stable/chain",
                        "flag": r.exponent,
                        "other": s.exponent,
                        "params": s.params,
                    }
                )
    for a, b in zip(heal, heal[1:]):
        if not b.exponent > a.exponent:
            failures.append(
                {
                    "claim": "healing exponent rises with rho",
                    "rho": (float(a.rho), float(b.rho)),
                    "exponent": (a.exponent, b.exponent),
                }
            )
    numbers = {
        "healing": [(float(r.rho), r.exponent) for r in heal],
        "chain": [(float(r.rho), r.exponent) for r in chain],
        "flag": [(float(r.rho), r.exponent) for r in flag],
    }
    return Check(
        "T2 table shape", not failures, numbers, {"failures": failures} if failures else None
    )


def _describe(instance: FilterInstance) -> dict:
    def lst(a):
        return None if a is None else [[str(x) for x in row] for row in np.atleast_2d(a)]

    return {
        "initial": lst(instance.initial),
        "transition": lst(instance.transition),
        "observation": lst(instance.observation),
        "code": lst(instance.code),
        "smoothing": str(instance.smoothing),
        "reward": lst(instance.reward),
    }


# ---------------------------------------------------------------------------- CLI


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ratebound theory t2``."""
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    parser.add_argument("--h-min", type=int, default=None, help="smallest fitted horizon")
    parser.add_argument("--h-max", type=int, default=None, help="largest fitted horizon")
    parser.add_argument(
        "--exact",
        action="store_true",
        help="Fractions for every family (chain becomes slow past H~64)",
    )


def run_cli(args: argparse.Namespace) -> int:
    """Print the T2 exponent table (ours beside the paper's) or its JSON rows."""
    from enumerate import sweep_t2

    lo = args.h_min if args.h_min is not None else sweep_t2.DEFAULT_H_RANGE[0]
    hi = args.h_max if args.h_max is not None else sweep_t2.DEFAULT_H_RANGE[1]
    if not 2 <= lo < hi:
        raise SystemExit(f"ratebound theory t2: need 2 <= --h-min < --h-max, got {lo}, {hi}")
    rows = sweep_t2.t2_table((lo, hi), exact=True if args.exact else None)
    if args.json:
        print(json.dumps({"rows": [r.as_json() for r in rows]}, indent=2))
        return 0
    print(f"T2: compression loss J*(H) - J(H), log-log slope over H in [{lo}, {hi}]")
    head = (
        f"{'family':<8} {'params':<22} {'rho':>7} {'exponent':>9} {'resid':>7} "
        f"{'exact':>5} | {'paper rho':>9} {'paper exp':>9}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        p = r.params
        params = f"lam={p['lam']}" + (f" eta={p['eta']}" if "eta" in p else f" eps={p['eps']}")
        pr = "" if r.paper_rho is None else f"{r.paper_rho:.3f}"
        pe = "" if r.paper_exponent is None else f"{r.paper_exponent:.3f}"
        print(
            f"{r.family:<8} {params:<22} {float(r.rho):>7.4f} {r.exponent:>9.3f} "
            f"{r.residual:>7.4f} {('yes' if r.exact else 'no'):>5} | {pr:>9} {pe:>9}"
        )
    shape = check_table_shape(rows)
    print(f"shape (~1 stable/chain, ~2 flag, healing rising): {'holds' if shape.ok else 'FAILS'}")
    if not shape.ok:
        print(json.dumps(shape.witness, default=str))
    return 0 if shape.ok else 1
