r"""The finite families of the T3 identifiability checks.

Three constructions, each a :class:`enumerate.protocols.TreeGame` built from documented
parameters. Values below are derived by hand; tests and ``proofs_checks.t3`` reproduce them by
exhaustive enumeration.

Paired targets (the identifiability table)
------------------------------------------
Four equally likely targets ``x ∈ {0, 1, 2, 3}`` sit in two fixed pairs, A = {0, 1} and
B = {2, 3} (think of two landing pads, each with two slots). The sender sees ``x`` and sends one
of ``K`` symbols; the receiver picks a target ``a``. The score follows the ten-ring convention of
target scoring, normalised to [0, 1]: a hit scores 10/10, a *near miss* (the other target of the
same pair, one ring out) scores 9/10, a target of the other pair is off the face and scores 0.
So ``r(x, x) = 1``, ``r(x, x ⊕ 1) = c`` with ``c = 9/10``, and 0 otherwise. With per-pair
credits ``(c_A, c_B)`` the family is the same with ``c`` replaced by the pair's credit.

A deterministic one-step protocol is a partition of the four targets into at most ``K`` cells
(its semantic partition); the receiver then picks the best target in each cell. By hand, with a
uniform prior and one credit ``c ∈ (0, 1)``:

=====  ==========  ================  ================================  =========
``K``  bits        :math:`V^*`       optimal partitions (Ĝ-orbits)     c = 9/10
=====  ==========  ================  ================================  =========
1      0           (1 + c)/4         {0123}                            0.4750
2      1           (1 + c)/2         {01 | 23}                         0.9500
3      log2 3      (3 + c)/4         {0 | 1 | 23} and {01 | 2 | 3}     0.9750
4      2           1                 {0 | 1 | 2 | 3}                   1.0000
=====  ==========  ================  ================================  =========

(e.g. at K = 2: keeping the pairs gives 1/2 · (1 + c); a 1|3 split gives (2 + c)/4; a split
across pairs gives 1/2. At K = 3 one pair is resolved and the other is not; the two choices are
mirror images and tie, whatever ``c`` is.) The envelope (full information) is 1 and is first
reached at K = 4, so :math:`R_0 = 2` bits: the rate binds at K = 2, 3. Identifiability is
therefore non-monotone in the rate (yes, no, yes), and the K = 3 failure is a reward tie between
distinct semantic partitions (A9), not a slack rate: any generic perturbation of the rewards
(for instance ``c_A ≠ c_B``) leaves one optimal orbit.

Note on the credit: the table's :math:`V^*(2) = (1 + c)/2` pins ``c`` once ``V^*(2)`` is fixed,
so agreement of that single number is equivalent to the choice ``c = 9/10``; the other values,
every orbit count and every identifiability verdict follow without further freedom, and the
verdicts hold for every ``c ∈ (0, 1)`` (see ``enumerate.sweep_t3.credit_sweep``).

Mirrored tasks (the task-weight sweep)
--------------------------------------
A task family of two tasks on the paired targets: task A resolves pair A finely (near-miss
credit ``fine = 1/2`` in A, ``coarse = 9/10`` in B) and task B is its mirror image. The team
optimises the mixture with weight ``w`` on task A, i.e. credits
``(c_A, c_B) = (w·fine + (1−w)·coarse, w·coarse + (1−w)·fine)``. At K = 3 the optimum resolves
the pair with the smaller credit, uniquely unless ``c_A = c_B``, i.e. ``w = 1/2``: the symmetric
mixture. Identifiability at K = 3 is yes / no / yes along ``w``.

Sequential paired targets (why the group must be Ĝ)
---------------------------------------------------
``H`` steps; a fresh target ``x_t`` is drawn each step, independently and uniformly; the sender
sees ``x_t`` at step ``t`` (or all of ``x_0..x_t`` with ``recall=True``) and sends one of ``K``
symbols; the receiver, who has seen all messages so far, picks ``a_t`` and scores
``r(x_t, a_t)``. The contexts are the public histories of messages. At K = 2 the optimum sends
the pair of ``x_t`` at every step and every history, with a free choice of which symbol means
"pair A" at each of the ``2^H − 1`` reachable histories: ``2^(2^H − 1)`` optimal protocols, one
semantic protocol, hence **one Ĝ-orbit**, but G (one permutation for all histories, acting
freely) splits them into ``2^(2^H − 2)`` orbits: **4 G-orbits at H = 2**, 64 at H = 3.
:math:`V^* = H (1 + c)/2`.

Parity (the interpretability tax)
---------------------------------
The sender sees ``n`` fair bits ``x``; the receiver guesses their parity ``⊕x`` and scores 1 if
right. By hand:

* silent (K = 1): any guess is right half the time, :math:`V^* = 1/2`;
* K ≥ 2: send the parity, :math:`V^* = 1`; at K = 2 the optimal protocols are "parity" and "its
  complement" — 2 protocols, **one orbit**;
* K = 3: the rate no longer binds; every partition into ≤ 3 cells that does not mix even and odd
  strings is optimal: the even strings (``2^(n−1)`` of them) or the odd ones may be split in two,
  :math:`1 + 2\,(2^{2^{n-1}-1} - 1)` semantic partitions — 3 at n = 2, 15 at n = 3 — each orbit of
  size 3! = 6, so 18 and 90 optimal protocols: not identifiable (A3 fails);
* a *literal* (interpretable) code, whose message is a function of one coordinate ``x_i`` only,
  carries no information about the parity when ``n ≥ 2``: value 1/2 at every K. The
  interpretability tax :math:`V^* - V_{\text{literal}} = 1/2` is the whole value of
  communication.

=====  =====  ========  ==============  =========  ================  ===========
``n``  ``K``  V*        # optimal µ     # orbits   V literal (best)  tax
=====  =====  ========  ==============  =========  ================  ===========
2      1      1/2       1               1          1/2               0
2      2      1         2               1          1/2               1/2
2      3      1         18              3          1/2               1/2
3      2      1         2               1          1/2               1/2
3      3      1         90              15         1/2               1/2
=====  =====  ========  ==============  =========  ================  ===========

>>> from enumerate.protocols import optimal_set
>>> [str(optimal_set(PairedTargets(k).game()).value) for k in (1, 2, 3, 4)]
['19/40', '19/20', '39/40', '1']
>>> optimal_set(Parity(2, 3).game()).n_orbits
3
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from enumerate.protocols import TreeGame

__all__ = [
    "COARSE_CREDIT",
    "FINE_CREDIT",
    "NEAR_MISS_CREDIT",
    "PARITY_HAND_VALUES",
    "PAIRED_TARGETS_HAND_VALUES",
    "Parity",
    "PairedTargets",
    "SequentialPairedTargets",
    "literal_protocol_values",
    "mirrored_tasks",
    "paired_targets_hand_value",
    "parity_hand_orbits_k3",
    "perturb_rewards",
]

#: ten-ring scoring: a hit is 10/10, one ring out (the pair partner) is 9/10
NEAR_MISS_CREDIT = Fraction(9, 10)
#: the mirrored tasks: the finely resolved pair gives half credit, the other the ten-ring credit
FINE_CREDIT = Fraction(1, 2)
COARSE_CREDIT = Fraction(9, 10)

N_TARGETS = 4


def _paired_reward(credits: tuple[Fraction, Fraction]) -> tuple[tuple[Fraction, ...], ...]:
    rows = []
    for x in range(N_TARGETS):
        credit = credits[x // 2]
        rows.append(
            tuple(
                Fraction(1) if a == x else (credit if a == x ^ 1 else Fraction(0))
                for a in range(N_TARGETS)
            )
        )
    return tuple(rows)


def _check_prior(prior, n: int) -> tuple[Fraction, ...]:
    prior = tuple(Fraction(p) for p in prior)
    if len(prior) != n or any(p < 0 for p in prior) or sum(prior) != 1:
        raise ValueError(f"prior must be {n} non-negative probabilities summing to 1, got {prior}")
    return prior


def _check_credit(c: Fraction, what: str) -> Fraction:
    c = Fraction(c)
    if not 0 <= c <= 1:
        raise ValueError(f"{what} must lie in [0, 1], got {c}")
    return c


@dataclass(frozen=True)
class PairedTargets:
    """Four targets in two pairs, a K-symbol channel, near-miss credit per pair (one step)."""

    n_messages: int
    credits: tuple[Fraction, Fraction] = (NEAR_MISS_CREDIT, NEAR_MISS_CREDIT)
    prior: tuple[Fraction, ...] = (Fraction(1, 4),) * 4

    def __post_init__(self) -> None:
        if len(self.credits) != 2:
            raise ValueError("credits must be one near-miss credit per pair (two values)")
        credits = tuple(_check_credit(c, "a near-miss credit") for c in self.credits)
        object.__setattr__(self, "credits", credits)
        object.__setattr__(self, "prior", _check_prior(self.prior, N_TARGETS))
        if self.n_messages < 1:
            raise ValueError(f"n_messages must be >= 1, got {self.n_messages}")

    @property
    def reward(self) -> tuple[tuple[Fraction, ...], ...]:
        """``reward[x][a]``."""
        return _paired_reward(self.credits)

    def game(self) -> TreeGame:
        c = self.credits
        name = f"paired targets K={self.n_messages} c=({c[0]}, {c[1]})"
        return TreeGame(
            prob=self.prior,
            info=(tuple(range(N_TARGETS)),),
            reward=(self.reward,),
            n_messages=self.n_messages,
            name=name,
        )


def paired_targets_hand_value(n_messages: int, credit: Fraction = NEAR_MISS_CREDIT) -> Fraction:
    """The hand-derived V* of the symmetric uniform family (table in the module docstring)."""
    c = Fraction(credit)
    if n_messages < 1:
        raise ValueError("n_messages must be >= 1")
    return {1: (1 + c) / 4, 2: (1 + c) / 2, 3: (3 + c) / 4}.get(n_messages, Fraction(1))


#: K -> (V*, number of optimal Ĝ-orbits), by hand, for c = 9/10 (module docstring)
PAIRED_TARGETS_HAND_VALUES = {
    1: (Fraction(19, 40), 1),
    2: (Fraction(19, 20), 1),
    3: (Fraction(39, 40), 2),
    4: (Fraction(1), 1),
}


def mirrored_tasks(
    weight: Fraction,
    n_messages: int,
    fine: Fraction = FINE_CREDIT,
    coarse: Fraction = COARSE_CREDIT,
) -> PairedTargets:
    """The weight-``w`` mixture of task A (pair A resolved finely) and its mirror task B."""
    w = _check_credit(weight, "the task weight")
    fine = _check_credit(fine, "fine")
    coarse = _check_credit(coarse, "coarse")
    credits = (w * fine + (1 - w) * coarse, w * coarse + (1 - w) * fine)
    return PairedTargets(n_messages, credits=credits)


@dataclass(frozen=True)
class SequentialPairedTargets:
    """``horizon`` independent paired-target rounds over a K-symbol channel per step."""

    horizon: int
    n_messages: int
    credits: tuple[Fraction, Fraction] = (NEAR_MISS_CREDIT, NEAR_MISS_CREDIT)
    recall: bool = False

    def __post_init__(self) -> None:
        if self.horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {self.horizon}")
        if self.n_messages < 1:
            raise ValueError(f"n_messages must be >= 1, got {self.n_messages}")
        credits = tuple(_check_credit(c, "a near-miss credit") for c in self.credits)
        object.__setattr__(self, "credits", credits)

    def game(self) -> TreeGame:
        h = self.horizon
        outcomes = list(itertools.product(range(N_TARGETS), repeat=h))
        prob = tuple(Fraction(1, N_TARGETS**h) for _ in outcomes)
        if self.recall:
            info = tuple(tuple(_code(x[: t + 1]) for x in outcomes) for t in range(h))
        else:
            info = tuple(tuple(x[t] for x in outcomes) for t in range(h))
        r = _paired_reward(self.credits)
        reward = tuple(tuple(r[x[t]] for x in outcomes) for t in range(h))
        name = f"sequential paired targets H={h} K={self.n_messages}" + (
            " recall" if self.recall else ""
        )
        return TreeGame(prob, info, reward, self.n_messages, name)

    @property
    def hand_value_k2(self) -> Fraction:
        """V* at K = 2 with equal credits: H (1 + c)/2."""
        return self.horizon * (1 + self.credits[0]) / 2


def _code(xs: tuple[int, ...]) -> int:
    out = 0
    for v in xs:
        out = out * N_TARGETS + v
    return out


@dataclass(frozen=True)
class Parity:
    """``n_bits`` fair bits seen by the sender; the receiver guesses the parity (one step)."""

    n_bits: int
    n_messages: int

    def __post_init__(self) -> None:
        if self.n_bits < 1 or self.n_messages < 1:
            raise ValueError("n_bits and n_messages must be >= 1")

    def outcomes(self) -> list[tuple[int, ...]]:
        return list(itertools.product((0, 1), repeat=self.n_bits))

    def game(self) -> TreeGame:
        xs = self.outcomes()
        prob = tuple(Fraction(1, len(xs)) for _ in xs)
        info = (tuple(range(len(xs))),)
        reward = (tuple(tuple(Fraction(int(a == sum(x) % 2)) for a in (0, 1)) for x in xs),)
        return TreeGame(prob, info, reward, self.n_messages, f"parity n={self.n_bits}")


def parity_hand_orbits_k3(n_bits: int) -> int:
    """Optimal semantic partitions at K = 3, by hand: 1 + 2 (2^(2^(n-1) - 1) − 1)."""
    return 1 + 2 * (2 ** (2 ** (n_bits - 1) - 1) - 1)


#: (n, K) -> (V*, # optimal protocols, # optimal orbits, best literal value, tax), by hand
PARITY_HAND_VALUES = {
    (2, 1): (Fraction(1, 2), 1, 1, Fraction(1, 2), Fraction(0)),
    (2, 2): (Fraction(1), 2, 1, Fraction(1, 2), Fraction(1, 2)),
    (2, 3): (Fraction(1), 18, 3, Fraction(1, 2), Fraction(1, 2)),
    (3, 2): (Fraction(1), 2, 1, Fraction(1, 2), Fraction(1, 2)),
    (3, 3): (Fraction(1), 90, 15, Fraction(1, 2), Fraction(1, 2)),
}


def literal_protocol_values(family: Parity) -> list[Fraction]:
    """Values of every literal protocol: the message a function of a single coordinate.

    For each coordinate ``i`` and each map ``{0,1} -> [K]`` the protocol sends
    ``map(x_i)``; its value is computed exactly against the best receiver.
    """
    from enumerate.protocols import tree_value

    game = family.game()
    xs = family.outcomes()
    values = []
    for i in range(family.n_bits):
        for images in itertools.product(range(family.n_messages), repeat=2):
            f = tuple(images[x[i]] for x in xs)
            values.append(tree_value(game, (f, ())))
    return values


def perturb_rewards(game: TreeGame, scale: Fraction, seed: int, grid: int = 10**6) -> TreeGame:
    """The game with every reward moved by ``scale · u``, ``u`` uniform on the grid
    ``{−1, −1 + 1/G, …, 1}``, ``G = grid``.

    A generic perturbation: as ``G → ∞`` it breaks every tie between distinct semantic
    protocols with probability one. On a coarse grid exact ties survive with small but positive
    probability (a draw on the 1/100 grid can tie two sums of four rewards by coincidence), so
    the default grid is fine. Deterministic given ``seed``; exact (Fractions).
    """
    rng = np.random.default_rng(seed)
    scale = Fraction(scale)
    reward = tuple(
        tuple(
            tuple(r + scale * Fraction(int(rng.integers(-grid, grid + 1)), grid) for r in row)
            for row in step
        )
        for step in game.reward
    )
    return game.with_rewards(reward)
