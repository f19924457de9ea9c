"""The exact solver against MADP's published optimal values (``tests/data/madp``).

Every (problem, discount, horizon) that solves fast is pinned to MADP's database value to
1e-6; those taking seconds to a minute run under ``slow``. MADP's single-precision 0.9
(``0.8999999761581421``) is run as that float, so its rows are checked as published.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

from theory.dpomdp_format import read_dpomdp
from theory.evaluate import solve

DATA = Path(__file__).resolve().parents[1] / "data" / "madp"
F32_09 = 0.8999999761581421


def _published() -> dict[tuple[str, float, int], float]:
    out = {}
    for line in (DATA / "optimal_values.txt").read_text().splitlines()[1:]:
        name, g, h, v = line.split()
        g = 0.95 if g == "0.9500000000000001" else float(g)
        out[(name, g, int(h))] = float(v)
    return out


PUBLISHED = _published()

#: (file, name in the database, discount, horizon) solved in well under a second each.
FAST = (
    [("dectiger.dpomdp", "dectiger", 1.0, h) for h in (2, 3, 5)]
    + [("dectiger.dpomdp", "DecTiger", 1.0, 4)]
    + [("dectiger.dpomdp", "DecTiger", F32_09, h) for h in (2, 3, 4, 5)]
    + [("broadcastChannel.dpomdp", "broadcastChannel", 1.0, h) for h in range(2, 7)]
    + [("broadcastChannel.dpomdp", "broadcastChannel", F32_09, h) for h in range(2, 7)]
    + [("recycling.dpomdp", "recycling", 0.9, h) for h in (2, 3, 4, 5)]
    + [("recycling.dpomdp", "recycling", 1.0, h) for h in range(2, 7)]
    + [("recycling.dpomdp", "recycling", F32_09, h) for h in (2, 5)]
    + [("GridSmall.dpomdp", "GridSmall", 1.0, h) for h in (1, 2, 3)]
    + [
        ("GridSmall.dpomdp", "GridSmall", 0.9, 2),
        ("dectiger_skewed.dpomdp", "dectiger_skewed", 1.0, 2),
        ("2generals.dpomdp", "2generals", 1.0, 2),
        ("prisoners.dpomdp", "prisoners", 1.0, 2),
    ]
    + [("relay4.dpomdp", "relay4", 0.95, h) for h in (2, 3, 4)]
)

#: Every other published value the solver reaches within 60 s on the shared 2-core machine
#: (seconds to a minute each; see results/benchmarks/madp_suite.txt).
SLOW = (
    [("dectiger.dpomdp", "DecTiger", g, 6) for g in (1.0, F32_09)]
    + [("broadcastChannel.dpomdp", "broadcastChannel", g, h) for g in (1.0, F32_09) for h in (7, 8)]
    + [("recycling.dpomdp", "recycling", 1.0, h) for h in (7, 8)]
    + [("GridSmall.dpomdp", "GridSmall", 1.0, h) for h in (4, 5)]
    + [("GridSmall.dpomdp", "GridSmall", F32_09, h) for h in (4, 5)]
    + [("relay4.dpomdp", "relay4", 0.95, h) for h in (5, 6, 8)]
    + [("boxPushingUAI07.dpomdp.gz", "boxPushingUAI07", 1.0, h) for h in (2, 3, 4)]
    + [("Mars.dpomdp.gz", "Mars", 1.0, h) for h in (2, 3, 4)]
    + [("fireFighting_2_3_3.dpomdp.gz", "fireFighting_2_3_3", 1.0, h) for h in (2, 3, 4, 5)]
    + [("Grid3x3corners.dpomdp.gz", "Grid3x3corners", 1.0, h) for h in (2, 3, 4, 5)]
)


def _check(file: str, name: str, discount: float, horizon: int) -> None:
    model = read_dpomdp(DATA / file, horizon=horizon).with_discount(discount)
    sol = solve(model)
    assert abs(sol.exact_value - PUBLISHED[(name, discount, horizon)]) <= 1e-6, sol.exact_value


def test_every_pinned_case_has_a_published_value():
    """Each pinned case names a row of MADP's database (no case pins a value of our own)."""
    for file, name, g, h in FAST + SLOW:
        assert (DATA / file).exists() and (name, g, h) in PUBLISHED, (name, g, h)


@pytest.mark.parametrize("file, name, discount, horizon", FAST)
def test_fast_cases_match_madp(file, name, discount, horizon):
    """The optimum equals MADP's published value to 1e-6."""
    _check(file, name, discount, horizon)


@pytest.mark.slow
@pytest.mark.parametrize("file, name, discount, horizon", SLOW)
def test_slow_cases_match_madp(file, name, discount, horizon):
    """The same for the cases that take seconds to a minute."""
    _check(file, name, discount, horizon)


def test_recycling_exact_value_is_the_rational_optimum():
    """On the exact (Fraction) model, recycling h=5 at discount 9/10 evaluates to exactly
    13.7642666 = 137642666/10^7, MADP's value for discount 0.9."""
    model = read_dpomdp(DATA / "recycling.dpomdp", horizon=5, exact=True)
    assert solve(model).exact_value == Fraction("13.7642666")
