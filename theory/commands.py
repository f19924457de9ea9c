"""``ratebound solve PATH --horizon H [--discount G] [--max-memory SIZE] [--json]``.

Reads a ``.dpomdp`` file (or ``.dpomdp.gz``; :mod:`theory.dpomdp_format`) in float64, solves it
exactly at horizon ``H`` (:func:`theory.evaluate.solve`) with the file's discount unless
``--discount`` overrides it, and prints the value of the optimal joint policy, the horizon and
the seconds taken -- as one JSON object with ``--json``:
``{"value": ..., "horizon": H, "seconds": ..., "exact": true|false}``.

The exact pass: where the file's tables are small enough to hold as Fractions (at most
:data:`EXACT_ENTRIES` entries) and its rows sum to one exactly, the file is read a second
time in exact arithmetic and the returned policy is evaluated on that model in Fractions
(``"exact": true``); otherwise the value is the policy's float64 evaluation. Either way it
must agree with the search's own value, or the command fails.

Exit status: 0 solved; 2 a bad argument or file (one line on stderr naming the file, line or
byte); 1 the solve would need more than ``--max-memory`` (default 4 GiB), refused before the
allocation with the estimate and the limit on stderr. A file that looks cut short (no final
newline) is solved with a one-line warning on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from fractions import Fraction

__all__ = ["EXACT_ENTRIES", "configure_cli", "run_cli"]

#: Largest S*A0*A1*S + A0*A1*S*O0*O1 (transition plus observation entries) read again as
#: Fractions for the exact evaluation of the optimal policy.
EXACT_ENTRIES = 50_000


def _size(text: str) -> int:
    from theory.memory_guard import parse_size

    try:
        return parse_size(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``ratebound solve``."""
    parser.add_argument("path", help="a .dpomdp file (MADP format), or .dpomdp.gz")
    parser.add_argument("--horizon", type=int, required=True, help="decision steps H >= 1")
    parser.add_argument(
        "--discount", type=float, default=None, help="override the file's discount (in [0, 1])"
    )
    parser.add_argument(
        "--max-memory",
        type=_size,
        default="4G",
        metavar="SIZE",
        help="refuse a solve estimated to need more memory (e.g. 4G, 512M; default 4G)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _exact_entries(model) -> int:
    S, (A0, A1), (O0, O1) = model.n_states, model.n_actions, model.n_observations
    return S * A0 * A1 * S + A0 * A1 * S * O0 * O1


def run_cli(args: argparse.Namespace) -> int:
    """Solve and print; see the module docstring for the exit status."""
    from theory.decpomdp import DecPOMDPError
    from theory.dpomdp_format import DpomdpSyntaxError, DpomdpTruncationWarning, read_dpomdp
    from theory.evaluate import expected_return, solve
    from theory.memory_guard import MemoryLimitError

    def fail(message: str, code: int) -> int:
        print(f"ratebound solve: {message}", file=sys.stderr)
        return code

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", DpomdpTruncationWarning)
            model = read_dpomdp(args.path, horizon=args.horizon, max_memory=args.max_memory)
        for w in caught:
            print(f"ratebound solve: warning: {w.message}", file=sys.stderr)
        if args.discount is not None:
            model = model.with_discount(args.discount)
    except MemoryLimitError as exc:
        return fail(str(exc), 1)
    except (OSError, DpomdpSyntaxError, DecPOMDPError, TypeError) as exc:
        return fail(str(exc), 2)
    start = time.perf_counter()
    try:
        solution = solve(model, max_memory=args.max_memory)
    except MemoryLimitError as exc:
        return fail(f"{model.name} at horizon {model.horizon}: {exc} (see --max-memory)", 1)
    value, exact = solution.exact_value, False
    if _exact_entries(model) <= EXACT_ENTRIES:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DpomdpTruncationWarning)
                exact_model = read_dpomdp(args.path, horizon=args.horizon, exact=True)
        except DecPOMDPError:
            exact_model = None  # rows sum to one only within the float tolerance
        if exact_model is not None:
            if args.discount is not None:
                exact_model = exact_model.with_discount(Fraction(repr(args.discount)))
            value, exact = expected_return(exact_model, solution.policies), True
            if abs(float(value) - solution.value) > 1e-6 * max(1.0, abs(solution.value)):
                raise RuntimeError(
                    f"{model.name}: search value {solution.value!r} but the exact evaluation "
                    f"of the returned policy is {float(value)!r}"
                )
    seconds = time.perf_counter() - start
    record = {"value": float(value), "horizon": model.horizon, "seconds": seconds, "exact": exact}
    if args.json:
        print(json.dumps(record))
    else:
        how = "exact" if exact else "float64"
        print(
            f"{model.name}: optimal value {float(value):.6f} at horizon {model.horizon} "
            f"(discount {model.discount}; {how} evaluation), {seconds:.3f} s"
        )
    return 0
