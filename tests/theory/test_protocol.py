"""Tests of theory/protocol.py: the relabeling groups, their action, orbits and alignment."""

from __future__ import annotations

import doctest
import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import theory.protocol as protocol_mod
from enumerate.signalling import pair_value, protocol_value
from theory.protocol import (
    Protocol,
    Relabeling,
    agreement,
    best_alignment,
    burnside_count,
    canonical_form,
    canonical_relabeling,
    count_orbits,
    distinct_permutations,
    enumerate_deterministic,
    estimate_protocol,
    group_elements,
    group_order,
    orbit,
    orbit_representatives,
    random_relabeling,
    record_contexts,
    relabel_protocol,
    relabel_receiver,
    same_semantics,
    semantic_partition,
    time_contexts,
)
from theory.protocol_strategies import (
    deterministic_protocols,
    exact_protocols,
    protocol_shapes,
    protocols_with_relabeling,
    relabelings,
    signalling_games,
)

GROUPS = ["G", "Ghat"]


def test_doctests():
    """The module's docstring examples hold (exact small answers)."""
    result = doctest.testmod(protocol_mod)
    assert result.attempted > 0 and result.failed == 0


# --- group axioms ----------------------------------------------------------------------------


@pytest.mark.parametrize("group", GROUPS)
@settings(max_examples=30)
@given(data=st.data())
def test_action_is_a_group_action(group, data):
    """e·µ = µ, (g h)·µ = g·(h·µ) and g⁻¹·(g·µ) = µ, on protocols and on receivers."""
    p, g = data.draw(protocols_with_relabeling(group=group))
    h = data.draw(relabelings(p.n_contexts, p.n_messages, group))
    e = Relabeling.identity(p.n_contexts, p.n_messages)
    assert relabel_protocol(p, e) == p
    assert relabel_protocol(p, g * h) == relabel_protocol(relabel_protocol(p, h), g)
    assert relabel_protocol(relabel_protocol(p, g), g.inverse()) == p
    receiver = np.arange(p.n_contexts * p.n_messages * 2).reshape(p.n_contexts, p.n_messages, 2)
    assert np.array_equal(relabel_receiver(receiver, e), receiver)
    assert np.array_equal(
        relabel_receiver(receiver, g * h), relabel_receiver(relabel_receiver(receiver, h), g)
    )
    if group == "G":
        assert (g * h).is_constant and g.inverse().is_constant


def test_group_orders_and_elements():
    """|G| = K! and |Ĝ| = (K!)^C, and group_elements lists each element once."""
    for n_c, n_m in [(1, 3), (2, 2), (2, 3)]:
        for group in GROUPS:
            elems = list(group_elements(n_c, n_m, group))
            assert len(elems) == len(set(elems)) == group_order(n_c, n_m, group)
            assert all(g.is_constant for g in elems) == (group == "G" or n_c == 1)


def test_random_relabeling_stays_in_group():
    """random_relabeling draws G elements with constant rows, Ĝ elements with free rows."""
    rng = np.random.default_rng(0)
    gs = [random_relabeling(rng, 4, 3, "G") for _ in range(20)]
    assert all(g.is_constant for g in gs)
    hs = [random_relabeling(rng, 4, 3, "Ghat") for _ in range(20)]
    assert not all(h.is_constant for h in hs)


# --- value invariance -------------------------------------------------------------------------


@settings(max_examples=40)
@given(data=st.data())
def test_joint_relabeling_preserves_value(data):
    """V(g·µ, g·π) = V(µ, π) for every g ∈ Ĝ and receiver π, and V(g·µ) = V(µ) (best reply)."""
    shape = data.draw(protocol_shapes())
    n_c, n_x, n_m = shape
    p = data.draw(exact_protocols(shape) | deterministic_protocols(shape))
    prior, reward = data.draw(signalling_games(n_c, n_x))
    n_a = reward.shape[2]
    weights = data.draw(
        st.lists(st.integers(1, 3), min_size=n_c * n_m * n_a, max_size=n_c * n_m * n_a)
    )
    receiver = np.array([Fraction(w) for w in weights], dtype=object).reshape(n_c, n_m, n_a)
    receiver = receiver / receiver.sum(axis=2, keepdims=True)
    g = data.draw(relabelings(n_c, n_m, "Ghat"))
    before = pair_value(prior, reward, p, receiver)
    after = pair_value(prior, reward, relabel_protocol(p, g), relabel_receiver(receiver, g))
    assert before == after
    assert protocol_value(prior, reward, p) == protocol_value(prior, reward, relabel_protocol(p, g))


