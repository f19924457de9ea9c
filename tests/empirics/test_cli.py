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
