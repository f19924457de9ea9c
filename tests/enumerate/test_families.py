"""enumerate.families / enumerate.sweeps: the one-namespace views of the theorem families."""

from __future__ import annotations

from fractions import Fraction

from enumerate import families, sweeps


def test_every_family_constructs_a_valid_instance():
    """Each named family builds from its documented defaults (no hidden required argument)."""
    families.t1_family(families.T1Params())
    assert families.healing(Fraction(1, 2)) is not None
    assert families.flag() is not None
    assert families.chain(Fraction(1, 2), Fraction(1, 4)) is not None
    for k in (2, 3, 4):
        families.PairedTargets(k)
    families.Parity(2, 2)


def test_sweeps_namespace_exposes_each_theorem_sweep():
    """The T1, T2 and T3 sweeps are reachable from one module and are the implementations."""
    from enumerate import sweep_t1, sweep_t2, sweep_t3

    assert sweeps.t1_sweep is sweep_t1.sweep
    assert sweeps.t2_table is sweep_t2.t2_table
    assert sweeps.identifiability_table is sweep_t3.identifiability_table
