"""``ratebound targets``: held-out episodes per target, and what each record's success names.

``ratebound targets --arena bimanual_pc --seeds 0-24`` draws every seed's held-out episodes as
the trainer does, checks that episodes of one target begin identically, and writes the
per-target counts to ``results/held_out_targets.json`` (merged with what is there; a count
that differs from a stored one is refused, never overwritten). With the ledger it then
prints, per condition, how many targets each seed's team solves
(:mod:`empirics.analysis.targets`). The report reads the same file. The ledger must exist
(a typo in ``--ledger`` is an error before anything is drawn, not an empty decomposition).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from empirics.analysis.targets import read_counts
from empirics.atomic import write_text_atomic
from empirics.experiments.ledger import Ledger, LedgerError, default_ledger_path
from empirics.experiments.specs import PAPER_ARENAS

DEFAULT_OUT = Path("results") / "held_out_targets.json"
#: the paper's contact arenas, partial then rigid: the uncoupled arena's goals are jittered
#: within their sector, so its success does not decompose by target
DEFAULT_ARENAS: tuple[str, ...] = PAPER_ARENAS[1:]


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Add the ``targets`` options."""
    parser.add_argument(
        "--arena",
        action="append",
        default=None,
        help=f"arena (repeatable; default: {' and '.join(DEFAULT_ARENAS)})",
    )
    parser.add_argument("--seeds", default="0-24", help="e.g. 0-24 or 0,3,5 (default 0-24)")
    parser.add_argument("--episodes", type=int, default=128, help="held-out episodes per seed")
    parser.add_argument(
        "--out", default=str(DEFAULT_OUT), help=f"counts file (default {DEFAULT_OUT})"
    )
    parser.add_argument(
        "--ledger", default=None, help="ledger to decompose (default results/ledger.jsonl)"
    )


def merge_counts(
    stored: dict[str, Any], arena: str, episodes: int, counts: dict[int, list[int]]
) -> dict[str, Any]:
    """``stored`` with ``counts`` of ``arena`` at ``episodes`` added.

    Raises
    ------
    ValueError
        A seed's stored counts differ from the new ones (the file is left as it was).
    """
    out = json.loads(json.dumps(stored))
    entry = out.setdefault(arena, {}).setdefault(str(episodes), {})
    for seed, c in counts.items():
        old = entry.get(str(seed))
        if old is not None and list(old) != list(c):
            raise ValueError(
                f"{arena} seed {seed} ({episodes} episodes): stored counts {old} differ from "
                f"the ones drawn now {c}; the file is left as it was"
            )
        entry[str(seed)] = list(c)
    out[arena][str(episodes)] = dict(sorted(entry.items(), key=lambda kv: int(kv[0])))
    return out


def run_cli(args: argparse.Namespace) -> int:
    """Draw, store and decompose; returns the exit status."""
    from empirics.analysis.targets import held_out_counts
    from empirics.analysis.transfer_commands import parse_seeds
    from empirics.arenas.commands import import_mjx_quietly

    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as err:
        print(f"ratebound targets: error: {err}", file=sys.stderr)
        return 2
    if args.episodes < 1:
        print("ratebound targets: error: --episodes must be >= 1", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        doc = read_counts(out)
    except (ValueError, json.JSONDecodeError) as err:
        print(f"ratebound targets: error: {out}: {err}", file=sys.stderr)
        return 2
    try:
        records = _records(args.ledger)
    except LedgerError as err:  # a missing ledger among them
        print(f"ratebound targets: error: {err}", file=sys.stderr)
        return 2
    import_mjx_quietly()
    for arena in args.arena or DEFAULT_ARENAS:
        try:
            counts = held_out_counts(arena, seeds, episodes=args.episodes)
            doc = merge_counts(doc, arena, args.episodes, counts)
        except (ValueError, KeyError) as err:
            print(f"ratebound targets: error: {err}", file=sys.stderr)
            return 2
        print(f"{arena}: counts of {len(seeds)} seeds x {args.episodes} episodes")
    write_text_atomic(out, json.dumps(doc, indent=1, sort_keys=True) + "\n")
    print(f"wrote {out}")
    for line in decomposition_lines(doc, records):
        print(line)
    return 0


def _records(ledger: str | None) -> list[dict[str, Any]]:
    """The records of ``ledger`` (default ``results/ledger.jsonl``), which must exist."""
    path = Path(ledger) if ledger else default_ledger_path()
    return list(Ledger(path, must_exist=True).records())


def decomposition_lines(doc: dict[str, Any], records: list[dict[str, Any]]) -> list[str]:
    """One line per (spec, arena, condition): seeds by the number of targets solved."""
    from empirics.analysis.targets import summarise_conditions

    lines = []
    for (spec, arena, cond), sm in summarise_conditions(doc, records).items():
        hist = " ".join(f"{k}:{v}" for k, v in sm["histogram"].items())
        lines.append(
            f"{spec}/{arena}/{cond}: n {sm['n']}, success {sm['success']:.3f}, targets solved "
            f"{sm['solved_share_low']:.3f}-{sm['solved_share_high']:.3f} of 4; seeds by |S| {hist}"
        )
    return lines
