"""Tests of enumerate/protocols.py: brute force, orbit representatives, tree relabelings."""

from __future__ import annotations

import doctest
import itertools
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import enumerate.protocols as protocols_mod
import enumerate.signalling as signalling_mod
from enumerate import family_t3
from enumerate.game_strategies import one_step_games, tree_games
from enumerate.protocols import (
    EnumerationStats,
    TreeGame,
    canonical_g,
    canonical_ghat,
    count_representatives,
    count_trimmed,
    enumerate_representatives,
    enumerate_trimmed,
    full_information_value,
    ghat_orbit,
    optimal_set,
    random_tree_relabeling,
    reachable_histories,
    relabel_tree,
    relabel_tree_constant,
    restricted_growth_maps,
    semantic_tree,
    to_protocol,
    tree_burnside_count,
    tree_value,
)
from theory.protocol import burnside_count, canonical_form


def test_doctests():
    """The docstring examples of the enumeration and the signalling evaluator hold."""
    for mod in (protocols_mod, signalling_mod):
        result = doctest.testmod(mod)
        assert result.attempted > 0 and result.failed == 0


def test_restricted_growth_counts_are_bell_like():
    """RGS of length n over <= k letters number Σ_{j<=k} S(n, j) (Bell numbers at k >= n)."""
    bell = [1, 1, 2, 5, 15, 52, 203]
    for n in range(7):
        assert len(restricted_growth_maps(n, n or 1)) == bell[n]
    assert len(restricted_growth_maps(4, 2)) == 8
    assert len(restricted_growth_maps(5, 3)) == 1 + 15 + 25


@settings(max_examples=40)
@given(game=tree_games())
def test_counts_match_enumerations(game):
    """count_trimmed / count_representatives equal the lengths of the two enumerations, and the
    enumerated values equal a direct recomputation."""
    brute = list(enumerate_trimmed(game))
    reps = list(enumerate_representatives(game))
    assert len(brute) == count_trimmed(game) == len({node for _, node in brute})
    assert len(reps) == count_representatives(game)
    for value, node in brute[:200] + reps[:200]:
        assert tree_value(game, node) == value


@settings(max_examples=40)
@given(game=tree_games())
def test_representatives_equal_brute_force_canonicalised(game):
    """Orderly generation lists exactly the Ĝ-canonical forms of the brute-force protocols,
    each once, with the same value as every member of its orbit."""
    k = game.n_messages
    canon: dict = {}
    for value, node in enumerate_trimmed(game):
        c = canonical_ghat(node, k)
        assert canon.setdefault(c, value) == value  # value is constant on the orbit
    reps = list(enumerate_representatives(game))
    assert len(reps) == len({node for _, node in reps})
    assert {node: value for value, node in reps} == canon
    assert all(canonical_ghat(node, k) == node for _, node in reps)


@settings(max_examples=30)
@given(game=tree_games(max_protocols=800))
def test_orbit_counts_agree_with_burnside(game):
    """The number of Ĝ-orbits (representatives) equals Burnside's average over the full
    group of per-history permutations."""
    assert count_representatives(game) == tree_burnside_count(game)


@settings(max_examples=40)
@given(game=one_step_games(max_info=4, max_outcomes=5))
def test_one_step_matches_theory_protocol(game):
    """At H = 1 the tree objects are theory.protocol's: same orbit count as its Burnside
    formula, same canonical forms, same values as the signalling evaluator."""
    k = game.n_messages
    n_infos = len({game.info[0][n] for n in game.support()})
    assert count_representatives(game) == burnside_count(n_infos, k, "Ghat")
    prior = np.array([[Fraction(0)] * n_infos], dtype=object)
    values = sorted({game.info[0][n] for n in game.support()})
    n_actions = len(game.reward[0][0])
    reward = np.zeros((1, n_infos, n_actions), dtype=object)
    reward[:] = Fraction(0)
    for n in game.support():
        i = values.index(game.info[0][n])
        prior[0, i] += game.prob[n]
        for a in range(n_actions):
            reward[0, i, a] += game.prob[n] * game.reward[0][n][a]
    for i in range(n_infos):
        reward[0, i] = [r / prior[0, i] for r in reward[0, i]]
    for value, node in itertools.islice(enumerate_trimmed(game), 100):
        p = to_protocol(game, node)
        assert canonical_form(p, "Ghat") == to_protocol(game, canonical_ghat(node, k))
        assert signalling_mod.protocol_value(prior, reward, p) == value


@settings(max_examples=30)
@given(game=tree_games(max_protocols=1500), seed=st.integers(0, 2**16))
def test_relabelings_preserve_value_and_orbit(game, seed):
    """Random Ĝ and G elements acting on the history tree keep the value and the Ĝ-canonical
    form; G elements also keep the G-canonical form."""
    rng = np.random.default_rng(seed)
    k = game.n_messages
    for _, node in itertools.islice(enumerate_trimmed(game), 60):
        v = tree_value(game, node)
        g = random_tree_relabeling(rng, node, k, "Ghat")
        image = relabel_tree(node, g, k)
        assert tree_value(game, image) == v
        assert canonical_ghat(image, k) == canonical_ghat(node, k)
        assert semantic_tree(game, image) == semantic_tree(game, node)
        perm = tuple(int(x) for x in rng.permutation(k))
        const = relabel_tree_constant(node, perm)
        assert const == relabel_tree(node, random_tree_relabeling_const(node, perm), k)
        assert canonical_g(const, k) == canonical_g(node, k)
        assert tree_value(game, const) == v


