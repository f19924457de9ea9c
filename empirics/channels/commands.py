"""``ratebound channels [--json]``: every channel condition and its configured rate."""

from __future__ import annotations

import argparse
import json


def configure_cli(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print {condition: {bits: rate}}")


def run_cli(args: argparse.Namespace) -> int:
    from empirics.channels.registry import rate_table

    table = rate_table()
    if args.json:
        print(json.dumps(table))
        return 0
    print(f"{'condition':<14} bits/decision")
    for name, row in table.items():
        bits = row["bits"]
        shown = "excluded from the rate axis" if bits is None else f"{bits:.3f}"
        print(f"{name:<14} {shown}")
    return 0
