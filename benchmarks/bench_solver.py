"""Benchmark: the exact Dec-POMDP solver on Dec-Tiger and the broadcast channel.

For each problem and horizon, :func:`theory.evaluate.solve` is run ``--repeat`` times on the
package's own constructor (Fraction model, so the optimum is also reported as an exact
rational); the table lists the optimum to full float digits, the exact rational, the published
value beside it (a reference column, never an input), the best and median wall time, and the
number of distinct clustered statistics the search expanded. Silent agents (no channel) unless
a row says otherwise; two rows add a 1-bit channel to Dec-Tiger for scale. Published values:
``../shared/design.md`` (Dec-Tiger h<=4, broadcast h<=4) and Oliehoek et al., JAIR 2013
(GMAA*-ICE tables; Dec-Tiger h=5).

Usage: ``.venv/bin/python benchmarks/bench_solver.py [--repeat 3] [--output PATH] [--replace]``.
Writes ``results/benchmarks/solver.txt`` atomically and refuses to replace an existing different
file unless ``--replace`` is given.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

from empirics.atomic import write_text_atomic
from theory.evaluate import solve
from theory.problems import broadcast_channel, dec_tiger

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUTPUT = REPO / "results" / "benchmarks" / "solver.txt"

#: (label, constructor, horizon, channel, published value or None)
CASES = [
    ("dec-tiger", dec_tiger, 2, (1, 1), "-4.000000"),
    ("dec-tiger", dec_tiger, 3, (1, 1), "5.190812"),
    ("dec-tiger", dec_tiger, 4, (1, 1), "4.802755"),
    ("dec-tiger", dec_tiger, 5, (1, 1), "7.026451"),
    ("broadcast", broadcast_channel, 2, (1, 1), "2.00"),
    ("broadcast", broadcast_channel, 3, (1, 1), "2.99"),
    ("broadcast", broadcast_channel, 4, (1, 1), "3.89"),
    ("broadcast", broadcast_channel, 5, (1, 1), None),
    ("dec-tiger", dec_tiger, 2, (2, 1), None),
    ("dec-tiger", dec_tiger, 3, (2, 1), None),
]


def run(repeat: int) -> str:
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    lines = [
        "Exact solver benchmark: theory.evaluate.solve (plan-time statistic DP, lossless "
        "clustering, POMDP-bound pruning)",
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, load average at start {load} (shared machine)",
        f"runs per row: {repeat}; 'published' is a reference column (peers' values), not an input",
        "",
        f"{'problem':<10} {'H':>2} {'channel':>7} {'optimum':>20} {'exact':>22} "
        f"{'published':>10} {'best s':>8} {'median s':>9} {'stats':>6}",
        "-" * 102,
    ]
    for label, build, horizon, channel, published in CASES:
        model = build(horizon=horizon, exact=True)
        if channel != (1, 1):
            model = model.with_channel(channel)
        times = []
        sol = None
        for _ in range(repeat):
            start = time.perf_counter()
            sol = solve(model)
            times.append(time.perf_counter() - start)
        assert sol is not None
        exact = sol.exact_value
        line = (
            f"{label:<10} {horizon:>2} {'x'.join(map(str, channel)):>7} "
            f"{float(exact):>20.12f} {str(exact):>22} {published or '-':>10} "
            f"{min(times):>8.3f} {statistics.median(times):>9.3f} {sol.stats['statistics']:>6}"
        )
        print(line, flush=True)
        lines.append(line)
    return "\n".join(lines) + "\n"


def write(text: str, path: Path, replace: bool) -> None:
    if path.exists() and path.read_text() != text and not replace:
        raise SystemExit(f"{path} exists with different contents; pass --replace to replace it")
    write_text_atomic(path, text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT)
    parser.add_argument("--replace", action="store_true")
    args = parser.parse_args(argv)
    text = run(args.repeat)
    write(text, args.output, args.replace)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
