r"""The T3 identifiability table and its rate, task-weight and credit sweeps, computed exactly.

Every row enumerates one deterministic protocol per Ĝ-orbit
(:func:`enumerate.protocols.enumerate_representatives`), so ``orbits`` is the number of optimal
semantic protocols and ``identifiable`` means exactly one. ``binding`` is assumption A3,
:math:`R = \log_2 K < R_0`, with :math:`R_0 = \log_2 K_0` and :math:`K_0` the smallest alphabet
whose optimum reaches the full-information envelope (alphabets are integers, so the distortion
:math:`\delta^*(R)` is a step function of :math:`\lfloor 2^R \rfloor` and its first zero is at
:math:`K_0`).

>>> rows = identifiability_table()
>>> [(r.K, str(r.value), r.orbits, r.identifiable, r.binding) for r in rows]
[(2, '19/20', 1, True, True), (3, '39/40', 2, False, True), (4, '1', 1, True, False)]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from fractions import Fraction
from functools import cache

from enumerate import family_t3
from enumerate.protocols import (
    TreeGame,
    canonical_g,
    full_information_value,
    ghat_orbit,
    optimal_set,
)

__all__ = [
    "IdentifiabilityRow",
    "credit_sweep",
    "identifiability_row",
    "identifiability_table",
    "is_non_monotone",
    "optimal_values",
    "rate_sweep",
    "saturating_alphabet",
    "sequential_orbits",
    "task_weight_sweep",
]


@dataclass(frozen=True)
class IdentifiabilityRow:
    """One row: the alphabet, its rate, A3, V*, the optimal Ĝ-orbits and the margin η."""

    K: int
    bits: float
    binding: bool
    r0_bits: float
    value: Fraction
    orbits: int
    identifiable: bool
    margin: Fraction | None
    envelope: Fraction
    label: str = ""
    parameter: Fraction | None = None

    def as_dict(self) -> dict:
        d = asdict(self)
        for key in ("value", "margin", "envelope", "parameter"):
            if d[key] is not None:
                d[key] = str(d[key])
        return d


def optimal_values(game: TreeGame, ks: Iterable[int]) -> dict[int, Fraction]:
    """V*(K) for every alphabet size in ``ks``."""
    return {k: optimal_set(game.with_messages(k)).value for k in ks}


def saturating_alphabet(game: TreeGame, max_messages: int | None = None) -> int:
    """K0: the smallest alphabet whose optimum equals the full-information envelope.

    For a one-step game K0 is at most the number of private values; the search is capped by
    ``max_messages`` (default: the largest number of private values at any step). Raises
    ValueError when no alphabet up to the cap saturates.
    """
    envelope = full_information_value(game)
    cap = max_messages or max(len(set(step)) for step in game.info)
    for k in range(1, cap + 1):
        if optimal_set(game.with_messages(k)).value == envelope:
            return k
    raise ValueError(f"no alphabet up to {cap} reaches the envelope {envelope} of {game.name!r}")


def identifiability_row(
    game: TreeGame,
    k0: int | None = None,
    label: str = "",
    parameter: Fraction | None = None,
) -> IdentifiabilityRow:
    """The row of ``game`` at its own alphabet ``game.n_messages``."""
    opt = optimal_set(game)
    k0 = saturating_alphabet(game) if k0 is None else k0
    return IdentifiabilityRow(
        K=game.n_messages,
        bits=game.bits,
        binding=game.n_messages < k0,
        r0_bits=math.log2(k0),
        value=opt.value,
        orbits=opt.n_orbits,
        identifiable=opt.n_orbits == 1,
        margin=opt.margin,
        envelope=full_information_value(game),
        label=label or game.name,
        parameter=parameter,
    )


def identifiability_table(
    ks: Sequence[int] = (2, 3, 4), credit: Fraction = family_t3.NEAR_MISS_CREDIT
) -> list[IdentifiabilityRow]:
    """The paired-target table: one row per alphabet, symmetric credit ``credit``."""

    def family(k: int) -> TreeGame:
        return family_t3.PairedTargets(k, credits=(credit, credit)).game()

    k0 = saturating_alphabet(family(1))
    return [identifiability_row(family(k), k0=k0) for k in ks]


def rate_sweep(
    family: Callable[[int], TreeGame], ks: Sequence[int] = tuple(range(1, 7))
) -> list[IdentifiabilityRow]:
    """Rows of ``family(K)`` over the alphabets ``ks`` (R0 from the family at K = 1)."""
    k0 = saturating_alphabet(family(1))
    return [identifiability_row(family(k), k0=k0) for k in ks]


def task_weight_sweep(
    weights: Sequence[Fraction] = tuple(Fraction(i, 8) for i in range(9)),
    ks: Sequence[int] = (2, 3),
) -> dict[int, list[IdentifiabilityRow]]:
    """Rows of the mirrored-task mixture over task weights, per alphabet size."""
    out: dict[int, list[IdentifiabilityRow]] = {}
    for k in ks:
        rows = []
        for w in weights:
            game = family_t3.mirrored_tasks(Fraction(w), k).game()
            rows.append(identifiability_row(game, label=f"w={w}", parameter=Fraction(w)))
        out[k] = rows
    return out


def credit_sweep(
    credits: Sequence[Fraction] = tuple(Fraction(i, 10) for i in range(1, 10)),
    ks: Sequence[int] = (2, 3, 4),
) -> dict[Fraction, list[IdentifiabilityRow]]:
    """The table at every near-miss credit: the verdicts do not depend on ``c ∈ (0, 1)``."""
    return {Fraction(c): identifiability_table(ks, credit=Fraction(c)) for c in credits}


def sequential_orbits(horizon: int = 2, n_messages: int = 2, recall: bool = True) -> dict:
    """Optimal-set orbit counts of the sequential family under Ĝ and under G (a fresh dict;
    the enumeration is done once per argument tuple and process)."""
    return dict(_sequential_orbits(int(horizon), int(n_messages), bool(recall)))


@cache
def _sequential_orbits(horizon: int, n_messages: int, recall: bool) -> tuple:
    fam = family_t3.SequentialPairedTargets(horizon, n_messages, recall=recall)
    game = fam.game()
    opt = optimal_set(game)
    members = [m for rep in opt.representatives for m in ghat_orbit(rep, n_messages)]
    g_orbits = len({canonical_g(m, n_messages) for m in members})
    return (
        ("horizon", horizon),
        ("K", n_messages),
        ("value", opt.value),
        ("optimal_protocols", len(members)),
        ("orbits_Ghat", opt.n_orbits),
        ("orbits_G", g_orbits),
    )


def is_non_monotone(flags: Sequence[bool]) -> bool:
    """True when the sequence of verdicts changes direction: a True–False–True (or
    False–True–False) pattern occurs along it.

    >>> is_non_monotone([True, False, True]), is_non_monotone([True, True, False])
    (True, False)
    """
    changes = [b for a, b in zip(flags, flags[1:]) if a != b]
    return len(changes) >= 2
