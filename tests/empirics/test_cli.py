"""empirics.cli: the lazy dispatcher behind the ``ratebound`` console script."""

from __future__ import annotations

import sys

import pytest

from empirics import cli


def test_every_registered_command_module_has_the_command_protocol():
    """Each registered module defines configure_cli and run_cli (imported here, not at start)."""
    import importlib

    for name, (module_name, _) in cli.COMMANDS.items():
        module = importlib.import_module(module_name)
        assert callable(module.configure_cli), name
        assert callable(module.run_cli), name


def test_unknown_command_is_refused_with_the_choices(capsys):
    """An unknown command exits with argparse's usage error naming the valid choices."""
    with pytest.raises(SystemExit) as exc:
        cli.main(["no-such-command"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_theory_commands_do_not_import_jax():
    """Dispatch is lazy: running ``ratebound solve --help`` leaves JAX unimported."""
    import subprocess

    code = (
        "import sys\n"
        "from empirics import cli\n"
        "try:\n    cli.main(['solve', '--help'])\nexcept SystemExit:\n    pass\n"
        "print('jax' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "False"


def test_dispatch_reports_usage_errors_on_stderr_with_status_2(capsys, monkeypatch):
    """A command's usage check, and a run_cli that raises SystemExit with a message, both end
    as that message on stderr with exit status 2 and nothing on stdout, before (for the check)
    the command runs; a SystemExit carrying a status passes through unchanged."""
    import argparse
    import types

    ran = []
    module = types.ModuleType("fake_command")

    def configure_cli(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--x", type=int, default=0)

    def run_cli(args: argparse.Namespace) -> int:
        ran.append(args.x)
        if args.x == 1:
            raise SystemExit("fake: --x must not be 1")
        if args.x == 3:
            raise SystemExit(3)
        print("ran")
        return 0

    module.configure_cli, module.run_cli = configure_cli, run_cli
    monkeypatch.setitem(sys.modules, "fake_command", module)
    commands = {"fake": ("fake_command", "a test command")}
    checks = {"fake": lambda args: "--x must be >= 0" if args.x < 0 else None}
    assert cli.dispatch(commands, ["fake", "--x", "-1"], "prog", "", checks) == 2
    assert capsys.readouterr() == ("", "prog fake: error: --x must be >= 0\n") and ran == []
    assert cli.dispatch(commands, ["fake", "--x", "1"], "prog", "", checks) == 2
    assert capsys.readouterr() == ("", "fake: --x must not be 1\n")
    with pytest.raises(SystemExit) as stop:
        cli.dispatch(commands, ["fake", "--x", "3"], "prog", "", checks)
    assert stop.value.code == 3
    assert cli.dispatch(commands, ["fake"], "prog", "", checks) == 0
    assert capsys.readouterr().out == "ran\n" and ran == [1, 3, 0]
