r"""Checks of the assumptions T3 needs, on a given finite game: A3, A4, A9 (and why they matter).

Every check returns an :class:`AssumptionCheck` with its numbers and, when the assumption
fails, a witness. Definitions used here (finite, deterministic, trimmed protocols; see
``enumerate.protocols``):

* **A3 binding rate**: :math:`R = \log_2 K < R_0`, :math:`R_0 = \log_2 K_0` with :math:`K_0`
  the smallest alphabet whose optimum reaches the full-information envelope. Witness when it
  fails: an optimal protocol at rate ``R`` that attains the envelope.
* **A4 κ-diversity** (defined for one-step games): every optimal semantic partition loses at
  least :math:`\kappa > 0` when any two of its cells are merged,
  :math:`\kappa = \min_{\sigma^* , i<j} V^* - V(\sigma^*_{i \cup j})`. A merge is a feasible
  deviation with different semantics, so the margin satisfies :math:`\eta \le \kappa`.
  Witness when it fails: a merge that loses nothing.
* **A9 reward genericity**: distinct semantic protocols do not tie. ``scope="optimum"`` (what
  identifiability needs) looks for a tie at the top; ``scope="all"`` at any value. Witness: two
  semantic partitions and their common value.

:func:`a9_load_bearing` and :func:`a3_load_bearing` assemble the exact evidence that these
assumptions cannot be dropped.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

from enumerate import family_t3, sweep_t3
from enumerate.protocols import (
    TreeGame,
    enumerate_representatives,
    full_information_value,
    optimal_set,
    semantic_tree,
    tree_value,
)

__all__ = [
    "AssumptionCheck",
    "a3_load_bearing",
    "a9_load_bearing",
    "binding_rate",
    "kappa_diversity",
    "reward_genericity",
]


@dataclass(frozen=True)
class AssumptionCheck:
    """The verdict on one assumption: its numbers, and a witness when it fails."""

    label: str
    holds: bool
    numbers: dict = field(default_factory=dict)
    witness: object | None = None
    defined: bool = True
    reason: str = ""

    def __bool__(self) -> bool:
        return self.holds


def binding_rate(game: TreeGame, max_messages: int | None = None) -> AssumptionCheck:
    """A3 at the game's alphabet: is ``log2 K`` strictly below ``R0``?"""
    envelope = full_information_value(game)
    cap = max_messages or max(max(len(set(step)) for step in game.info), game.n_messages)
    values: dict[int, Fraction] = {}
    k0 = None
    for k in range(1, cap + 1):
        values[k] = optimal_set(game.with_messages(k)).value
        if values[k] == envelope:
            k0 = k
            break
    if k0 is None:
        raise ValueError(f"no alphabet up to {cap} reaches the envelope of {game.name!r}")
    binding = game.n_messages < k0
    numbers = {
        "K": game.n_messages,
        "rate_bits": game.bits,
        "K0": k0,
        "r0_bits": math.log2(k0),
        "envelope": envelope,
        "values": values,
    }
    witness = None
    if not binding:
        witness = optimal_set(game).representatives[0]
    return AssumptionCheck("A3", binding, numbers, witness)


def _merges(node, n_messages: int):
    f, children = node
    used = sorted(set(f))
    for i, a in enumerate(used):
        for b in used[i + 1 :]:
            yield (a, b), (tuple(a if m == b else m for m in f), children)


def kappa_diversity(game: TreeGame) -> AssumptionCheck:
    """A4 on a one-step game: the least value lost by merging two cells of an optimum."""
    if game.horizon != 1:
        return AssumptionCheck(
            "A4",
            False,
            defined=False,
            reason="κ-diversity is checked on one-step games (cell merges at a history would "
            "also have to merge the subtrees below it)",
        )
    opt = optimal_set(game)
    losses = []
    for rep in opt.representatives:
        for cells, merged in _merges(rep, game.n_messages):
            losses.append((opt.value - tree_value(game, merged), rep, cells))
    if not losses:
        return AssumptionCheck(
            "A4", False, defined=False, reason="the optimum has a single cell: nothing to merge"
        )
    kappa, rep, cells = min(losses, key=lambda t: t[0])
    numbers = {"kappa": kappa, "margin": opt.margin, "merges": len(losses)}
    witness = None if kappa > 0 else {"protocol": rep, "merged_cells": cells}
    return AssumptionCheck("A4", kappa > 0, numbers, witness)


