"""How the report writes numbers, intervals, p-values and arena names in a table cell.

A missing or non-finite value reads "—" everywhere:

>>> number(0.12345), number(0.5, sign=True), number(float("nan"))
('0.123', '+0.500', '—')
>>> plus_minus(0.5, 0.04), p_value(0.0004), interval(0.5, 0.4, 0.6)
('0.500 ± 0.040', '<0.001', '0.500 [0.400, 0.600]')
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from empirics.experiments.specs import ARENA_LABELS, LEGACY_PARTIAL

#: how the report names the earlier construction of the partially coupled arena, whose
#: records (arena :data:`~empirics.experiments.specs.LEGACY_PARTIAL`) stay in the ledger
EARLIER_LABEL = "earlier construction (backdrivable arms; the contact discloses the target)"


def arena_label(arena: str) -> str:
    """An arena as the report's tables name it."""
    if arena == LEGACY_PARTIAL:
        return f"partial, {EARLIER_LABEL}"
    return ARENA_LABELS.get(arena, arena)


def number(x: float | None, digits: int = 3, sign: bool = False) -> str:
    """``x`` to ``digits`` decimals (with its sign when ``sign``)."""
    if x is None or not np.isfinite(x):
        return "—"
    return f"{x:+.{digits}f}" if sign else f"{x:.{digits}f}"


def plus_minus(mean: float, half_width: float, sign: bool = False) -> str:
    """``mean ± half_width``; the mean alone when the half-width is not finite."""
    if not np.isfinite(mean):
        return "—"
    if not np.isfinite(half_width):
        return number(mean, sign=sign)
    return f"{number(mean, sign=sign)} ± {half_width:.3f}"


def p_value(p: float | None) -> str:
    """A p-value to three decimals, ``<0.001`` below that."""
    if p is None or not np.isfinite(p):
        return "—"
    return "<0.001" if p < 0.001 else f"{p:.3f}"


def holm_p(contrast: Mapping[str, Any]) -> str:
    """The Holm p of a contrast dict, or why there is none."""
    if contrast.get("n", 0) < 2:
        return "—"
    if not np.isfinite(contrast.get("p", math.nan)):
        return "no test (zero variance)"
    return p_value(contrast.get("p_holm"))


def interval(estimate: float, low: float, high: float, sign: bool = False) -> str:
    """``estimate [low, high]``."""
    if not np.isfinite(estimate):
        return "—"
    return f"{number(estimate, sign=sign)} [{number(low, sign=sign)}, {number(high, sign=sign)}]"


def paper_plus_minus(pair: Any, sign: bool = False) -> str:
    """A paper value given as ``(mean, half-width)``, "—" for none."""
    if pair is None:
        return "—"
    return plus_minus(float(pair[0]), float(pair[1]), sign)


def contrast_cell(contrast: Mapping[str, Any]) -> str:
    """``mean ± half-width (Holm p)`` of a contrast dict, "—" without paired seeds."""
    if contrast.get("n", 0) == 0:
        return "—"
    return f"{plus_minus(contrast['mean'], contrast['hw'], True)} ({p_value(contrast['p_holm'])})"


def success_with_n(summary: Mapping[str, Any]) -> str:
    """``mean ± half-width (n=...)`` of a condition's summary, "no records" without seeds."""
    if summary.get("n", 0) == 0:
        return "no records"
    return f"{plus_minus(summary['mean'], summary['hw'])} (n={summary['n']})"


def upper_note(contrast: Mapping[str, Any], alpha: float = 0.05) -> str:
    """The one-sided bound of a non-significant contrast ('—' when significant/untestable)."""
    if contrast.get("n", 0) < 2 or not np.isfinite(contrast.get("p_holm", math.nan)):
        return "—"
    return number(contrast["upper"], sign=True) if contrast["p_holm"] >= alpha else "—"


def natural_key(key: tuple) -> tuple:
    """Sort key reading each run of digits in a string as a number, so ``vq_k2`` comes
    before ``vq_k16`` (a plain string sort puts it after).

    >>> sorted([("vq_k16",), ("vq_k2",)], key=natural_key)
    [('vq_k2',), ('vq_k16',)]
    """
    return tuple(
        tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", k))
        if isinstance(k, str)
        else (k,)
        for k in key
    )
