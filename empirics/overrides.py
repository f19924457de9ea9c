"""``FIELD=VALUE`` overrides of a configuration, as the command line and transfer targets
write them: the value is read as JSON where it parses (``lr=1e-3`` a float, ``hidden=[64]``
a list, ``init=true`` a bool; Python's ``True`` and ``False`` are bools too), else kept as a
string (``init_codebook=letters``).

>>> field_value("lr=1e-3"), field_value("init_codebook=letters"), field_value("blind=False")
(('lr', 0.001), ('init_codebook', 'letters'), ('blind', False))

:func:`type_problem` then holds each value to its field's kind, so that a string never lands
in a bool or number field (where ``"False"`` would read as true).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

__all__ = ["field_value", "field_value_argument", "type_problem"]

#: Python's spellings of the bools, read as JSON's
_PYTHON_BOOLS = {"True": True, "False": False}

#: a field's kind (the type of its current value): the test a new value must pass, in words
_KINDS: dict[type, tuple[Any, str]] = {
    bool: (lambda v: isinstance(v, bool), "a bool (true or false)"),
    int: (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
    float: (lambda v: isinstance(v, int | float) and not isinstance(v, bool), "a number"),
    str: (lambda v: isinstance(v, str), "a string"),
}


def field_value(text: str) -> tuple[str, Any]:
    """``FIELD=VALUE`` as ``(field, value)``, the value read as JSON where it parses, else
    kept as a string; ValueError without an ``=``."""
    if "=" not in text:
        raise ValueError(f"expected FIELD=VALUE, got {text!r}")
    k, v = text.split("=", 1)
    if v in _PYTHON_BOOLS:
        return k, _PYTHON_BOOLS[v]
    try:
        value = json.loads(v)
    except json.JSONDecodeError:
        value = v
    return k, value


def type_problem(config: Any, overrides: Mapping[str, Any]) -> str | None:
    """What is wrong with giving ``config``'s fields these values, judged by each field's
    current value: a bool field takes a bool, an int field an int, a float field a number, a
    string field a string (fields of other kinds are not checked). None if nothing is.

    >>> import dataclasses
    >>> @dataclasses.dataclass(frozen=True)
    ... class C:
    ...     blind: bool = True
    ...     rate: float = 0.5
    >>> type_problem(C(), {"blind": "False"})
    "field 'blind' takes a bool (true or false), got the string 'False'"
    >>> type_problem(C(), {"rate": 1}) is None
    True
    """
    for name, value in overrides.items():
        rule = _KINDS.get(type(getattr(config, name, None)))
        if rule is not None and not rule[0](value):
            got = f"the string {value!r}" if isinstance(value, str) else repr(value)
            return f"field {name!r} takes {rule[1]}, got {got}"
    return None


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
