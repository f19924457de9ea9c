"""The dispatcher of nested commands: ``prog NAME ARGS`` imports only ``NAME``'s module.

A command table maps each name to ``(dotted module, one-line help)``; the module exposes
``configure_cli(parser)`` and ``run_cli(args) -> int``. Importing a module only when its
command runs keeps ``ratebound solve`` free of JAX and ``ratebound arena`` free of cvxpy. The
top-level ``ratebound`` table is :data:`empirics.cli.COMMANDS`; ``ratebound theory`` uses the
same dispatcher for its theorem commands.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Mapping, Sequence

__all__ = ["dispatch"]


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