def reward_genericity(game: TreeGame, scope: str = "optimum") -> AssumptionCheck:
    """A9: do distinct semantic protocols tie (at the optimum, or anywhere)?"""
    if scope not in ("optimum", "all"):
        raise ValueError(f"scope must be 'optimum' or 'all', got {scope!r}")
    by_value: dict[Fraction, list] = {}
    for value, rep in enumerate_representatives(game):
        by_value.setdefault(value, []).append(rep)
    top = max(by_value)
    tied = {v: reps for v, reps in by_value.items() if len(reps) > 1}
    numbers = {
        "semantic_protocols": sum(len(r) for r in by_value.values()),
        "distinct_values": len(by_value),
        "tied_values": len(tied),
        "optimum": top,
        "optimal_semantics": len(by_value[top]),
    }
    if scope == "optimum":
        bad = top if top in tied else None
    else:
        bad = max(tied) if tied else None
    witness = None
    if bad is not None:
        a, b = tied[bad][:2]
        witness = {
            "value": bad,
            "semantics": (semantic_tree(game, a), semantic_tree(game, b)),
            "protocols": (a, b),
        }
    return AssumptionCheck("A9", bad is None, numbers, witness)


def a9_load_bearing(
    seeds: Sequence[int] = (0, 1, 2, 3, 4), scale: Fraction = Fraction(1, 100)
) -> AssumptionCheck:
    """A9 is load-bearing, exactly.

    1. Paired targets at K = 3: the rate binds (A3 holds), A9 fails at the optimum and the
       optimal set is two Ĝ-orbits.
    2. Each generic perturbation of the rewards (``scale · u``, one per seed) restores A9 and
       a single optimal orbit.
    3. Identifiability along the rate (K = 1..6) is non-monotone.
    4. Identifiability along the task weight of the mirrored tasks (K = 3) is non-monotone,
       failing exactly at the symmetric mixture w = 1/2.
    """
    base = family_t3.PairedTargets(3).game()
    a3 = binding_rate(base)
    a9 = reward_genericity(base)
    orbits = optimal_set(base).n_orbits
    perturbed = []
    for seed in seeds:
        game = family_t3.perturb_rewards(base, scale, seed)
        perturbed.append(
            {
                "seed": seed,
                "orbits": optimal_set(game).n_orbits,
                "a9": reward_genericity(game).holds,
            }
        )
    rate_rows = sweep_t3.rate_sweep(lambda k: family_t3.PairedTargets(k).game())
    rate_flags = [r.identifiable for r in rate_rows]
    weight_rows = sweep_t3.task_weight_sweep(ks=(3,))[3]
    weight_flags = [r.identifiable for r in weight_rows]
    failing_weights = [r.parameter for r in weight_rows if not r.identifiable]
    numbers = {
        "k3_binding": a3.holds,
        "k3_a9": a9.holds,
        "k3_orbits": orbits,
        "perturbed": perturbed,
        "rate_K": [r.K for r in rate_rows],
        "rate_identifiable": rate_flags,
        "rate_non_monotone": sweep_t3.is_non_monotone(rate_flags),
        "weights": [r.parameter for r in weight_rows],
        "weight_identifiable": weight_flags,
        "weight_non_monotone": sweep_t3.is_non_monotone(weight_flags),
        "failing_weights": failing_weights,
    }
    holds = (
        a3.holds
        and not a9.holds
        and orbits == 2
        and all(p["orbits"] == 1 and p["a9"] for p in perturbed)
        and numbers["rate_non_monotone"]
        and numbers["weight_non_monotone"]
    )
    witness = None if holds else numbers
    return AssumptionCheck("A9 load-bearing", holds, numbers, witness)


def a3_load_bearing(n_bits: int = 2) -> AssumptionCheck:
    """A3 is needed: on parity the rate stops binding at K = 3 and the optimum splits."""
    binding_k2 = binding_rate(family_t3.Parity(n_bits, 2).game())
    game = family_t3.Parity(n_bits, 3).game()
    a3 = binding_rate(game)
    orbits = optimal_set(game).n_orbits
    numbers = {"K2_binding": binding_k2.holds, "K3_binding": a3.holds, "K3_orbits": orbits}
    holds = (not a3.holds) and orbits > 1
    return AssumptionCheck("A3 load-bearing", holds, numbers, None if holds else numbers)
