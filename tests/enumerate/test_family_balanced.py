"""The tabular abstraction of uav_ugv_balanced: T3's exact prediction for the arena."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np
import pytest

from empirics.arenas.uav_ugv_balanced import default_config
from enumerate.family_balanced import (
    TIME_COST,
    BalancedContexts,
    prediction,
    product_orbits,
    product_protocols,
    reachable_stops,
)
from theory.protocol import Protocol, best_alignment, count_orbits, same_semantics


def test_reachable_stops_follows_the_geometry():
    """The default horizon reaches two sectors (any two: the opposite hop fits), a shorter
    one only the first, a faster UGV three; a horizon too short for one reaches none."""
    cfg = default_config()
    assert reachable_stops(cfg) == 2
    assert reachable_stops(dataclasses.replace(cfg, horizon=100)) == 1
    assert reachable_stops(dataclasses.replace(cfg, ugv_speed=2.5)) == 3
    assert reachable_stops(dataclasses.replace(cfg, horizon=20)) == 0


def test_the_arena_prediction_is_one_ghat_orbit_and_many_g_orbits():
    """With the step cost as a tie-break (what the learners maximise), at the arena's 2 bits
    and four headings: V* = 1 - 1/64, the optimum is every per-context bijection
    (24^4 = 331776 protocols), exactly one Ĝ-orbit and 24^3 = 13824 G-orbits."""
    row = prediction(BalancedContexts(payoff="success_then_time"))
    assert row.stops == 2
    assert row.value == 1 - TIME_COST
    assert row.n_optimal == 24**4
    assert (row.orbits_ghat, row.orbits_g) == (1, 24**3)
    assert row.one_ghat_many_g and row.context_partitions == 1
    one_shot = prediction(BalancedContexts(payoff="one_shot"))
    assert (one_shot.value, one_shot.orbits_ghat, one_shot.orbits_g) == (1, 1, 13824)


def test_world_and_body_codes_are_one_ghat_orbit_not_one_g_orbit():
    """The code naming the world sector and the code naming the body sector (x - c) are both
    optimal, share their semantics (one Ĝ-orbit), and no single relabeling maps one onto the
    other: G-alignment (theory.protocol.best_alignment, as cross-play uses it) leaves 3 of
    4 contexts disagreeing, Ĝ-alignment none."""
    game = BalancedContexts(payoff="success_then_time")
    world = Protocol.deterministic([[x for x in range(4)] for _ in range(4)], 4, exact=True)
    body = Protocol.deterministic(
        [[(x - c) % 4 for x in range(4)] for c in range(4)], 4, exact=True
    )
    best = prediction(game).value
    assert game.value(world) == best and game.value(body) == best
    assert same_semantics(world, body)
    assert count_orbits([world, body], "Ghat") == 1 and count_orbits([world, body], "G") == 2
    for group, agree in (("G", 4), ("Ghat", 16)):
        g = best_alignment(world, body, group)
        moved = g.perms[np.arange(4)[:, None], world.table]
        assert int(np.sum(moved == body.table)) == agree


def test_product_orbits_equal_direct_counts_on_two_contexts():
    """On two headings the product formula (Ĝ: product of per-context counts; G: Burnside)
    gives the orbit counts theory.protocol.count_orbits finds on every optimal protocol."""
    for payoff, k in (("success_then_time", 4), ("success", 2), ("one_shot", 3)):
        game = BalancedContexts(n_contexts=2, n_messages=k, payoff=payoff)
        optima = [game.context_optimum(c)[1] for c in range(2)]
        every = list(product_protocols(optima))
        assert len(every) == len(optima[0]) * len(optima[1])
        assert product_orbits(optima, k) == (
            count_orbits(every, "Ghat"),
            count_orbits(every, "G"),
        ), (payoff, k)
        best = max(game.value(p) for p in every[:3])
        assert all(game.value(p) == best for p in every[:: max(1, len(every) // 7)])


def test_context_optimum_against_brute_force():
    """The per-context optimum from orbit representatives equals the one found by valuing
    every one of the K^4 maps (one context, K = 3, two stops with the time cost)."""
    game = BalancedContexts(n_contexts=1, n_messages=3, payoff="success_then_time")
    value, maps = game.context_optimum(0)
    import itertools

    scored = {}
    for t in itertools.product(range(3), repeat=4):
        p = Protocol.deterministic([t], 3, exact=True)
        scored[t] = game.value(p)
    top = max(scored.values())
    assert value == top
    assert {tuple(p.table[0]) for p in maps} == {t for t, v in scored.items() if v == top}
    # three messages: one pair shares a message, found second, so V = 1 - (1/64)(5/4)
    assert value == 1 - Fraction(1, 64) * Fraction(5, 4)


@pytest.mark.slow
def test_success_alone_does_not_identify_the_code():
    """On success alone the 2-bit rate does not bind: every per-context partition into
    blocks of at most two sectors is optimal (10 per context), so 10^4 Ĝ-orbits; at one bit
    the two-pair partitions (3 per context) already succeed always."""
    row = prediction(BalancedContexts(payoff="success"))
    assert (row.value, row.context_partitions, row.orbits_ghat) == (1, 10, 10**4)
    assert not row.one_ghat_many_g
    one_bit = prediction(BalancedContexts(n_messages=2, payoff="success"))
    assert (one_bit.value, one_bit.orbits_ghat, one_bit.orbits_g) == (1, 81, 648)


def test_bad_games_are_refused():
    """Unknown payoffs, empty games and impossible stop counts are ValueErrors."""
    with pytest.raises(ValueError, match="payoff"):
        BalancedContexts(payoff="return")
    with pytest.raises(ValueError, match="stops"):
        BalancedContexts(stops=5)
    with pytest.raises(ValueError, match="n_contexts"):
        BalancedContexts(n_contexts=0)


def test_module_doctests_run():
    """The module's docstring example (the arena's prediction) gives the stated output."""
    import doctest

    import enumerate.family_balanced as mod

    result = doctest.testmod(mod)
    assert result.attempted > 0 and result.failed == 0
