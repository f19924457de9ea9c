"""Benchmark: brute-force protocol enumeration against direct Ĝ-orbit representatives.

Both methods solve the same problem on the same instance — find V* and the optimal set of a
sequential paired-target game (``enumerate.family_t3.SequentialPairedTargets``, memoryless
sender unless marked ``recall``) — with the same memoised recursion; they differ only in the
maps tried at each public history (all ``K^n`` maps, or the restricted-growth ones). Reported
per instance (alphabet K, horizon H, contexts C = number of public histories, |Ĝ| = (K!)^C):

* protocols in the instance and Ĝ-orbits (exact counts, computed without enumerating);
* for each method: items enumerated, wall time, items per second, and protocols *covered* per
  second (the representatives stand for their whole orbits);
* whether it finished within the time limit (default 60 s); instances whose predicted time
  (items / the method's measured rate) exceeds ``3 x limit`` are not started.

The speed-up on the largest instance both finish is compared with the goal |Ĝ|/2.

Usage: ``.venv/bin/python benchmarks/bench_t3_enumeration.py [--limit 60] [--output PATH]``.
Writes ``results/benchmarks/t3_enumeration.txt`` atomically and refuses to replace an existing
different file unless ``--replace`` is given.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

from empirics.atomic import write_text_atomic
from enumerate.family_t3 import SequentialPairedTargets
from enumerate.protocols import (
    count_representatives,
    count_trimmed,
    enumerate_representatives,
    enumerate_trimmed,
)

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUTPUT = REPO / "results" / "benchmarks" / "t3_enumeration.txt"

#: (K, H, recall) in increasing size
LADDER = [
    (2, 1, False),
    (3, 1, False),
    (4, 1, False),
    (2, 2, False),
    (3, 2, False),
    (2, 2, True),
    (4, 2, False),
    (5, 2, False),
    (2, 3, False),
]
# Not in the ladder: (3, 2, recall) — 1.7e7 orbits, but a child history with 16 reachable
# private values holds RGS(16, <=3) = 7.2e6 subtrees in the memo (about 2 GB), too much for
# the shared machine; (3, 3) — 3.4e13 orbits.


def run_method(game, method: str, limit: float) -> dict:
    """Enumerate with ``method`` until done or ``limit`` seconds; V* and #optimal found."""
    it = (enumerate_trimmed if method == "brute" else enumerate_representatives)(game, exact=False)
    best = None
    n_best = 0
    count = 0
    start = time.perf_counter()
    finished = True
    for v, _node in it:
        count += 1
        if best is None or v > best:
            best, n_best = v, 1
        elif v == best:
            n_best += 1
        if count & 0xFFFF == 0 and time.perf_counter() - start > limit:
            finished = False
            break
    seconds = time.perf_counter() - start
    return {"items": count, "seconds": seconds, "finished": finished, "n_best": n_best}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=float, default=60.0, help="seconds per run")
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT)
    parser.add_argument("--replace", action="store_true", help="replace an existing output")
    args = parser.parse_args(argv)
    if args.output.exists() and not args.replace:
        print(
            f"{args.output} exists; pass --replace to replace it or --output for a new file",
            file=sys.stderr,
        )
        return 2

    lines = [
        "T3 enumeration benchmark: brute force vs direct Ĝ-orbit representatives",
        f"machine: {platform.machine()} {platform.processor() or ''}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load average at start "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())} (shared machine)",
        f"time limit per run: {args.limit:.0f} s; family: sequential paired targets "
        "(4 targets per step)",
        "",
    ]
    header = (
        f"{'instance':<16} {'C':>3} {'|Ghat|':>10} {'protocols':>11} {'orbits':>10} "
        f"{'method':>6} {'items':>10} {'seconds':>8} {'items/s':>10} {'covered/s':>10} "
        f"{'done':>5}"
    )
    lines += [header, "-" * len(header)]
    print("\n".join(lines), flush=True)
    rate = {"brute": None, "reps": None}
    results = []
    for k, h, recall in LADDER:
        game = SequentialPairedTargets(h, k, recall=recall).game()
        contexts = sum(k**j for j in range(h))
        order = math.factorial(k) ** contexts
        n_protocols = count_trimmed(game) if not (recall and k > 2) else None
        n_orbits = count_representatives(game)
        name = f"K={k} H={h}" + (" recall" if recall else "")
        row = {"name": name, "K": k, "H": h, "C": contexts, "order": order}
        for method, items_total in (("brute", n_protocols), ("reps", n_orbits)):
            predicted = None
            if items_total is not None and rate[method]:
                predicted = items_total / rate[method]
            if items_total is None or (predicted is not None and predicted > 3 * args.limit):
                why = f"predicted {predicted:.3g} s" if predicted else "too large to count"
                line = (
                    f"{name:<16} {contexts:>3} {order:>10.3g} "
                    f"{_g(n_protocols):>11} {_g(n_orbits):>10} {method:>6} "
                    f"{'not run (' + why + ')':>48}"
                )
                row[method] = None
            else:
                res = run_method(game, "brute" if method == "brute" else "reps", args.limit)
                per_s = res["items"] / max(res["seconds"], 1e-9)
                rate[method] = per_s
                covered = (
                    per_s if method == "brute" else
                    (n_protocols / res["seconds"] if res["finished"] and n_protocols else None)
                )  # fmt: skip
                row[method] = dict(res, per_s=per_s)
                line = (
                    f"{name:<16} {contexts:>3} {order:>10.3g} {_g(n_protocols):>11} "
                    f"{_g(n_orbits):>10} {method:>6} {_g(res['items']):>10} "
                    f"{res['seconds']:>8.2f} {per_s:>10.3g} {_g(covered):>10} "
                    f"{'yes' if res['finished'] else 'NO':>5}"
                )
            lines.append(line)
            print(line, flush=True)
        row["protocols"] = n_protocols
        results.append(row)

    def finished(r, m):
        return r.get(m) is not None and r[m]["finished"]

    def size(r):
        return r["protocols"] or float("inf")

    largest = {m: max((r for r in results if finished(r, m)), key=size) for m in ("brute", "reps")}
    shared = [r for r in results if finished(r, "brute") and finished(r, "reps")]
    lines.append("")
    for m, label in (("brute", "brute force"), ("reps", "representatives")):
        r = largest[m]
        lines.append(
            f"largest instance finished in {args.limit:.0f} s by {label}: {r['name']} "
            f"(alphabet {r['K']}, horizon {r['H']}, {r['C']} contexts, "
            f"{_g(r['protocols'])} protocols) in {r[m]['seconds']:.2f} s"
        )
    if shared:
        r = max(shared, key=size)
        speedup = r["brute"]["seconds"] / r["reps"]["seconds"]
        goal = r["order"] / 2
        lines.append(
            f"largest shared instance {r['name']}: brute {r['brute']['seconds']:.2f} s, "
            f"representatives {r['reps']['seconds']:.3f} s, speed-up {speedup:.0f}x; goal "
            f"|Ghat|/2 = {goal:.0f}x: {'met' if speedup >= goal else 'NOT met'}"
        )
        for r in shared:
            s = r["brute"]["seconds"] / max(r["reps"]["seconds"], 1e-9)
            lines.append(
                f"  {r['name']:<14} speed-up {s:10.1f}x   |Ghat|/2 = {r['order'] / 2:g}"
                + ("   (both under 10 ms: timer noise)" if r["brute"]["seconds"] < 0.01 else "")
            )
    if any(
        r["brute"]["seconds"] >= 0.01
        and r["brute"]["seconds"] / max(r["reps"]["seconds"], 1e-9) < r["order"] / 2
        for r in shared
    ):
        lines += [
            "note: where the speed-up falls short of |Ghat|/2 the time goes to evaluating the",
            "maps at the last histories (many reachable private values, few protocols per map);",
            "the brute force's memo shares those subtree lists between the K! relabelings of the",
            "map above them, so there the representatives save only about K! per history.",
        ]
    text = "\n".join(lines) + "\n"
    print("\n".join(lines[len(lines) - (len(shared) + 4) :]))
    write_text_atomic(args.output, text)
    print(f"wrote {args.output}")
    return 0


def _g(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.3g}"
    return f"{x:.3g}" if x >= 10**7 else str(x)


if __name__ == "__main__":
    sys.exit(main())