def test_relabeling_only_the_sender_can_change_the_value():
    """Relabeling the sender alone is not value-preserving (the invariance test has teeth)."""
    prior = np.array([[Fraction(1, 2), Fraction(1, 2)]], dtype=object)
    reward = np.array([[[1, 0], [0, 1]]], dtype=object)
    p = Protocol.deterministic([[0, 1]], 2, exact=True)
    pi = np.array([[[1, 0], [0, 1]]], dtype=object)
    g = Relabeling([[1, 0]])
    assert pair_value(prior, reward, p, pi) == 1
    assert pair_value(prior, reward, relabel_protocol(p, g), pi) == 0
    assert pair_value(prior, reward, relabel_protocol(p, g), relabel_receiver(pi, g)) == 1


# --- orbits, canonical forms, Burnside --------------------------------------------------------

SMALL = [(1, 3, 2), (1, 4, 3), (2, 2, 2), (2, 3, 2), (2, 2, 3), (3, 2, 2)]


@pytest.mark.parametrize("group", GROUPS)
@pytest.mark.parametrize("shape", SMALL)
def test_orbit_enumeration_agrees_with_burnside(shape, group):
    """Brute force + canonicalisation, direct representatives and Burnside give one count."""
    n_c, n_x, n_m = shape
    everything = list(enumerate_deterministic(n_c, n_x, n_m))
    assert len(everything) == n_m ** (n_c * n_x)
    reps = list(orbit_representatives(n_c, n_x, n_m, group))
    expected = burnside_count(n_x, n_m, group, n_contexts=n_c)
    assert count_orbits(everything, group) == len(reps) == len(set(reps)) == expected
    assert {canonical_form(p, group).key() for p in everything} == {r.key() for r in reps}


@pytest.mark.parametrize("group", GROUPS)
@settings(max_examples=25)
@given(data=st.data())
def test_burnside_on_trimmed_supports(group, data):
    """With unsupported rows, representatives still match Burnside on the supported sizes."""
    shape = data.draw(protocol_shapes(max_contexts=2, max_private=3, max_messages=3))
    p = data.draw(deterministic_protocols(shape, trimmed=True))
    n_c, n_x, n_m = shape
    sizes = p.support.sum(axis=1).tolist()
    everything = list(enumerate_deterministic(n_c, n_x, n_m, support=p.support))
    reps = list(orbit_representatives(n_c, n_x, n_m, group, support=p.support))
    assert count_orbits(everything, group) == len(reps) == burnside_count(sizes, n_m, group)


@pytest.mark.parametrize("group", GROUPS)
@settings(max_examples=40)
@given(data=st.data())
def test_canonical_form_constant_on_orbits(group, data):
    """canonical_form(g·µ) = canonical_form(µ) for all g in the group; it is idempotent and
    reached by an element of the group."""
    p, g = data.draw(protocols_with_relabeling(group=group))
    c = canonical_form(p, group)
    assert canonical_form(relabel_protocol(p, g), group) == c
    assert canonical_form(c, group) == c
    h = canonical_relabeling(p, group)
    assert relabel_protocol(p, h) == c
    if group == "G":
        assert h.is_constant


@pytest.mark.parametrize("group", GROUPS)
@pytest.mark.parametrize("shape", [(2, 2, 2), (1, 3, 3), (2, 3, 2)])
def test_canonical_form_distinguishes_orbits(shape, group):
    """Two protocols with one canonical form lie in one orbit: each class of equal canonical
    forms is exactly the orbit of its representative, with the orbit-stabiliser size."""
    n_c, n_x, n_m = shape
    classes: dict[tuple, list[Protocol]] = {}
    for p in enumerate_deterministic(n_c, n_x, n_m):
        classes.setdefault(canonical_form(p, group).key(), []).append(p)
    order = group_order(n_c, n_m, group)
    for members in classes.values():
        orb = orbit(members[0], group)
        assert {q.key() for q in orb} == {q.key() for q in members}
        stabiliser = sum(
            relabel_protocol(members[0], g) == members[0] for g in group_elements(n_c, n_m, group)
        )
        assert len(orb) * stabiliser == order


@settings(max_examples=30)
@given(p=exact_protocols())
def test_randomised_orbit_is_closed(p):
    """The orbit of a randomised protocol is closed under the group and has one canonical form."""
    for group in GROUPS:
        orb = orbit(p, group)
        keys = {q.key() for q in orb}
        assert p.key() in keys
        assert len({canonical_form(q, group).key() for q in orb}) == 1
        g = Relabeling.constant(list(reversed(range(p.n_messages))), p.n_contexts)
        assert relabel_protocol(orb[-1], g).key() in keys


def test_g_orbits_refine_ghat_orbits():
    """Each Ĝ-orbit is a union of G-orbits; with two contexts there are strictly more G-orbits."""
    everything = list(enumerate_deterministic(2, 3, 2))
    assert count_orbits(everything, "G") > count_orbits(everything, "Ghat")
    for p in everything:
        assert {q.key() for q in orbit(p, "G")} <= {q.key() for q in orbit(p, "Ghat")}


