"""``ratebound theory t1|t2|t3``: the exact theorem tables, each beside the paper's values.

Bad parameters are usage errors (stderr, exit status 2) before any table is computed, so a
``--json`` stdout is only ever JSON.
"""

from __future__ import annotations

import argparse

from empirics.subcommands import dispatch

THEOREMS = {
    "t1": ("proofs_checks.t1", "T1: advantage sufficiency, optimal vs state-reconstructing codes"),
    "t2": ("proofs_checks.t2", "T2: compression loss against horizon, fitted exponents"),
    "t3": ("proofs_checks.t3", "T3: identifiability table and G vs G-hat orbit counts"),
}


def t1_problem(args: argparse.Namespace) -> str | None:
    """Why T1's family cannot take the parsed parameters (``T1Params``' own checks), or None."""
    from enumerate import family_t1

    try:
        family_t1.T1Params(args.n_nuisance, args.class_prior, args.safe_value, args.rate)
    except ValueError as exc:
        return str(exc)
    return None


#: theorem -> the usage check of its parsed arguments, run before it computes anything
CHECKS = {"t1": t1_problem}


def configure_cli(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("theorem", choices=sorted(THEOREMS))
    parser.add_argument("rest", nargs=argparse.REMAINDER, help="arguments of the theorem command")


def run_cli(args: argparse.Namespace) -> int:
    return dispatch(THEOREMS, [args.theorem, *args.rest], "ratebound theory", __doc__, CHECKS)
