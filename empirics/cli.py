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

import argparse
import importlib
import sys
from collections.abc import Callable, Mapping, Sequence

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


def dispatch(
    commands: Mapping[str, tuple[str, str]],
    argv: Sequence[str],
    prog: str,
    description: str,
    checks: Mapping[str, Callable[[argparse.Namespace], str | None]] | None = None,
) -> int:
    """Parse ``argv[0]`` as a command name, import only its module, and run it.

    ``checks[command](args)``, where given, returns a usage error of the parsed arguments (or
    None) before the command runs; it and a ``SystemExit`` carrying a message out of
    ``run_cli`` are printed on stderr with exit status 2.
    """
    parser = argparse.ArgumentParser(prog=prog, description=description)
    names = "\n".join(f"  {name:<10} {help_}" for name, (_, help_) in commands.items())
    parser.epilog = "commands:\n" + names
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("command", choices=sorted(commands), metavar="command")
    if not argv or argv[0] in ("-h", "--help"):
        parser.print_help()
        return 0 if argv else 2
    head = parser.parse_args(argv[:1])
    module_name, help_ = commands[head.command]
    module = importlib.import_module(module_name)
    sub = argparse.ArgumentParser(prog=f"{prog} {head.command}", description=help_)
    module.configure_cli(sub)
    args = sub.parse_args(argv[1:])
    check = (checks or {}).get(head.command)
    problem = check(args) if check is not None else None
    if problem is not None:
        print(f"{prog} {head.command}: error: {problem}", file=sys.stderr)
        return 2
    try:
        return int(module.run_cli(args) or 0)
    except SystemExit as stop:
        if not isinstance(stop.code, str):  # argparse's exit, or a status: as it is
            raise
        print(stop.code, file=sys.stderr)
        return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ratebound`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    return dispatch(COMMANDS, argv, "ratebound", "Rate-limited multi-agent communication.")


if __name__ == "__main__":
    sys.exit(main())
