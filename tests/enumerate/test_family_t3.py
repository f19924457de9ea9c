"""Tests of enumerate/family_t3.py: the hand-computed values of the T3 families, reproduced."""

from __future__ import annotations

import doctest
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import enumerate.family_t3 as family_mod
from enumerate.family_t3 import (
    NEAR_MISS_CREDIT,
    PAIRED_TARGETS_HAND_VALUES,
    PARITY_HAND_VALUES,
    PairedTargets,
    Parity,
    SequentialPairedTargets,
    literal_protocol_values,
    mirrored_tasks,
    paired_targets_hand_value,
    parity_hand_orbits_k3,
    perturb_rewards,
)
from enumerate.protocols import (
    canonical_g,
    full_information_value,
    ghat_orbit,
    optimal_set,
    semantic_tree,
)


def test_module_doctests_run():
    """The module's doctests (table values and a parity orbit count) pass."""
    result = doctest.testmod(family_mod)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_paired_targets_hand_values(k):
    """V* and the number of optimal Ĝ-orbits at c = 9/10 are the hand-derived ones."""
    opt = optimal_set(PairedTargets(k).game())
    assert (opt.value, opt.n_orbits) == PAIRED_TARGETS_HAND_VALUES[k]
    assert opt.value == paired_targets_hand_value(k, NEAR_MISS_CREDIT)


def test_identifiability_table_reproduced_exactly():
    """The table: V* = 19/20, 39/40, 1 with 1, 2, 1 optimal orbits (exact rationals)."""
    got = [
        (optimal_set(PairedTargets(k).game()).value, optimal_set(PairedTargets(k).game()).n_orbits)
        for k in (2, 3, 4)
    ]
    assert got == [(Fraction(19, 20), 1), (Fraction(39, 40), 2), (Fraction(1), 1)]


def test_k3_optima_are_the_two_mirror_partitions():
    """At K = 3 the two optimal semantic partitions resolve one pair each."""
    game = PairedTargets(3).game()
    sems = {semantic_tree(game, r) for r in optimal_set(game).representatives}
    assert sems == {
        (((), ((0,), (1,), (2, 3))),),
        (((), ((0, 1), (2,), (3,))),),
    }


@settings(max_examples=25)
@given(num=st.integers(1, 99))
def test_hand_formula_for_every_credit(num):
    """For every credit c in (0, 1): V*(K) = (1+c)/4, (1+c)/2, (3+c)/4, 1 and the orbit counts
    are 1, 1, 2, 1 — the verdicts do not depend on c."""
    c = Fraction(num, 100)
    for k, orbits in zip((1, 2, 3, 4), (1, 1, 2, 1)):
        opt = optimal_set(PairedTargets(k, credits=(c, c)).game())
        assert opt.value == paired_targets_hand_value(k, c)
        assert opt.n_orbits == orbits


def test_unequal_credits_give_one_orbit_at_k3():
    """Breaking the pair symmetry (c_A != c_B) makes the K = 3 optimum unique: it resolves the
    pair with the smaller near-miss credit."""
    game = PairedTargets(3, credits=(Fraction(1, 2), Fraction(9, 10))).game()
    opt = optimal_set(game)
    assert opt.n_orbits == 1
    assert semantic_tree(game, opt.representatives[0]) == (((), ((0,), (1,), (2, 3))),)


def test_mirrored_tasks_credits():
    """The mixture's credits are the weighted tasks' credits; symmetric exactly at w = 1/2."""
    assert mirrored_tasks(Fraction(0), 3).credits == (Fraction(9, 10), Fraction(1, 2))
    assert mirrored_tasks(Fraction(1), 3).credits == (Fraction(1, 2), Fraction(9, 10))
    half = mirrored_tasks(Fraction(1, 2), 3).credits
    assert half[0] == half[1] == Fraction(7, 10)


