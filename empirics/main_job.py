"""``ratebound main``: the embedded default job, on the CPU.

In order: the exact optima of the two standard problems built by the package's own
constructors (beside their published values), the three theorem tables (``ratebound theory
t1``, ``t2``, ``t3``), and a short scripted run of the uncoupled arena (the no-channel floor
and the informed receiver, ``ratebound arena floor``). Each part is the same code path as its
own command; this only strings them together with headings.
"""

from __future__ import annotations

import argparse
import time

from empirics.cli import COMMANDS
from empirics.subcommands import dispatch

#: Published optimal finite-horizon values (peers' results, not ours), for comparison only.
PUBLISHED = {
    ("dec_tiger", 2): -4.000000,
    ("dec_tiger", 3): 5.190812,
    ("broadcast_channel", 2): 2.00,
    ("broadcast_channel", 3): 2.99,
}


def configure_cli(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--episodes", type=int, default=64, help="episodes of the scripted arena run (default 64)"
    )
    parser.add_argument("--skip-arena", action="store_true", help="theory only")


def exact_optima_table() -> str:
    """Solve Dec-Tiger and the broadcast channel at h = 2, 3 and format them beside the
    published optima."""
    from theory import problems
    from theory.evaluate import solve

    lines = [f"{'problem':<18} {'h':>2} {'ours':>11} {'published':>10} {'seconds':>8}"]
    for (name, horizon), published in PUBLISHED.items():
        model = getattr(problems, name)(horizon=horizon)
        start = time.perf_counter()
        value = float(solve(model).exact_value)
        seconds = time.perf_counter() - start
        lines.append(f"{name:<18} {horizon:>2} {value:>11.6f} {published:>10.6f} {seconds:>8.3f}")
    return "\n".join(lines)


def _heading(text: str) -> None:
    print(f"\n== {text} " + "=" * max(0, 76 - len(text)), flush=True)


def run_cli(args: argparse.Namespace) -> int:
    if args.episodes < 1:
        raise SystemExit("ratebound main: --episodes must be at least 1")
    _heading("Exact optima of the standard problems (own constructors)")
    print(exact_optima_table(), flush=True)
    status = 0
    for theorem in ("t1", "t2", "t3"):
        _heading(f"Theory {theorem.upper()}")
        status |= dispatch(COMMANDS, ["theory", theorem], "ratebound", "")
    if not args.skip_arena:
        _heading("Scripted run of the uncoupled arena (CPU)")
        episodes = str(args.episodes)
        status |= dispatch(COMMANDS, ["arena", "floor", "--episodes", episodes], "ratebound", "")
        status |= dispatch(
            COMMANDS,
            ["arena", "informed", "--arena", "uav_ugv", "--episodes", episodes],
            "ratebound",
            "",
        )
    return status
