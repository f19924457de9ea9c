"""Tests of proofs_checks/assumptions.py: A3, A4, A9, and that A9 / A3 are load-bearing."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest

from enumerate.family_t3 import PairedTargets, Parity, SequentialPairedTargets, perturb_rewards
from enumerate.protocols import optimal_set
from proofs_checks.assumptions import (
    a3_load_bearing,
    a9_load_bearing,
    binding_rate,
    kappa_diversity,
    reward_genericity,
)


def test_binding_rate():
    """R0 = 2 bits on paired targets: binds at K = 2, 3; not at K = 4 (witness: the optimum
    that reaches the envelope)."""
    for k in (2, 3):
        check = binding_rate(PairedTargets(k).game())
        assert check.holds and check.numbers["K0"] == 4 and check.numbers["r0_bits"] == 2.0
    check = binding_rate(PairedTargets(4).game())
    assert not check.holds and check.witness == ((0, 1, 2, 3), ())
    assert check.numbers["values"] == {
        1: Fraction(19, 40),
        2: Fraction(19, 20),
        3: Fraction(39, 40),
        4: Fraction(1),
    }
    assert binding_rate(Parity(2, 2).game()).numbers["r0_bits"] == math.log2(2)


def test_kappa_diversity():
    """κ: the least loss of a cell merge at the optimum; η <= κ; undefined for H > 1."""
    k2 = kappa_diversity(PairedTargets(2).game())
    assert k2.holds and k2.numbers["kappa"] == Fraction(19, 40)
    assert k2.numbers["margin"] <= k2.numbers["kappa"]
    k3 = kappa_diversity(PairedTargets(3).game())
    assert k3.holds and k3.numbers["kappa"] == Fraction(1, 40)
    seq = kappa_diversity(SequentialPairedTargets(2, 2).game())
    assert not seq.defined and "one-step" in seq.reason


def test_kappa_fails_when_a_merge_is_free():
    """With zero near-miss credit... a merge of cells that share the best action loses nothing:
    on parity at K = 3 merging two even cells is free, so κ = 0 with a witness."""
    check = kappa_diversity(Parity(2, 3).game())
    assert not check.holds and check.numbers["kappa"] == 0
    assert check.witness is not None and "merged_cells" in check.witness


def test_reward_genericity():
    """A9 at the optimum holds at K = 2, 4 and fails at K = 3 (the mirror tie); ties among
    non-optimal partitions exist even at K = 2 (scope='all')."""
    assert reward_genericity(PairedTargets(2).game()).holds
    assert reward_genericity(PairedTargets(4).game()).holds
    bad = reward_genericity(PairedTargets(3).game())
    assert not bad.holds and bad.witness["value"] == Fraction(39, 40)
    assert bad.numbers["optimal_semantics"] == 2
    assert not reward_genericity(PairedTargets(2).game(), scope="all").holds
    with pytest.raises(ValueError, match="scope"):
        reward_genericity(PairedTargets(2).game(), scope="some")


@pytest.mark.parametrize("seed", range(6))
def test_generic_perturbation_restores_a_single_orbit(seed):
    """A generic perturbation of the K = 3 rewards leaves exactly one optimal orbit."""
    game = perturb_rewards(PairedTargets(3).game(), Fraction(1, 100), seed)
    assert optimal_set(game).n_orbits == 1 and reward_genericity(game).holds


def test_a9_is_load_bearing():
    """K = 3 binds yet splits into two orbits (A9 fails); perturbations restore one orbit;
    identifiability is non-monotone in the rate and in the task weight."""
    check = a9_load_bearing(seeds=(0, 1))
    assert check.holds and check.witness is None
    n = check.numbers
    assert n["k3_binding"] and not n["k3_a9"] and n["k3_orbits"] == 2
    assert n["rate_identifiable"] == [True, True, False, True, True, True]
    assert n["failing_weights"] == [Fraction(1, 2)]


def test_a3_is_load_bearing():
    """Parity: at K = 3 the rate no longer binds and the optimum splits into three orbits."""
    check = a3_load_bearing()
    assert check.holds and check.numbers["K3_orbits"] == 3 and not check.numbers["K3_binding"]