def test_sequential_family_single_ghat_orbit_several_g_orbits():
    """H = 2, K = 2: V* = 2 (1+c)/2, 2^3 optimal protocols, one Ĝ-orbit, 2^2 G-orbits; the
    memoryless and the perfect-recall sender have the same optimal set size."""
    for recall in (False, True):
        fam = SequentialPairedTargets(2, 2, recall=recall)
        game = fam.game()
        opt = optimal_set(game)
        members = [m for r in opt.representatives for m in ghat_orbit(r, 2)]
        assert opt.value == fam.hand_value_k2 == Fraction(19, 10)
        assert opt.n_orbits == 1 and len(members) == 8
        assert len({canonical_g(m, 2) for m in members}) == 4


@pytest.mark.slow
def test_sequential_family_horizon_three():
    """H = 3, K = 2 (memoryless): 2^7 optimal protocols, one Ĝ-orbit, 2^6 G-orbits."""
    game = SequentialPairedTargets(3, 2).game()
    opt = optimal_set(game)
    members = [m for r in opt.representatives for m in ghat_orbit(r, 2)]
    assert opt.value == Fraction(57, 20) and opt.n_orbits == 1 and len(members) == 128
    assert len({canonical_g(m, 2) for m in members}) == 64


@pytest.mark.parametrize("case", sorted(PARITY_HAND_VALUES))
def test_parity_hand_values(case):
    """Every hand-computed parity value (V*, # optimal protocols, # orbits, best literal value,
    tax) is reproduced by enumeration."""
    n, k = case
    fam = Parity(n, k)
    opt = optimal_set(fam.game())
    members = sum(len(ghat_orbit(r, k)) for r in opt.representatives)
    literal = max(literal_protocol_values(fam))
    assert (opt.value, members, opt.n_orbits, literal, opt.value - literal) == PARITY_HAND_VALUES[
        case
    ]


@pytest.mark.parametrize("n", [1, 2, 3])
def test_parity_k3_orbit_formula(n):
    """The optimal orbit count at K = 3 is 1 + 2 (2^(2^(n-1) - 1) - 1)."""
    assert optimal_set(Parity(n, 3).game()).n_orbits == parity_hand_orbits_k3(n)


def test_parity_envelope_and_silence():
    """Full information scores 1; the silent channel scores 1/2."""
    assert full_information_value(Parity(3, 1).game()) == 1
    assert optimal_set(Parity(3, 1).game()).value == Fraction(1, 2)


def test_perturb_rewards_is_deterministic_and_small():
    """The perturbation is reproducible per seed, moves every reward by at most the scale."""
    game = PairedTargets(3).game()
    a = perturb_rewards(game, Fraction(1, 100), 7)
    assert a == perturb_rewards(game, Fraction(1, 100), 7)
    assert a != perturb_rewards(game, Fraction(1, 100), 8)
    diffs = [abs(x - y) for ra, rb in zip(a.reward[0], game.reward[0]) for x, y in zip(ra, rb)]
    assert max(diffs) <= Fraction(1, 100) and any(diffs)


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: PairedTargets(0), "n_messages"),
        (lambda: PairedTargets(2, credits=(Fraction(3, 2), Fraction(1, 2))), "credit"),
        (lambda: PairedTargets(2, prior=(Fraction(1, 2),) * 4), "prior"),
        (lambda: SequentialPairedTargets(0, 2), "horizon"),
        (lambda: Parity(0, 2), "n_bits"),
        (lambda: mirrored_tasks(Fraction(2), 3), "task weight"),
    ],
)
def test_bad_parameters_raise(build, message):
    """Invalid family parameters raise ValueError naming the parameter."""
    with pytest.raises(ValueError, match=message):
        build()


@pytest.mark.parametrize(
    "family",
    [PairedTargets(2), PairedTargets(3), PairedTargets(4), Parity(2, 2), Parity(2, 3)],
    ids=["paired-K2", "paired-K3", "paired-K4", "parity-n2-K2", "parity-n2-K3"],
)
def test_optimum_agrees_with_theory_evaluate(family):
    """The exact Dec-POMDP solver of theory.evaluate, on the family written as a DecPOMDP,
    finds the same optimal value as the enumeration (exactly, in Fractions)."""
    from enumerate.protocols import to_decpomdp
    from theory.evaluate import solve

    game = family.game()
    solution = solve(to_decpomdp(game))
    assert solution.exact_value == optimal_set(game).value
