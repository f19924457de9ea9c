"""The statistics every section shares: per-seed values read from the ledger, their summaries,
paired contrasts and Holm families, as plain dicts that :attr:`Report.tables` holds.

Only records at a spec's own step budget count (readings below the budget are excluded, as
in the paper). Seeds are paired across conditions of one arena: a contrast uses the seeds
both conditions have recorded, and states that ``n``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from empirics.analysis import stats
from empirics.experiments.specs import SPECS

SeedValues = dict[int, float]


def seed_values(
    records: Sequence[Mapping[str, Any]],
    spec: str,
    arena: str,
    condition: str,
    field: str = "success",
) -> SeedValues:
    """``{seed: record[field]}`` (default the success) of one condition, read through
    borrowing, at the spec's budget; records without ``field`` are left out."""
    source = SPECS[spec].source(condition)
    steps = SPECS[source].steps
    return {
        int(r["seed"]): float(r[field])
        for r in records
        if r["spec"] == source
        and r["arena"] == arena
        and r["condition"] == condition
        and int(r["steps"]) == steps
        and field in r
    }


def paired(a: SeedValues, b: SeedValues) -> tuple[np.ndarray, np.ndarray]:
    """The values of ``a`` and ``b`` on the seeds both hold, in seed order."""
    seeds = sorted(set(a) & set(b))
    return np.array([a[s] for s in seeds]), np.array([b[s] for s in seeds])


def contrast(a: SeedValues, b: SeedValues) -> stats.PairedContrast | None:
    """The paired contrast ``a - b``; None with fewer than two paired seeds."""
    x, y = paired(a, b)
    return stats.paired_contrast(x, y) if x.size >= 2 else None


def summary(values: SeedValues, n_boot: int) -> dict[str, Any]:
    """``n``, mean with its t half-width ``hw`` and ``iqm`` (estimate, low, high) of one
    condition's seeds; ``{"n": 0}`` without records."""
    vals = np.array([values[s] for s in sorted(values)])
    if vals.size == 0:
        return {"n": 0}
    m = stats.mean_ci(vals)
    out: dict[str, Any] = {"n": int(vals.size), "mean": m.mean, "hw": m.half_width}
    q = stats.iqm_ci(vals, n_boot=n_boot) if vals.size >= 2 else None
    out["iqm"] = (q.iqm, q.low, q.high) if q else (stats.iqm(vals), math.nan, math.nan)
    return out


def contrast_dict(c: stats.PairedContrast | None, p_adjusted: float | None = None) -> dict:
    """A contrast as the report's tables hold it (``p_holm`` is ``p`` unless adjusted);
    ``{"n": 0}`` for none."""
    if c is None:
        return {"n": 0}
    return {
        "n": c.n,
        "mean": c.mean,
        "hw": c.half_width,
        "p": c.p,
        "p_holm": c.p if p_adjusted is None else p_adjusted,
        "dz": c.dz,
        "upper": c.upper,
        "improved": c.improved,
        "worse": c.worse,
        "tied": c.tied,
    }


def holm(contrasts: Mapping[str, stats.PairedContrast | None]) -> dict[str, dict[str, Any]]:
    """The contrasts as one Holm family: each dict's ``p_holm`` is its adjusted p."""
    family = {k: c.p for k, c in contrasts.items() if c is not None}
    adjusted = stats.holm_family(family) if family else {}
    return {k: contrast_dict(c, adjusted.get(k)) for k, c in contrasts.items()}


def holm_pairs(pairs: Mapping[str, tuple[SeedValues, SeedValues]]) -> dict[str, dict[str, Any]]:
    """:func:`holm` of the paired contrasts ``a - b`` of ``{name: (a, b)}``."""
    return holm({k: contrast(a, b) for k, (a, b) in pairs.items()})


def has_no_records(summary_or_contrast: Mapping[str, Any]) -> bool:
    """Whether a summary (or contrast) dict stands on no seed."""
    return summary_or_contrast.get("n", 0) == 0


def contrast_history(
    a: SeedValues, b: SeedValues, checkpoints: Sequence[int] = (8, 12, 16, 20, 25)
) -> list[tuple[int, float, float]]:
    """``(n, mean, d_z)`` of ``a - b`` over the first ``n`` paired seeds in ``a``'s order."""
    seeds = [s for s in a if s in b]
    ns = sorted({n for n in checkpoints if 2 <= n < len(seeds)} | {len(seeds)} - {0, 1})
    out = []
    for n in ns:
        x = np.array([a[s] for s in seeds[:n]])
        y = np.array([b[s] for s in seeds[:n]])
        c = stats.paired_contrast(x, y)
        out.append((n, c.mean, c.dz))
    return out


def nonsignificant(tables: Mapping[str, Any], alpha: float = 0.05) -> list[tuple[str, dict]]:
    """Every testable contrast with Holm p >= ``alpha``, as ``(path, contrast dict)``.

    A contrast marked ``same_as`` restates another one beside a section's own rows (the
    warm-start and MAPPO sections repeat the main table's matched-rate contrast) and is
    listed only where it is first computed.
    """
    found: list[tuple[str, dict]] = []

    def walk(obj: Any, path: str) -> None:
        if isinstance(obj, Mapping):
            if {"p_holm", "upper", "n"} <= set(obj):
                if "same_as" in obj:
                    return
                p = obj["p_holm"]
                if obj["n"] >= 2 and np.isfinite(p) and p >= alpha:
                    found.append((path, dict(obj)))
                return
            for k, v in obj.items():
                key = "/".join(k) if isinstance(k, tuple) else str(k)
                walk(v, f"{path}/{key}" if path else key)

    walk(tables, "")
    return found


def diverged_seeds(records) -> dict[tuple[str, str, str], list[int]]:
    """Seeds recorded as ``diverged`` per (spec, arena, condition), sorted."""
    out: dict[tuple[str, str, str], list[int]] = {}
    for r in records:
        if r.get("diverged"):
            key = (str(r["spec"]), str(r["arena"]), str(r["condition"]))
            out.setdefault(key, []).append(int(r["seed"]))
    return {k: sorted(v) for k, v in out.items()}