def random_tree_relabeling_const(node, perm):
    """The constant element as a per-history map (helper for the test above)."""
    return {h: perm for h in reachable_histories(node, 1 + _depth(node))}


def _depth(node) -> int:
    f, children = node
    return 0 if not children else 1 + max(_depth(c) for c in children if c)


@settings(max_examples=25)
@given(game=tree_games(max_protocols=600))
def test_ghat_orbit_is_the_canonical_class(game):
    """ghat_orbit lists exactly the brute-force protocols with the same Ĝ-canonical form, with
    size Π_h K!/(K − j_h)!; semantic partitions coincide exactly on orbits."""
    k = game.n_messages
    classes: dict = {}
    sem: dict = {}
    for _, node in enumerate_trimmed(game):
        classes.setdefault(canonical_ghat(node, k), set()).add(node)
        sem.setdefault(semantic_tree(game, node), set()).add(node)
    assert sorted(map(sorted, classes.values())) == sorted(map(sorted, sem.values()))
    for rep, members in classes.items():
        orbit = ghat_orbit(rep, k)
        assert set(orbit) == members and len(orbit) == len(members)
        expected = 1
        stack = [rep]
        while stack:
            f, children = stack.pop()
            expected *= math.perm(k, len(set(f)))
            stack.extend(c for c in children if c)
        assert len(orbit) == expected


def test_g_orbits_refine_ghat_orbits_on_the_sequential_family():
    """On the H = 2 sequential family G splits Ĝ-orbits: more G-canonical than Ĝ-canonical
    forms, and every G-class lies inside one Ĝ-class."""
    game = family_t3.SequentialPairedTargets(2, 2).game()
    g_classes: dict = {}
    for _, node in enumerate_trimmed(game):
        g_classes.setdefault(canonical_g(node, 2), set()).add(canonical_ghat(node, 2))
    assert all(len(v) == 1 for v in g_classes.values())
    assert len(g_classes) > count_representatives(game)


def test_optimal_set_methods_agree_and_stats_count():
    """Brute force and representatives give one optimal set; stats count what was yielded."""
    game = family_t3.SequentialPairedTargets(2, 2).game()
    a = optimal_set(game, "brute")
    b = optimal_set(game, "representatives")
    assert (a.value, a.representatives, a.runner_up) == (b.value, b.representatives, b.runner_up)
    assert a.n_enumerated == count_trimmed(game) and b.n_enumerated == count_representatives(game)
    assert a.n_optimal_enumerated == 8 and b.n_optimal_enumerated == 1
    stats = EnumerationStats()
    n = sum(1 for _ in enumerate_representatives(game, stats=stats))
    assert stats.protocols == n and stats.node_maps > 0


def test_full_information_value_and_reachable_histories():
    """The envelope is Σ p max r; a protocol is specified at the histories it reaches."""
    game = family_t3.SequentialPairedTargets(2, 2).game()
    assert full_information_value(game) == 2
    opt = optimal_set(game)
    assert reachable_histories(opt.representatives[0], 2) == [(), (0,), (1,)]
    silent = ((0, 0, 0, 0), (((0, 0, 0, 0), ()), ()))
    assert reachable_histories(silent, 2) == [(), (0,)]
    assert tree_value(game, silent) == 2 * Fraction(19, 40)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(prob=(Fraction(1, 2),), info=((0,),), reward=(((1,),),), n_messages=2), "sums to"),
        (dict(prob=(1,), info=(), reward=(), n_messages=2), "horizon"),
        (dict(prob=(1,), info=((0, 1),), reward=(((1,),),), n_messages=2), "one entry per"),
        (dict(prob=(1,), info=((0,),), reward=(((1,),), ((1,),)), n_messages=2), "steps"),
        (dict(prob=(1,), info=((0,),), reward=(((1,),),), n_messages=0), "positive integer"),
        (dict(prob=(2, -1), info=((0, 1),), reward=(((1,), (1,)),), n_messages=2), "negative"),
    ],
)
def test_bad_games_raise(kwargs, message):
    """Invalid games raise ValueError naming the problem."""
    with pytest.raises(ValueError, match=message):
        TreeGame(**kwargs)


def test_malformed_protocols_raise():
    """tree_value rejects a node whose map does not fit the reachable values or misses a child."""
    game = family_t3.SequentialPairedTargets(2, 2).game()
    with pytest.raises(ValueError, match="reachable"):
        tree_value(game, ((0, 1), ()))
    with pytest.raises(ValueError, match="no child"):
        tree_value(game, ((0, 0, 1, 1), (((0, 0, 1, 1), ()), ())))
    with pytest.raises(ValueError, match="unknown method"):
        optimal_set(game, "fast")
