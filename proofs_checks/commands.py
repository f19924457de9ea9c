"""``ratebound theory t1|t2|t3``: the exact theorem tables, each beside the paper's values."""

from __future__ import annotations

import argparse

from empirics.cli import dispatch

THEOREMS = {
    "t1": ("proofs_checks.t1", "T1: advantage sufficiency, optimal vs state-reconstructing codes"),
    "t2": ("proofs_checks.t2", "T2: compression loss against horizon, fitted exponents"),
    "t3": ("proofs_checks.t3", "T3: identifiability table and G vs G-hat orbit counts"),
}


def configure_cli(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("theorem", choices=sorted(THEOREMS))
    parser.add_argument("rest", nargs=argparse.REMAINDER, help="arguments of the theorem command")


def run_cli(args: argparse.Namespace) -> int:
    return dispatch(THEOREMS, [args.theorem, *args.rest], "ratebound theory", __doc__)
