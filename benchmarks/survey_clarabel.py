"""How often Clarabel needs its fallback tiers, and how tight its certificates are, on the
random instances the rate–distortion properties draw.

Run ``.venv/bin/python benchmarks/survey_clarabel.py [N]`` (default 3,000 draws of up to 5
source and 5 output letters, ``theory.rd_strategies.rd_instances``, derandomised so a rerun with
the same hypothesis version draws the same instances). For each draw it solves R(D) at
``D = D_min + t (D_max - D_min)`` and, where that rate is at least 0.1 bits, D(R) at half of
it, and tallies which tier of ``CLARABEL_TIERS`` answered, with which status, and the
certified gap (bits for R(D); a share of the distortion span for D(R)). Prints a table and
writes it to ``results/benchmarks/clarabel_survey.txt`` (atomically; an existing different
file is kept and the new one written beside it with a numeric suffix). Counts are reported,
never asserted.
"""

from __future__ import annotations

import os
import platform
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from bench_rate_distortion import write  # the same never-clobbering writer
from hypothesis import HealthCheck, Phase, given, settings

from theory import rate_distortion as rd
from theory.rate_distortion.problem import _prepare
from theory.rd_strategies import rd_instances

OUT = Path(__file__).resolve().parents[1] / "results" / "benchmarks" / "clarabel_survey.txt"


def _solve(kind: str, p, d, target: float):
    """(tier index or None, status or the error's first words, certified gap, result)."""
    fn = rd.rate_distortion_cvxpy if kind == "R(D)" else rd.distortion_rate_cvxpy
    try:
        res = fn(p, d, target)
    except RuntimeError as err:
        return None, f"raised: {str(err)[:60]}", np.nan, None
    prob = _prepare(p, d)
    gap = res.gap if kind == "R(D)" else res.gap / prob.scale
    return rd.CLARABEL_TIERS.index(res.extras["settings"]), res.extras["status"], gap, res


def survey(n: int) -> list[tuple[str, int | None, str, float]]:
    rows: list[tuple[str, int | None, str, float]] = []

    @settings(
        max_examples=n,
        derandomize=True,
        database=None,
        deadline=None,
        phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(inst=rd_instances(max_source=5, max_output=5))
    def draw(inst):
        p, d, t = inst
        d_min = float((p * d.min(axis=1)).sum())
        D = d_min + t * (float((p @ d).min()) - d_min)
        tier, status, gap, res = _solve("R(D)", p, d, D)
        rows.append(("R(D)", tier, status, gap))
        if res is not None and res.value >= 0.1:
            rows.append(("D(R)", *_solve("D(R)", p, d, 0.5 * res.value)[:3]))
        if len(rows) % 500 < 2:
            print(f"  {len(rows)} programs solved", file=sys.stderr, flush=True)

    draw()
    return rows


def report(rows, n: int, seconds: float) -> str:
    lines = [
        f"Clarabel on {n} derandomised draws of rd_instances(max_source=5, max_output=5): "
        f"{len(rows)} programs in {seconds:.0f} s",
        f"machine: {platform.machine()} python {sys.version.split()[0]}, "
        f"{os.cpu_count()} cpus (shared)",
        "tier: index into CLARABEL_TIERS (0 = CLARABEL_SETTINGS); gap: the certified bracket's "
        "width (bits for R(D), a share of the distortion span for D(R))",
        f"{'program':<8}{'tier':>6}  {'status':<24}{'count':>7}{'median gap':>12}{'max gap':>10}",
    ]
    groups: dict[tuple, list[float]] = {}
    for kind, tier, status, gap in rows:
        groups.setdefault((kind, -1 if tier is None else tier, status), []).append(gap)
    for (kind, tier, status), gaps in sorted(groups.items()):
        g = np.array(gaps)
        med = f"{np.median(g):.1e}" if np.isfinite(g).all() else "—"
        top = f"{np.max(g):.1e}" if np.isfinite(g).all() else "—"
        shown = "—" if tier < 0 else str(tier)
        lines.append(f"{kind:<8}{shown:>6}  {status:<24}{len(g):>7}{med:>12}{top:>10}")
    per_kind = Counter(kind for kind, *_ in rows)
    fallback = Counter(kind for kind, tier, status, _ in rows if tier != 0 or status != "optimal")
    for kind in sorted(per_kind):
        lines.append(
            f"{kind}: {fallback[kind]} of {per_kind[kind]} programs needed a fallback "
            f"({100 * fallback[kind] / per_kind[kind]:.1f}%)"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 3000
    t0 = time.perf_counter()
    rows = survey(n)
    text = report(rows, n, time.perf_counter() - t0)
    print(text, end="")
    print(f"written to {write(text, OUT)}")
