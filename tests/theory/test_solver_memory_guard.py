"""Tests of theory.memory_guard: sizes read and written, and the refusal message."""

from __future__ import annotations

import doctest

import pytest

import theory.memory_guard as module
from theory.evaluate import solve
from theory.memory_guard import MemoryLimitError, parse_size
from theory.problems import dec_tiger


def test_docstring_examples():
    """The module's docstring examples hold."""
    assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0


@pytest.mark.parametrize("text", ["", "G", "4X", "-1G", "1e9"])
def test_bad_sizes_are_refused(text):
    """Text that is not a non-negative number with an optional K/M/G/T unit is refused."""
    with pytest.raises(ValueError, match="as a memory size"):
        parse_size(text)


def test_solver_refuses_before_allocating():
    """The solver refuses Dec-Tiger h=9 under a 64 MiB limit, naming the step, the types and
    rules and the limit; without the limit the same search at h=3 is unaffected."""
    with pytest.raises(MemoryLimitError, match=r"step \d+ of 9 .* joint decision rules.*64.0 MiB"):
        solve(dec_tiger(horizon=9), max_memory=64 * 2**20)
    assert solve(dec_tiger(horizon=3), max_memory=64 * 2**20).value == pytest.approx(5.1908125)
