"""``ratebound report``: regenerate ``results/REPORT.md`` and its figures from the ledger.

Runs on the CPU from committed files only: the ledger (``results/ledger.jsonl``), the
cross-play outcomes (``results/crossplay/``) and the self-play rollouts
(``results/rollouts/``). Nothing is trained or invented; a condition without records says so.

The ledger must exist, and a report built from more records than the ledger holds is kept
unless ``--force`` is given (:func:`empirics.analysis.report.write_report`): a mistyped
``--ledger`` is an error, never a report of empty tables.

The README's "results at a glance" block (``RESULTS/../README.md``, the repository's front page
for the default results directory) is rewritten from the same ledger
(:mod:`empirics.analysis.readme_block`); a README without that file is left alone.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from empirics.experiments.ledger import LedgerError, default_ledger_path


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Add the ``report`` options."""
    parser.add_argument(
        "--ledger", default=str(default_ledger_path()), help="ledger path (must exist)"
    )
    parser.add_argument(
        "--results",
        default=str(default_ledger_path().parent),
        help="results directory (rollouts, cross-play, figures)",
    )
    parser.add_argument("--out", default=None, help="report path (default RESULTS/REPORT.md)")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    parser.add_argument("--n-boot", type=int, default=10_000, help="bootstrap draws")
    parser.add_argument(
        "--no-channel-rates",
        action="store_true",
        help="do not import the channel registry (JAX) for the rate column",
    )
    parser.add_argument(
        "--readme",
        default=None,
        help="README whose results block is rewritten (default RESULTS/../README.md, if present)",
    )
    parser.add_argument("--print", action="store_true", help="also print the report")
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace a report even if it was built from more records than the ledger holds",
    )


def run_cli(args) -> int:
    """Write the report; returns the exit status."""
    from empirics.analysis.readme_block import replace_block, update_readme
    from empirics.analysis.report import write_report
    from empirics.experiments.ledger import Ledger

    readme = Path(args.readme) if args.readme else Path(args.results).parent / "README.md"
    if args.readme or readme.exists():
        try:  # its markers are checked before any work
            replace_block(readme.read_text(encoding="utf-8"), "")
        except (OSError, ValueError) as err:
            print(f"ratebound report: error: {readme}: {err}", file=sys.stderr)
            return 2
    else:
        readme = None
    try:
        out, figs = write_report(
            Path(args.ledger),
            Path(args.results),
            out=None if args.out is None else Path(args.out),
            figures=not args.no_figures,
            n_boot=args.n_boot,
            rates=not args.no_channel_rates,
            force=args.force,
        )
    except (LedgerError, FileExistsError, ValueError) as err:
        print(f"ratebound report: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {out}" + (f" and {len(figs)} figures" if figs else ""))
    if readme is not None:
        changed = update_readme(readme, Ledger(args.ledger).records())
        print(f"{'updated' if changed else 'kept'} the results block of {readme}")
    if args.print:
        print(out.read_text(encoding="utf-8"))
    return 0
