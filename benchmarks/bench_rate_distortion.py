"""Blahut–Arimoto against Clarabel on the same rate–distortion problems: time and agreement.

Run ``.venv/bin/python benchmarks/bench_rate_distortion.py``; prints a table and writes it to
``results/benchmarks/rate_distortion.txt`` (atomically; an existing different file is kept and
the new one written beside it with a numeric suffix). Speed is reported, never asserted.
"""

from __future__ import annotations

import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from empirics.atomic import write_text_atomic
from enumerate import family_t1
from theory import rate_distortion as rd

OUT = Path(__file__).resolve().parents[1] / "results" / "benchmarks" / "rate_distortion.txt"


def _problems(seed: int = 0, n_random: int = 12):
    rng = np.random.default_rng(seed)
    yield (
        "binary Hamming p=0.3, D=0.1",
        "R(D)",
        [0.3, 0.7],
        rd.hamming_distortion(2),
        0.1,
        rd.binary_hamming_rate(0.3, 0.1),
    )
    yield (
        "uniform 4-ary Hamming, D=0.2",
        "R(D)",
        np.full(4, 0.25),
        rd.hamming_distortion(4),
        0.2,
        rd.uniform_hamming_rate(4, 0.2),
    )
    yield (
        "uniform 8-ary Hamming, D=0.3",
        "R(D)",
        np.full(8, 0.125),
        rd.hamming_distortion(8),
        0.3,
        rd.uniform_hamming_rate(8, 0.3),
    )
    for i in range(n_random):
        n_x, n_y = rng.integers(2, 6), rng.integers(2, 6)
        p = rng.dirichlet(np.ones(n_x) * 2)
        d = rng.random((n_x, n_y))
        d_min, d_max = float((p * d.min(1)).sum()), float((p @ d).min())
        yield f"random {n_x}x{n_y} #{i}", "R(D)", p, d, d_min + 0.4 * (d_max - d_min), None
    prob = family_t1.build()
    w, src, dist = prob.rd_form()
    yield "T1 family D(R), R=0.9", "D(R)", src[0], dist[0], 0.9, None
    yield from _hard_cases()


def _hard_cases():
    """Instances hypothesis found slow (tests/theory/test_rate_distortion.py): a dominated
    letter nearly equal to its dominator; a D(R) target on a linear piece of the curve; a
    slope near where a third letter enters the support; one where Clarabel needs a fallback
    tier; and one where every tier ends not quite reached and a certificate decides."""
    p = np.array([0.5005113400675665, 0.4994886599324335])
    d = np.array(
        [[0.16678165601454767, 1.3e-169, 2.4e-209], [0.0, 0.77391789584545, 0.77233657211720]]
    )
    yield "near-duplicate dominated letter", "R(D)", p, d, 0.013922283888558045, None
    p = np.array([0.5, 0.5])
    d = np.array(
        [
            [0.80453144272884, 0.24050099663137, 0.14257096095688],
            [6.1e-208, 0.24050099663137, 0.58056715851356],
        ]
    )
    yield "target on a linear piece", "D(R)", p, d, 0.4092416880867056, None
    p = np.array([0.3850757728894556, 0.48046089753967824, 0.13446332957086618])
    d = np.array(
        [
            [0.03283275466044722, 4.3e-256, 1.7e-175],
            [0.07377443933948681, 0.3572333618676114, 0.14204268224892494],
            [0.5949568123633228, 0.04162584142471371, 0.31547709593606094],
        ]
    )
    yield "near a support transition", "R(D)", p, d, 0.08579262986446293, None
    # Clarabel's primal residual stalls near 1.6e-10 at the tight tolerances (a fallback tier)
    p = np.array([0.0948905109489051, 0.583941605839416, 0.32116788321167883])
    d = np.array([[0.0, 1.0, 0.046875], [1.0, 0.515625, 0.609375], [1.0, 0.0, 0.0]])
    d_min, d_max = float((p * d.min(1)).sum()), float((p @ d).min())
    yield "Clarabel residual stalls", "R(D)", p, d, d_min + 0.125 * (d_max - d_min), None
    # every tier ends optimal_inaccurate: the tightest certificate is kept (a .ci/run draw)
    p = np.array([0.24179672949409758, 0.24594672757190245, 0.3047383973825022])
    p = np.append(p, 0.20751814555149767)
    d = np.array(
        [
            [0.6488812676501502, 0.7953633292548481, 0.5404823522665448],
            [2.225073858507e-311, 0.09786918370965439, 0.8585589983321553],
            [0.10824579479028443, 0.0003, 0.13074745819392478],
            [0.0, 0.5883318397014502, 0.8089876470393054],
        ]
    )
    d_min, d_max = float((p * d.min(1)).sum()), float((p @ d).min())
    target = d_min + 0.17969322506267038 * (d_max - d_min)
    yield "every tier inaccurate", "R(D)", p, d, target, None


def _time(fn, repeat: int = 3):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _tier(result) -> str:
    """Which of Clarabel's settings answered: an index into ``CLARABEL_TIERS``, starred when
    it was kept on its certificate."""
    star = "" if result.extras["status"] == "optimal" else "*"
    return f"{rd.CLARABEL_TIERS.index(result.extras['settings'])}{star}"


def run() -> str:
    lines = [
        "Blahut-Arimoto (certified, tol 1e-10 bits) vs Clarabel via cvxpy, certified from its own"
        " code and multiplier (tier: index into CLARABEL_TIERS, 0 = CLARABEL_SETTINGS; * kept"
        " on its certificate after every tier ended optimal_inaccurate)",
        f"machine: {platform.machine()} python {sys.version.split()[0]}, "
        f"{os.cpu_count()} cpus (shared)",
        f"{'problem':<32}{'kind':>6}{'BA s':>10}{'Clarabel s':>12}{'|BA-Cl|':>11}"
        f"{'BA gap':>10}{'Cl gap':>10}{'|BA-exact|':>12}{'|Cl-exact|':>12}{'tier':>6}",
    ]
    worst = 0.0
    for name, kind, p, d, target, exact in _problems():
        if kind == "R(D)":
            tb, ba = _time(lambda p=p, d=d, t=target: rd.rate_distortion(p, d, t))
            tc, cv = _time(lambda p=p, d=d, t=target: rd.rate_distortion_cvxpy(p, d, t))
        else:
            tb, ba = _time(lambda p=p, d=d, t=target: rd.distortion_rate(p, d, t))
            tc, cv = _time(lambda p=p, d=d, t=target: rd.distortion_rate_cvxpy(p, d, t))
        diff = abs(ba.value - cv.value)
        worst = max(worst, diff)
        ex_b = "" if exact is None else f"{abs(ba.value - exact):.1e}"
        ex_c = "" if exact is None else f"{abs(cv.value - exact):.1e}"
        lines.append(
            f"{name:<32}{kind:>6}{tb:>10.4f}{tc:>12.4f}{diff:>11.1e}{ba.gap:>10.1e}"
            f"{cv.gap:>10.1e}{ex_b:>12}{ex_c:>12}{_tier(cv):>6}"
        )
    lines.append(f"worst |BA - Clarabel| = {worst:.2e}")
    return "\n".join(lines) + "\n"


def write(text: str, path: Path = OUT) -> Path:
    """Atomic write that never clobbers a different existing file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    target, k = path, 1
    while target.exists() and target.read_text() != text:
        target = path.with_name(f"{path.stem}.{k}{path.suffix}")
        k += 1
    return write_text_atomic(target, text)


if __name__ == "__main__":
    text = run()
    print(text, end="")
    print(f"written to {write(text)}")
