"""The docstring examples of the experiments and analysis modules (and of the warm-start
parts, the CPU-hang guard, provenance, atomic writes and the toy arena's silence bound) hold."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "empirics.experiments.ledger",
    "empirics.experiments.specs",
    "empirics.experiments.sweep",
    "empirics.experiments.commands",
    "empirics.analysis.stats",
    "empirics.analysis.crossplay",
    "empirics.analysis.semantics",
    "empirics.analysis.targets",
    "empirics.analysis.readme_block",
    "empirics.ppo.warm_parts",
    "empirics.host_cores",
    "empirics.provenance",
    "empirics.atomic",
    "empirics.overrides",
    "empirics.arenas.toy",
    "empirics.analysis.silent_ceiling",
    "empirics.analysis.pivot",
    "empirics.analysis.tour",
    "empirics.scripted",
    "empirics.arenas.commands",
]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    """Every example in the module's docstrings gives the stated output."""
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
