"""The ``ratebound`` command line.

Subcommands are registered by dotted module name and imported only when used, so
``ratebound solve`` never pays for importing JAX and ``ratebound arena`` never pays for cvxpy.
A command module exposes ``configure_cli(parser)`` (adds its arguments or sub-subcommands)
and ``run_cli(args) -> int``.

Every command follows one convention for bad input: a one-line error on stderr, and exit
status 2 for a usage error (argparse's own, a dispatcher's ``checks``, or a ``run_cli`` that
raises ``SystemExit`` with its message), so that stdout carries only the command's output
(``--json``: only JSON).
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence

from empirics.subcommands import dispatch

#: command -> (module implementing it, one-line help)
COMMANDS: Mapping[str, tuple[str, str]] = {
    "main": ("empirics.main_job", "the embedded default: theory tables and a scripted arena run"),
    "solve": ("theory.commands", "exact optimum of a .dpomdp file at a horizon"),
    "theory": ("proofs_checks.commands", "the exact theorem tables: t1, t2, t3"),
    "arena": ("empirics.arenas.commands", "arena spec, scripted floor, render, benchmark"),
    "channels": ("empirics.channels.commands", "every channel condition and its rate in bits"),
    "train": ("empirics.ppo.commands", "train one condition on one arena over seeds"),
    "sweep": ("empirics.experiments.commands", "run or plan the paper's experiment specs"),
    "crossplay": ("empirics.analysis.crossplay_commands", "cross-play of a finished run's seeds"),
    "transfer": (
        "empirics.analysis.transfer_commands",
        "a finished run's agents under fresh channels, before training",
    ),
    "targets": (
        "empirics.analysis.targets_commands",
        "held-out episodes per target, and how many targets each seed solves",
    ),
    "report": ("empirics.analysis.commands", "regenerate results/REPORT.md from the ledger"),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ratebound`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    return dispatch(COMMANDS, argv, "ratebound", "Rate-limited multi-agent communication.")


if __name__ == "__main__":
    sys.exit(main())
