r"""T1 checks: the garble, sufficiency of :math:`\Psi` at an optimum, and T1.C.

Each check returns a :class:`Check` with its numbers and, on failure, a witness.

1. :func:`check_garbling` — for a code :math:`\mu`, the garble :math:`\mu'` leaves the
   receiver-facing law of :math:`(U, Y, \Psi, M)` and the value unchanged (to ``atol``) and lowers
   the cost :math:`I(X; M\mid U)` by exactly :math:`I(X; M\mid \Psi, U)`, hence strictly when that
   is positive.
2. :func:`check_optimum_sufficiency` — at a certified optimum with positive multiplier
   :math:`\lambda^*`, :math:`I(X; M \mid \Psi, U) \le (V^{\mathrm{up}} - V)/\lambda^*`: the
   garble of the optimum would free that much rate, and by concavity of :math:`V^*` the value
   it could buy, at least :math:`\lambda^*` per bit, cannot exceed the certified gap.
3. :func:`check_reconstruction_suboptimal` — T1.C: the Hamming-optimal (state-reconstructing)
   code at the same rate, receiver best-responding, is strictly worse than the certified
   optimum's feasible value, and its garble keeps its value at a lower rate.

``ratebound theory t1 [--json]`` prints our T1 family numbers beside the paper's.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from proofs_checks.result import Check
from theory.rate_distortion import DecisionProblem, optimal_value
from theory.sufficiency import (
    garble,
    psi_conditional_information,
    receiver_facing_law,
    receiver_facing_statistic,
    reconstruction_code,
)

__all__ = [
    "Check",
    "check_garbling",
    "check_optimum_sufficiency",
    "check_reconstruction_suboptimal",
    "t1_report",
    "configure_cli",
    "run_cli",
]


def check_garbling(problem: DecisionProblem, kernel, *, atol: float = 1e-10) -> Check:
    r"""Claim (1): the garble preserves the receiver-facing law and the value exactly and lowers
    the information cost by :math:`I(X; M \mid \Psi, U)` (strictly when it is positive)."""
    mu = np.asarray(kernel, float)
    labels = receiver_facing_statistic(problem)
    mu2 = garble(problem, mu, labels)
    law_diff = float(
        np.max(
            np.abs(
                receiver_facing_law(problem, mu, labels) - receiver_facing_law(problem, mu2, labels)
            )
        )
    )
    v1, v2 = problem.code_value(mu), problem.code_value(mu2)
    c1, c2 = problem.information_cost(mu), problem.information_cost(mu2)
    cond = psi_conditional_information(problem, mu, labels)
    cond_after = psi_conditional_information(problem, mu2, labels)
    numbers = {
        "law_max_abs_diff": law_diff,
        "value_before": v1,
        "value_after": v2,
        "cost_before": c1,
        "cost_after": c2,
        "cost_drop": c1 - c2,
        "psi_conditional_information": cond,
        "psi_conditional_information_after": cond_after,
    }
    failures = []
    if law_diff > atol:
        failures.append("receiver-facing law changed")
    if abs(v1 - v2) > atol:
        failures.append("value changed")
    if c2 > c1 + atol:
        failures.append("cost rose")
    if abs((c1 - c2) - cond) > atol:
        failures.append("cost drop differs from I(X; M | Psi, U)")
    if cond > atol and not c1 - c2 > 0:
        failures.append("cost did not drop strictly although I(X; M | Psi, U) > 0")
    if cond_after > atol:
        failures.append("the garble still carries information beyond Psi")
    witness = None if not failures else {"failures": failures, "kernel": mu, "labels": labels}
    return Check("garbling", not failures, numbers, witness)


def check_optimum_sufficiency(
    problem: DecisionProblem, rate: float, *, method: str = "blahut-arimoto", tol: float = 1e-10
) -> Check:
    r"""Claim (2): at a computed optimum with :math:`\lambda^* > 0`,
    :math:`I(X; M\mid\Psi,U)` vanishes within the certified tolerance
    :math:`(V^{\mathrm{up}} - V)/\lambda^* + 10^{-9}` bits (the last term for float rounding),
    with the certified value gap of either method."""
    sol = optimal_value(problem, rate, method=method, tol=tol)
    cond = psi_conditional_information(problem, sol.kernel)
    gap = sol.gap
    numbers = {
        "rate": float(rate),
        "value": sol.value,
        "upper": sol.upper,
        "multiplier": sol.multiplier,
        "cost": sol.cost,
        "psi_conditional_information": cond,
    }
    if not sol.multiplier > 1e-9:
        return Check(
            "optimum_sufficiency",
            False,
            numbers,
            {"failures": ["the rate does not bind (multiplier 0): the claim is vacuous"]},
        )
    bound = gap / sol.multiplier + 1e-9
    numbers["certified_tolerance"] = bound
    ok = cond <= bound
    witness = (
        None
        if ok
        else {
            "failures": ["I(X; M | Psi, U) exceeds the certified tolerance"],
            "kernel": sol.kernel,
        }
    )
    return Check("optimum_sufficiency", ok, numbers, witness)


def check_reconstruction_suboptimal(
    problem: DecisionProblem, rate: float, *, tol: float = 1e-10
) -> Check:
    r"""Claim (3), T1.C: the state-reconstructing code is strictly suboptimal at ``rate``.

    Strictness is certified: the optimum's *feasible* value exceeds the reconstruction value by
    more than ``tol``. Also reports the garble of the reconstruction code (same value, cost lower
    by :math:`I(X; \hat X \mid \Psi, U)`)."""
    sol = optimal_value(problem, rate, tol=tol)
    rec = reconstruction_code(problem, rate, tol=tol)
    g = garble(problem, rec.kernel)
    cond = psi_conditional_information(problem, rec.kernel)
    numbers = {
        "rate": float(rate),
        "optimal_value": sol.value,
        "reconstruction_value": rec.value,
        "shortfall": sol.value - rec.value,
        "reconstruction_cost": rec.cost,
        "reconstruction_psi_conditional_information": cond,
        "garbled_reconstruction_value": problem.code_value(g),
        "garbled_reconstruction_cost": problem.information_cost(g),
    }
    ok = sol.value - rec.value > tol
    witness = (
        None if ok else {"failures": ["reconstruction is not strictly worse"], "kernel": rec.kernel}
    )
    return Check("reconstruction_suboptimal", ok, numbers, witness)


def t1_report(params=None, *, recover: bool = True) -> dict:
    """Our T1 family numbers (:func:`enumerate.family_t1.evaluate`) and the paper's."""
    from enumerate import family_t1

    params = family_t1.T1Params() if params is None else params
    res = family_t1.evaluate(params, recover=recover)
    return {"ours": res, "paper": dict(family_t1.PAPER_T1)}