# --- semantics --------------------------------------------------------------------------------


@pytest.mark.parametrize("shape", [(2, 3, 2), (1, 4, 3), (2, 2, 3)])
def test_semantic_partition_is_the_ghat_orbit(shape):
    """Deterministic protocols share σ(µ) exactly when they lie in one Ĝ-orbit."""
    everything = list(enumerate_deterministic(*shape))
    by_sigma: dict = {}
    by_orbit: dict = {}
    for p in everything:
        by_sigma.setdefault(semantic_partition(p), set()).add(p.key())
        by_orbit.setdefault(canonical_form(p, "Ghat").key(), set()).add(p.key())
    assert sorted(map(sorted, by_sigma.values())) == sorted(map(sorted, by_orbit.values()))


@settings(max_examples=30)
@given(data=st.data())
def test_semantic_partition_invariant(data):
    """σ(g·µ) = σ(µ) for every g ∈ Ĝ, randomised protocols included."""
    p, g = data.draw(protocols_with_relabeling(group="Ghat"))
    assert same_semantics(p, relabel_protocol(p, g))


def test_semantic_partition_ignores_unsupported_rows():
    """Unsupported private values belong to no block (trimming)."""
    p = Protocol.deterministic([[0, -1, 1, 0]], 2)
    assert semantic_partition(p) == (((0, 3), (2,)),)


# --- estimation and alignment -----------------------------------------------------------------


def test_estimate_protocol_recovers_a_deterministic_protocol():
    """Samples of a deterministic protocol estimate it exactly, with the counts kept."""
    rng = np.random.default_rng(1)
    table = np.array([[0, 2, 1], [1, 1, 0]])
    c = rng.integers(0, 2, 500)
    x = rng.integers(0, 3, 500)
    m = table[c, x]
    est = estimate_protocol(c, x, m, 2, 3, 3)
    assert est.is_deterministic and np.array_equal(est.table, table)
    assert est.counts.sum() == 500
    assert est.occupancy.tolist() == [np.sum(c == 0), np.sum(c == 1)]


def test_estimate_protocol_unsupported_and_smoothing():
    """Rows without data are unsupported (uniform); smoothing makes every row supported."""
    est = estimate_protocol([0], [1], [0], 1, 2, 2)
    assert est.support.tolist() == [[False, True]]
    assert est.kernel[0, 0].tolist() == [0.5, 0.5]
    smooth = estimate_protocol([0], [1], [0], 1, 2, 2, smoothing=1.0)
    assert smooth.support.all() and smooth.kernel[0, 1].tolist() == [2 / 3, 1 / 3]


@pytest.mark.parametrize(
    "args, message",
    [
        (([0, 1], [0], [0], 2, 1, 1), "different lengths"),
        (([0], [3], [0], 1, 2, 2), "private has an index outside"),
        (([0], [0], [0.5], 1, 1, 2), "integer"),
    ],
)
def test_estimate_protocol_bad_input(args, message):
    """Bad sample arrays raise a clear error."""
    with pytest.raises((ValueError, TypeError), match=message):
        estimate_protocol(*args)


@pytest.mark.parametrize("group", GROUPS)
@settings(max_examples=30)
@given(data=st.data())
def test_best_alignment_is_optimal(group, data):
    """best_alignment attains the maximum agreement over every element of the group."""
    shape = data.draw(protocol_shapes(max_contexts=2, max_private=4, max_messages=3))
    src = data.draw(exact_protocols(shape))
    tgt = data.draw(exact_protocols(shape) | deterministic_protocols(shape))
    g = best_alignment(src, tgt, group)
    assert g.is_constant or group == "Ghat"
    best = agreement(relabel_protocol(src, g), tgt)
    for h in group_elements(shape[0], shape[2], group):
        assert agreement(relabel_protocol(src, h), tgt) <= best + 1e-9


def test_best_alignment_recovers_a_planted_relabeling_from_data():
    """Aligning an estimate of µ to an estimate of g·µ recovers g (per context for Ĝ); the
    constant group cannot when g differs across contexts."""
    rng = np.random.default_rng(2)
    table = np.array([[0, 1, 2, 0], [2, 1, 0, 1], [0, 0, 1, 2]])
    g = Relabeling([[1, 2, 0], [0, 2, 1], [2, 1, 0]])
    moved = relabel_protocol(Protocol.deterministic(table, 3), g).table
    c = rng.integers(0, 3, 3000)
    x = rng.integers(0, 4, 3000)
    a = estimate_protocol(c, x, table[c, x], 3, 4, 3)
    b = estimate_protocol(c, x, moved[c, x], 3, 4, 3)
    assert best_alignment(a, b, "Ghat") == g
    gg = best_alignment(a, b, "G")
    assert gg.is_constant
    assert agreement(relabel_protocol(a, gg), b) < agreement(relabel_protocol(a, g), b)


