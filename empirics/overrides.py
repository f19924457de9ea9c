"""``FIELD=VALUE`` overrides of a configuration, as the command line and transfer targets
write them: the value is read as JSON where it parses (``lr=1e-3`` a float, ``hidden=[64]``
a list, ``init=true`` a bool), else kept as a string (``init_codebook=letters``).

>>> field_value("lr=1e-3"), field_value("init_codebook=letters")
(('lr', 0.001), ('init_codebook', 'letters'))
"""

from __future__ import annotations

import json
from typing import Any

__all__ = ["field_value", "field_value_argument"]


def field_value(text: str) -> tuple[str, Any]:
    """``FIELD=VALUE`` as ``(field, value)``, the value read as JSON where it parses, else
    kept as a string; ValueError without an ``=``."""
    if "=" not in text:
        raise ValueError(f"expected FIELD=VALUE, got {text!r}")
    k, v = text.split("=", 1)
    try:
        value = json.loads(v)
    except json.JSONDecodeError:
        value = v
    return k, value


def field_value_argument(text: str) -> tuple[str, Any]:
    """:func:`field_value` as an argparse ``type``: its error becomes a usage error (exit 2).

    >>> field_value_argument("hidden=[64]")
    ('hidden', [64])
    """
    import argparse

    try:
        return field_value(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