def configure_cli(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "T1: optimal versus state-reconstructing codes on the T1 family (our numbers, computed "
        "by certified Blahut-Arimoto, beside the paper's)."
    )
    parser.add_argument("--json", action="store_true", help="print the JSON summary only")
    parser.add_argument("--n-nuisance", type=int, default=2, help="nuisance values (default 2)")
    parser.add_argument("--class-prior", type=float, default=0.5, help="P(class = 1)")
    parser.add_argument("--safe-value", type=float, default=0.8, help="value of the safe action")
    parser.add_argument("--rate", type=float, default=None, help="bits (default: R0)")


def run_cli(args: argparse.Namespace) -> int:
    from enumerate import family_t1

    try:
        params = family_t1.T1Params(args.n_nuisance, args.class_prior, args.safe_value, args.rate)
    except ValueError as exc:
        print(f"error: {exc}")
        return 2
    report = t1_report(params)
    ours, paper = report["ours"], report["paper"]
    if args.json:
        print(json.dumps(ours.summary()))
        return 0
    ratio = ours.recover_rate / ours.rate if ours.rate > 0 else math.nan
    rows = [
        ("rate (bits)", ours.rate, None),
        ("optimal value", ours.optimal_value, paper["optimal_value"]),
        ("silent value", ours.silent_value, paper["silent_value"]),
        ("reconstruction value", ours.reconstruction_value, paper["reconstruction_value"]),
        ("waste fraction", ours.waste_fraction, paper["waste_fraction"]),
        ("recover rate (bits)", ours.recover_rate, None),
        ("recover rate / rate", ratio, paper["recover_rate_ratio"]),
        ("R0 = H(Psi) (bits)", ours.zero_loss_rate, None),
        ("H(X) (bits)", ours.state_entropy, None),
    ]
    print(f"T1 family {ours.family}: ours computed (certified Blahut-Arimoto), paper for reference")
    print(f"{'quantity':<24}{'ours':>12}{'paper':>12}")
    for name, value, ref in rows:
        ref_s = "" if ref is None else f"{ref:.4f}"
        print(f"{name:<24}{value:>12.4f}{ref_s:>12}")
    print(
        "(the paper's family is not published in full: its numbers are a reference, not a "
        "target; the waste fraction is a property of the parameters, see enumerate.sweep_t1)"
    )
    return 0