def test_best_alignment_weights_select_contexts():
    """Per-context weights decide which context a G alignment follows."""
    src = Protocol.deterministic([[0, 1], [0, 1]], 2)
    tgt = Protocol.deterministic([[1, 0], [0, 1]], 2)
    assert best_alignment(src, tgt, "G", weights=np.array([3.0, 1.0])).perms[0].tolist() == [1, 0]
    assert best_alignment(src, tgt, "G", weights=np.array([1.0, 3.0])).perms[0].tolist() == [0, 1]
    with pytest.raises(ValueError, match="weights must have shape"):
        best_alignment(src, tgt, "G", weights=np.ones(3))


# --- bad input --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: Relabeling([[0, 0, 1]]), "not a permutation"),
        (lambda: Relabeling([0, 1]), "2-d"),
        (lambda: Protocol(np.array([[[0.5, 0.4]]])), "sums to"),
        (lambda: Protocol(np.array([[[1.5, -0.5]]])), "negative"),
        (lambda: Protocol(np.ones((2, 2))), "3-d"),
        (lambda: Protocol.deterministic([[0, 2]], 2), "outside"),
        (
            lambda: relabel_protocol(Protocol.deterministic([[0]], 2), Relabeling([[0, 1, 2]])),
            "does not fit",
        ),
        (lambda: canonical_form(Protocol.deterministic([[0]], 1), "H"), "unknown relabeling"),
        (
            lambda: best_alignment(
                Protocol.deterministic([[0]], 2), Protocol.deterministic([[0, 1]], 2)
            ),
            "cannot be aligned",
        ),
    ],
)
def test_bad_input_raises_clear_error(build, message):
    """Malformed relabelings and protocols raise ValueError naming the problem."""
    with pytest.raises((ValueError, TypeError), match=message):
        build()


def test_orbit_sizes_small_exact():
    """Exact small orbits: a 2-cell map of 3 values into 3 letters has 6 images under S_3."""
    p = Protocol.deterministic([[0, 0, 1]], 3)
    assert len(orbit(p, "Ghat")) == 6
    q = Protocol.deterministic([[0, 1], [0, 0]], 2)
    assert len(orbit(q, "G")) == 2 and len(orbit(q, "Ghat")) == 4
    assert list(itertools.islice(orbit_representatives(1, 2, 2), 3)) == [
        Protocol.deterministic([[0, 0]], 2),
        Protocol.deterministic([[0, 1]], 2),
    ]


def test_contexts_helpers():
    """Time partitions and public records index contexts; bad edges raise; a G element has one
    distinct permutation."""
    assert time_contexts(np.arange(6), [2, 5]).tolist() == [0, 0, 1, 1, 1, 2]
    with pytest.raises(ValueError, match="strictly increasing"):
        time_contexts([0], [3, 3])
    idx, cells = record_contexts(["a", "b", "a"])
    assert idx.tolist() == [0, 1, 0] and cells == ("a", "b")
    assert distinct_permutations(Relabeling.constant([1, 0], 5)) == 1
    rng = np.random.default_rng(3)
    assert distinct_permutations(random_relabeling(rng, 6, 4, "Ghat")) > 1


@settings(max_examples=10)
@given(data=st.data())
def test_joint_relabeling_preserves_the_decpomdp_return(data):
    """On the paired-target game written as a DecPOMDP, theory.evaluate.expected_return of
    (sender µ, receiver π) equals that of (g·µ, g·π) for g ∈ Ĝ, exactly."""
    from enumerate.family_t3 import PairedTargets
    from enumerate.protocols import to_decpomdp
    from theory.evaluate import AgentPolicy, expected_return

    k = 3
    model = to_decpomdp(PairedTargets(k).game())
    p = data.draw(deterministic_protocols((1, 4, k)))
    receiver = np.zeros((1, k, 4), dtype=np.int64)
    for m in range(k):
        receiver[0, m, data.draw(st.integers(0, 3))] = 1
    g = data.draw(relabelings(1, k, "Ghat"))

    def policies(protocol, recv):
        table = protocol.table[0]
        sender = AgentPolicy(
            actions={},
            messages={((), ()): 0, **{((o,), ((0, 0),)): int(table[o]) for o in range(4)}},
            default_action=0,
        )
        acts = {((0,), ((0, 0), (m, 0))): int(np.argmax(recv[0, m])) for m in range(k)}
        return sender, AgentPolicy(actions={((), ((0, 0),)): 0, **acts})

    before = expected_return(model, policies(p, receiver))
    after = expected_return(model, policies(relabel_protocol(p, g), relabel_receiver(receiver, g)))
    assert isinstance(before, Fraction) and before == after
