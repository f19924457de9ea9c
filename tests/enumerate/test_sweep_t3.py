"""Tests of enumerate/sweep_t3.py: the table rows and the rate / task-weight / credit sweeps."""

from __future__ import annotations

import doctest
from fractions import Fraction

import enumerate.sweep_t3 as sweep_mod
from enumerate import family_t3
from enumerate.sweep_t3 import (
    credit_sweep,
    identifiability_table,
    is_non_monotone,
    optimal_values,
    rate_sweep,
    saturating_alphabet,
    sequential_orbits,
    task_weight_sweep,
)


def test_doctests():
    """The module's doctest (the table verdicts) holds."""
    result = doctest.testmod(sweep_mod)
    assert result.attempted > 0 and result.failed == 0


def test_table_rows_exact():
    """Rows K = 2, 3, 4: bits, A3, V*, orbits, identifiable, margin, all exact."""
    rows = identifiability_table()
    assert [(r.K, r.bits, r.binding, r.r0_bits) for r in rows] == [
        (2, 1.0, True, 2.0),
        (3, rows[1].bits, True, 2.0),
        (4, 2.0, False, 2.0),
    ]
    assert abs(rows[1].bits - 1.584962500721156) < 1e-12
    assert [r.value for r in rows] == [Fraction(19, 20), Fraction(39, 40), Fraction(1)]
    assert [(r.orbits, r.identifiable) for r in rows] == [(1, True), (2, False), (1, True)]
    assert [r.margin for r in rows] == [Fraction(9, 40), Fraction(0), Fraction(1, 40)]
    assert rows[0].as_dict()["value"] == "19/20"


def test_saturating_alphabet_and_values():
    """K0 = 4 for paired targets (R0 = 2 bits); K0 = 2 for parity; V* rises with K."""
    assert saturating_alphabet(family_t3.PairedTargets(1).game()) == 4
    assert saturating_alphabet(family_t3.Parity(3, 1).game()) == 2
    values = optimal_values(family_t3.PairedTargets(1).game(), range(1, 5))
    assert list(values.values()) == sorted(values.values())


def test_rate_sweep_non_monotone():
    """Identifiable at K = 1, 2, not at 3, again from 4 on: non-monotone in the rate."""
    rows = rate_sweep(lambda k: family_t3.PairedTargets(k).game(), ks=range(1, 7))
    flags = [r.identifiable for r in rows]
    assert flags == [True, True, False, True, True, True]
    assert [r.binding for r in rows] == [True, True, True, False, False, False]
    assert is_non_monotone(flags)


def test_task_weight_sweep_fails_only_at_the_symmetric_mixture():
    """K = 3: one optimal orbit at every weight but w = 1/2 (two orbits); K = 2: always one."""
    sweep = task_weight_sweep()
    k3 = sweep[3]
    assert [r.parameter for r in k3 if not r.identifiable] == [Fraction(1, 2)]
    assert [r.orbits for r in k3 if r.parameter == Fraction(1, 2)] == [2]
    assert is_non_monotone([r.identifiable for r in k3])
    assert all(r.identifiable for r in sweep[2])
    values = [r.value for r in k3]
    assert values == values[::-1] and min(values) == values[len(values) // 2]


def test_credit_sweep_verdicts_do_not_depend_on_the_credit():
    """For every credit on the grid the orbit counts are 1, 2, 1."""
    for rows in credit_sweep().values():
        assert [r.orbits for r in rows] == [1, 2, 1]


def test_sequential_orbits():
    """The sequential family at H = 2, K = 2: 8 optima, 1 Ĝ-orbit, 4 G-orbits."""
    out = sequential_orbits(2, 2, recall=False)
    assert (out["optimal_protocols"], out["orbits_Ghat"], out["orbits_G"]) == (8, 1, 4)


def test_is_non_monotone():
    """Direction changes: two or more flips."""
    assert is_non_monotone([False, True, False])
    assert not is_non_monotone([True, True, True])
    assert not is_non_monotone([False, True, True])
    assert not is_non_monotone([])
