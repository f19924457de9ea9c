"""Benchmark scripts are files, not modules of the package: each test module names its script
in ``SCRIPT``, and the ``bench`` fixture loads that file fresh as a module."""

from __future__ import annotations

import importlib.util

import pytest


@pytest.fixture
def bench(request):
    """The script at the test module's ``SCRIPT``, executed as a new module."""
    path = request.module.SCRIPT
    spec = importlib.util.spec_from_file_location(f"benchmark_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
