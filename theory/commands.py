"""``ratebound solve PATH --horizon H [--discount G] [--json]``: the exact optimum of a file.

Reads a ``.dpomdp`` file (:mod:`theory.dpomdp_format`), solves it exactly at horizon ``H``
(:func:`theory.evaluate.solve`) with the file's discount unless ``--discount`` overrides it, and
prints the value, the horizon and the seconds the solver took (including the exact
re-evaluation of the optimal policy; tables are read as Fractions when the file's rows sum to one
exactly, else as floats) -- as one JSON object with
``--json``: ``{"value": ..., "horizon": H, "seconds": ...}``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

__all__ = ["configure_cli", "run_cli"]


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ratebound solve``."""
    parser.add_argument("path", help="a .dpomdp file (MADP format)")
    parser.add_argument("--horizon", type=int, required=True, help="decision steps H >= 1")
    parser.add_argument(
        "--discount", type=float, default=None, help="override the file's discount (in [0, 1])"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run_cli(args: argparse.Namespace) -> int:
    """Solve and print; returns 0, or 2 with a message on stderr for a bad file or argument."""
    from theory.decpomdp import DecPOMDPError
    from theory.dpomdp_format import DpomdpSyntaxError, read_dpomdp
    from theory.evaluate import solve

    try:
        try:
            # Exact (Fraction) tables when the file's rows sum to one exactly: the returned
            # policy is then evaluated in exact arithmetic; the search itself is float64.
            model = read_dpomdp(args.path, horizon=args.horizon, exact=True)
        except DecPOMDPError:
            model = read_dpomdp(args.path, horizon=args.horizon)
        if args.discount is not None:
            model = model.with_discount(args.discount)
    except (OSError, DpomdpSyntaxError, DecPOMDPError, TypeError) as exc:
        print(f"ratebound solve: {exc}", file=sys.stderr)
        return 2
    start = time.perf_counter()
    solution = solve(model)
    seconds = time.perf_counter() - start
    # The value of the returned policy, re-evaluated by forward propagation (exact_value).
    value = float(solution.exact_value)
    record = {"value": value, "horizon": model.horizon, "seconds": seconds}
    if args.json:
        print(json.dumps(record))
    else:
        print(
            f"{model.name}: optimal value {value:.6f} at horizon {model.horizon} "
            f"(discount {model.discount}), {seconds:.3f} s"
        )
    return 0
