"""Seeds whose parameters went non-finite: detect them and record them as they are.

PPO now and then diverges on one seed: a loss spike pushes a weight to inf, and within a few
updates every weight is NaN. The final policy still has an outcome that can be measured: it
fails every evaluation episode. So the seed stays in the ledger as ``diverged: true`` and is
not dropped or retried, because dropping it would bias every mean up. The metrics it cannot
have, such as the return of NaN actions, are stored as JSON null and listed by field name
under ``nonfinite``. ``success`` is always finite: it counts episodes that met the goal.

Everything here is pure numpy, so the ledger side (``ratebound sweep adopt``) can check a
run folder without importing JAX.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

__all__ = ["all_finite", "npz_all_finite", "first_nonfinite_update", "annotate"]


def all_finite(arrays: Iterable[Any]) -> bool:
    """True iff every floating-point entry of every array is finite (others are ignored)."""
    for a in arrays:
        a = np.asarray(a)
        if np.issubdtype(a.dtype, np.inexact) and not np.isfinite(a).all():
            return False
    return True


def npz_all_finite(path: str | os.PathLike[str]) -> bool:
    """:func:`all_finite` over the arrays of a ``.npz`` file (a checkpoint's metadata string
    is not floating point and so is skipped)."""
    with np.load(path, allow_pickle=False) as data:
        return all_finite(data[k] for k in data.files)


def first_nonfinite_update(values: np.ndarray) -> int | None:
    """Index of the first non-finite entry of a per-update series, None if all are finite."""
    bad = np.flatnonzero(~np.isfinite(np.asarray(values, dtype=float)))
    return int(bad[0]) if bad.size else None


def _finite_or_none(value: Any) -> tuple[Any, bool]:
    """``(value, False)``, or ``(None, True)`` with every non-finite float (also inside
    lists) replaced by None."""
    if isinstance(value, float) and not math.isfinite(value):
        return None, True
    if isinstance(value, list):
        pairs = [_finite_or_none(v) for v in value]
        return [v for v, _ in pairs], any(bad for _, bad in pairs)
    return value, False


def annotate(
    record: Mapping[str, Any], *, params_finite: bool, diverged_at_step: int | None = None
) -> dict[str, Any]:
    """A copy of ``record`` that can be stored as JSON and says whether the seed diverged.

    Adds ``diverged`` (``not params_finite``), and ``diverged_at_step`` (the environment steps
    after the first update whose loss was not finite) where it is known. Every non-finite
    float at the top level or inside a list (the learning curves) becomes None, and those
    fields are named, sorted, under ``nonfinite``. Nested mappings are left as they are.
    """
    out: dict[str, Any] = {}
    nonfinite = []
    for key, value in record.items():
        out[key], bad = _finite_or_none(value)
        if bad:
            nonfinite.append(key)
    out["diverged"] = not params_finite
    if not params_finite and diverged_at_step is not None:
        out["diverged_at_step"] = int(diverged_at_step)
    if nonfinite:
        out["nonfinite"] = sorted(nonfinite)
    return out
