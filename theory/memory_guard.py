"""A memory limit for the exact solver and the ``.dpomdp`` reader: estimate, then refuse.

Both the reader (model tables, from the sizes in a file's header) and the solver (the tables
of joint decision rules at each node of its search, from the numbers of types) estimate the
bytes an allocation needs before making it, and raise :class:`MemoryLimitError` -- naming the
estimate, what it is for and the limit -- where it exceeds the limit, instead of letting numpy
fail with a ``MemoryError`` part way through.

>>> parse_size("4G"), parse_size("512M"), parse_size("1.5GiB"), parse_size("1000")
(4294967296, 536870912, 1610612736, 1000)
>>> format_size(3 * 2**30)
'3.0 GiB'
>>> check_memory(2**20, 2**30, "a table")
>>> check_memory(2**31, 2**30, "a table")
Traceback (most recent call last):
...
theory.memory_guard.MemoryLimitError: a table needs about 2.0 GiB, over the memory limit of 1.0 GiB
"""

from __future__ import annotations

import re

__all__ = [
    "DEFAULT_MAX_MEMORY",
    "MemoryLimitError",
    "check_memory",
    "format_size",
    "parse_size",
]

#: The default limit: 4 GiB.
DEFAULT_MAX_MEMORY = 4 * 2**30

_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+)\s*([KMGT]?)(?:I?B)?\s*$", re.IGNORECASE)


class MemoryLimitError(MemoryError):
    """An allocation estimated to exceed the memory limit; the message names both."""


def parse_size(text: str) -> int:
    """Bytes in ``text``: a number with an optional binary unit K, M, G, T (``KiB``/``KB``
    alike, powers of 1024); raises ValueError otherwise."""
    m = _SIZE.match(text)
    if m is None:
        raise ValueError(f"cannot read {text!r} as a memory size (e.g. 4G, 512M, 1000000)")
    return int(float(m.group(1)) * _UNITS[m.group(2).upper()])


def format_size(n: float) -> str:
    """``n`` bytes in the largest binary unit that keeps it at least one."""
    for unit in ("TiB", "GiB", "MiB", "KiB"):
        scale = _UNITS[unit[0]]
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{int(n)} B"


def check_memory(nbytes: float, limit: float | None, what: str) -> None:
    """Raise :class:`MemoryLimitError` when ``nbytes`` exceeds ``limit`` (``None``: no
    limit)."""
    if limit is not None and nbytes > limit:
        raise MemoryLimitError(
            f"{what} needs about {format_size(nbytes)}, over the memory limit of "
            f"{format_size(limit)}"
        )
