"""One-line summaries that the CPU pilots' contrast scripts print (`results/logs/*/contrasts.py`).

A *seed line* summarises one condition's per-seed records: the held-out successes in seed
order, their mean with a 95% t half-width, the IQM, and the first record's wall time,
throughput and code version. A *contrast line* prints a :class:`~empirics.analysis.stats.
PairedContrast` with its optional Holm-adjusted p-value.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from empirics.analysis.stats import PairedContrast, iqm, mean_ci


def seed_line(label: str, by_seed: Mapping[int, Mapping[str, Any]]) -> str:
    """``label`` then the summary of ``{seed: record}``; silent records count perplexity 1."""
    if not by_seed:
        raise ValueError(f"no records for {label.strip()!r}")
    seeds = sorted(by_seed)
    s = [by_seed[k]["success"] for k in seeds]
    ci = mean_ci(s)
    first = by_seed[seeds[0]]
    perplexity = sum(by_seed[k].get("perplexity_eval", 1.0) for k in seeds) / len(seeds)
    return (
        f"{label} n={len(s)} success={[round(x, 3) for x in s]} "
        f"mean={ci.mean:.3f}±{ci.half_width:.3f} iqm={iqm(s):.3f} wall={first['wall_s']} "
        f"steps/s={first.get('throughput_steps_per_s')} eval perplexity={perplexity:.2f} "
        f"code={first['code_version']}"
    )


def contrast_line(name: str, c: PairedContrast, holm_p: float | None = None) -> str:
    """``name`` then mean ± half-width, p (and Holm p), d_z, the upper bound and seed counts."""
    holm = "" if holm_p is None else f" Holm={holm_p:.4f}"
    return (
        f"{name} {c.mean:+.3f} ± {c.half_width:.3f} p={c.p:.4f}{holm} d_z={c.dz:.2f} "
        f"upper={c.upper:+.3f} improved/worse/tied={c.improved}/{c.worse}/{c.tied}"
    )
