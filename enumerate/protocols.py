r"""Exhaustive enumeration of deterministic trimmed protocols, and of one per Ĝ-orbit.

The games
---------
A :class:`TreeGame` is a finite sequential signalling game: an outcome ``n`` (the joint draw of
everything hidden from the receiver) has probability ``prob[n]``; at step ``t = 0..H-1`` the
sender knows ``info[t][n]`` (its private information, e.g. the current target, or all targets
so far), sends one of ``K`` messages, and the receiver, who has seen every message so far,
takes an action ``a`` and earns ``reward[t][n, a]``. The receiver's actions do not move the
hidden outcome, so its best response decomposes over public histories and

.. math:: V(\mu) = \sum_{t} \sum_{h \in \mathbb M^{t+1}} \max_a \sum_{n} p(n)\,
          \mathbf 1\{\mu \text{ produces } h \text{ on } n\}\, r_t(n, a).

The contexts (cells of common information) are the public histories ``h = (m_0, ..., m_{t-1})``.

Trimmed protocols
-----------------
A deterministic protocol is *trimmed* when it is specified only at the public histories it
reaches and, there, only on the private values reachable at that history. It is stored as a
nested tuple ``node = (f, children)``: ``f[i]`` is the message sent on the ``i``-th reachable
private value (in increasing order), and ``children[m]`` is the node reached by message ``m``
(``()`` if ``m`` is never sent); a node at the last step has ``children = ()``.

The groups act on the tree of public histories: an element ``g = (g_h)_h`` of Ĝ relabels the
message at history ``h`` by ``g_h`` and so also renames the histories below it; the constant
group G uses one permutation at every history. At ``H = 1`` there is one context and G = Ĝ.

Two enumerations
----------------
* :func:`enumerate_trimmed` (brute force): every trimmed deterministic protocol, each once.
* :func:`enumerate_representatives` (orderly generation): exactly one protocol per Ĝ-orbit,
  generated directly in canonical form. A protocol is Ĝ-canonical when at every reachable
  history its map is a *restricted-growth string* (messages numbered in order of first use
  along the reachable private values) and its children are canonical. Relabeling at ``h``
  only permutes ``f_h`` and the order of the children of ``h``, so every orbit has exactly one
  canonical member (number the used labels by first occurrence, recursively); generating only
  restricted-growth maps at each node therefore lists each orbit once, with no deduplication.

Both share one memoised recursion over (step, set of reachable outcomes) and compute values
with integers over a common denominator, so they are exact and differ only in the maps
enumerated at each node. The brute force followed by :func:`canonical_ghat` is the cross-check.

>>> from fractions import Fraction as F
>>> game = TreeGame(prob=(F(1, 2), F(1, 2)), info=((0, 1),), reward=(((1, 0), (0, 1)),),
...                 n_messages=2)
>>> sorted(v for v, _ in enumerate_trimmed(game))
[Fraction(1, 2), Fraction(1, 2), Fraction(1, 1), Fraction(1, 1)]
>>> [(v, p) for v, p in enumerate_representatives(game)]
[(Fraction(1, 2), ((0, 0), ())), (Fraction(1, 1), ((0, 1), ()))]
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import cache, cached_property

import numpy as np

from theory.protocol import Protocol

__all__ = [
    "EnumerationStats",
    "all_maps",
    "Node",
    "OptimalSet",
    "TreeGame",
    "canonical_g",
    "canonical_ghat",
    "count_trimmed",
    "count_representatives",
    "enumerate_representatives",
    "enumerate_trimmed",
    "full_information_value",
    "ghat_orbit",
    "optimal_set",
    "random_tree_relabeling",
    "reachable_histories",
    "relabel_tree",
    "relabel_tree_constant",
    "restricted_growth_maps",
    "semantic_tree",
    "to_decpomdp",
    "to_protocol",
    "tree_burnside_count",
    "tree_value",
]

#: a trimmed deterministic protocol: (map over reachable private values, children per message)
Node = tuple


@dataclass(frozen=True)
class TreeGame:
    """A finite sequential signalling game (see the module docstring).

    Parameters
    ----------
    prob
        ``prob[n]``: probability of outcome ``n`` (Fractions, summing to 1).
    info
        ``info[t][n]``: the sender's private information at step ``t`` on outcome ``n``
        (hashable, ordered; any integer code).
    reward
        ``reward[t][n][a]``: the reward of receiver action ``a`` at step ``t`` on outcome ``n``.
    n_messages
        the alphabet size ``K`` per step (rate ``log2 K`` bits).
    name
        a label for tables.
    """

    prob: tuple
    info: tuple
    reward: tuple
    n_messages: int
    name: str = ""

    def __post_init__(self) -> None:
        prob = tuple(Fraction(p) for p in self.prob)
        if not prob:
            raise ValueError("a game needs at least one outcome")
        if any(p < 0 for p in prob):
            raise ValueError("prob has a negative entry")
        if sum(prob) != 1:
            raise ValueError(f"prob sums to {sum(prob)}, not 1")
        n = len(prob)
        info = tuple(tuple(row) for row in self.info)
        if not info:
            raise ValueError("horizon must be at least 1 (info has no steps)")
        if any(len(row) != n for row in info):
            raise ValueError(f"every info[t] must have one entry per outcome ({n})")
        reward = tuple(
            tuple(tuple(Fraction(r) for r in row) for row in step) for step in self.reward
        )
        if len(reward) != len(info):
            raise ValueError(f"reward has {len(reward)} steps, info {len(info)}")
        for t, step in enumerate(reward):
            if len(step) != n or len({len(row) for row in step}) != 1 or not step[0]:
                raise ValueError(f"reward[{t}] must be [outcome, action] with >= 1 action")
        if not isinstance(self.n_messages, int | np.integer) or self.n_messages < 1:
            raise ValueError(f"n_messages must be a positive integer, got {self.n_messages!r}")
        object.__setattr__(self, "prob", prob)
        object.__setattr__(self, "info", info)
        object.__setattr__(self, "reward", reward)
        object.__setattr__(self, "n_messages", int(self.n_messages))

    @property
    def horizon(self) -> int:
        return len(self.info)

    @property
    def n_outcomes(self) -> int:
        return len(self.prob)

    @property
    def bits(self) -> float:
        """The rate ``log2 K`` in bits per step."""
        return math.log2(self.n_messages)

    def with_messages(self, n_messages: int) -> TreeGame:
        """The same game over a ``n_messages``-letter alphabet (``K=`` in the name follows)."""
        name = self.name.replace(f"K={self.n_messages}", f"K={n_messages}")
        return TreeGame(self.prob, self.info, self.reward, n_messages, name)

    def with_rewards(self, reward) -> TreeGame:
        return TreeGame(self.prob, self.info, reward, self.n_messages, self.name)

    # exact integer weights ----------------------------------------------------------------------
    def integer_weights(self) -> tuple[int, list[list[tuple[int, ...]]]]:
        """``(D, W)`` with ``W[t][n][a] = D · p(n) · r_t(n, a)`` integers (exact scaling)."""
        return self._integer_weights

    @cached_property
    def _integer_weights(self) -> tuple[int, list[list[tuple[int, ...]]]]:
        products = [
            [[self.prob[n] * r for r in self.reward[t][n]] for n in range(self.n_outcomes)]
            for t in range(self.horizon)
        ]
        den = 1
        for step in products:
            for row in step:
                for v in row:
                    den = math.lcm(den, v.denominator)
        weights = [[tuple(int(v * den) for v in row) for row in step] for step in products]
        return den, weights

    def support(self) -> tuple[int, ...]:
        """Outcomes of positive probability."""
        return self._support

    @cached_property
    def _support(self) -> tuple[int, ...]:
        return tuple(n for n, p in enumerate(self.prob) if p > 0)


# ----------------------------------------------------------------------------------------------
# maps per node
# ----------------------------------------------------------------------------------------------


@cache
def all_maps(n: int, k: int) -> tuple[tuple[int, ...], ...]:
    """Every map of ``n`` ordered private values into ``k`` messages (``k^n`` of them)."""
    return tuple(itertools.product(range(k), repeat=n))


@cache
def restricted_growth_maps(n: int, k: int) -> tuple[tuple[int, ...], ...]:
    """Restricted-growth strings of length ``n`` over at most ``k`` letters.

    ``f[0] = 0`` and ``f[i] <= 1 + max(f[:i])``: one per set partition of ``n`` values into
    at most ``k`` blocks, so there are :math:`\\sum_{j \\le k} S(n, j)` of them.

    >>> restricted_growth_maps(3, 2)
    ((0, 0, 0), (0, 0, 1), (0, 1, 0), (0, 1, 1))
    """
    out: list[tuple[int, ...]] = []
    seq = [0] * n

    def rec(i: int, used: int) -> None:
        if i == n:
            out.append(tuple(seq))
            return
        for v in range(min(used + 1, k)):
            seq[i] = v
            rec(i + 1, max(used, v + 1))

    rec(0, 0)
    return tuple(out)


# ----------------------------------------------------------------------------------------------
# the shared recursion
# ----------------------------------------------------------------------------------------------


@dataclass
class EnumerationStats:
    """Counters filled by an enumeration: protocols yielded and node maps tried."""

    protocols: int = 0
    node_maps: int = 0


def _valued_maps(agg: list[list[int]], k: int, rgs: bool) -> list[tuple[tuple[int, ...], int]]:
    """Every map of the private values into ``k`` messages (restricted-growth ones only when
    ``rgs``) with its immediate value ``Σ_m max_a Σ_{i ∈ f⁻¹(m)} agg[i][a]``.

    Depth-first over the private values with running per-message sums, so a map costs
    ``O(K · A)`` at its leaf instead of a pass over all values.
    """
    n = len(agg)
    n_actions = len(agg[0]) if n else 0
    sums = [[0] * n_actions for _ in range(k)]
    sizes = [0] * k
    seq = [0] * n
    out: list[tuple[tuple[int, ...], int]] = []
    actions = range(n_actions)

    def rec(i: int, used: int) -> None:
        if i == n:
            immediate = 0
            for m in range(k):
                if sizes[m]:
                    immediate += max(sums[m])
            out.append((tuple(seq), immediate))
            return
        row = agg[i]
        for m in range(min(used + 1, k) if rgs else k):
            seq[i] = m
            cell = sums[m]
            for a in actions:
                cell[a] += row[a]
            sizes[m] += 1
            rec(i + 1, used if m < used else m + 1)
            sizes[m] -= 1
            for a in actions:
                cell[a] -= row[a]

    rec(0, 0)
    return out


def _enumerate(
    game: TreeGame, rgs: bool, stats: EnumerationStats | None = None
) -> Iterator[tuple[int, Node]]:
    """Yield ``(D · value, node)`` for every protocol (``rgs``: one per Ĝ-orbit).

    Memoised on (step, reachable outcomes): the subtrees below a history depend only on the
    outcomes that reach it, so each distinct set is expanded once and its list of
    ``(value, subtree)`` pairs is shared by every protocol above it.
    """
    _, weights = game.integer_weights()
    k = game.n_messages
    horizon = game.horizon
    info = game.info
    memo: dict[tuple[int, tuple[int, ...]], tuple[list[int], list[Node]]] = {}
    stats = stats if stats is not None else EnumerationStats()
    absent = ([0], [()])

    def split(t: int, outcomes: tuple[int, ...]):
        values = sorted({info[t][n] for n in outcomes})
        pos = {v: i for i, v in enumerate(values)}
        w = weights[t]
        n_actions = len(w[outcomes[0]])
        # per private value: its outcomes and its summed weight per action
        members: list[list[int]] = [[] for _ in values]
        for n in outcomes:
            members[pos[info[t][n]]].append(n)
        agg = [[sum(w[n][a] for n in ms) for a in range(n_actions)] for ms in members]
        valued = _valued_maps(agg, k, rgs)
        stats.node_maps += len(valued)
        if t + 1 == horizon:
            for f, immediate in valued:
                yield f, immediate, None
            return
        for f, immediate in valued:
            cells: list[list[int]] = [[] for _ in range(k)]
            for i, m in enumerate(f):
                cells[m].extend(members[i])
            yield f, immediate, [tuple(sorted(c)) for c in cells]

    def sub(t: int, outcomes: tuple[int, ...]) -> tuple[list[int], list[Node]]:
        key = (t, outcomes)
        cached = memo.get(key)
        if cached is not None:
            return cached
        vals: list[int] = []
        nodes: list[Node] = []
        for f, immediate, groups in split(t, outcomes):
            if groups is None:
                vals.append(immediate)
                nodes.append((f, ()))
                continue
            children = [sub(t + 1, g) if g else absent for g in groups]
            for vs, ns in zip(
                itertools.product(*[c[0] for c in children]),
                itertools.product(*[c[1] for c in children]),
            ):
                vals.append(immediate + sum(vs))
                nodes.append((f, ns))
        memo[key] = (vals, nodes)
        return vals, nodes

    count = 0
    try:
        for f, immediate, groups in split(0, game.support()):
            if groups is None:
                count += 1
                yield immediate, (f, ())
                continue
            children = [sub(1, g) if g else absent for g in groups]
            for vs, ns in zip(
                itertools.product(*[c[0] for c in children]),
                itertools.product(*[c[1] for c in children]),
            ):
                count += 1
                yield immediate + sum(vs), (f, ns)
    finally:
        stats.protocols += count


_ABSENT: list[tuple[int, Node]] = [(0, ())]


def _fractions(game: TreeGame, it: Iterator[tuple[int, Node]]) -> Iterator[tuple[Fraction, Node]]:
    den, _ = game.integer_weights()
    for v, node in it:
        yield Fraction(v, den), node


def enumerate_trimmed(
    game: TreeGame, stats: EnumerationStats | None = None, exact: bool = True
) -> Iterator[tuple[Fraction, Node]]:
    """Every deterministic trimmed protocol of ``game`` with its exact value (brute force).

    With ``exact=False`` the values are the integers ``D · V`` (``D`` from
    :meth:`TreeGame.integer_weights`), which is what the benchmark times.
    """
    it = _enumerate(game, False, stats)
    return _fractions(game, it) if exact else it


def enumerate_representatives(
    game: TreeGame, stats: EnumerationStats | None = None, exact: bool = True
) -> Iterator[tuple[Fraction, Node]]:
    """One Ĝ-canonical protocol per Ĝ-orbit, with its (orbit-wide) exact value.

    Orderly generation: only restricted-growth maps are tried at every node (see the module
    docstring for why each orbit then appears exactly once).
    """
    it = _enumerate(game, True, stats)
    return _fractions(game, it) if exact else it


@cache
def _stirling2(n: int, j: int) -> int:
    if n == j:
        return 1
    if j == 0 or j > n:
        return 0
    return j * _stirling2(n - 1, j) + _stirling2(n - 1, j - 1)


def _n_maps(n: int, k: int, rgs: bool) -> int:
    """``k^n`` maps, or ``Σ_{j<=k} S(n, j)`` restricted-growth ones."""
    return sum(_stirling2(n, j) for j in range(min(n, k) + 1)) if rgs else k**n


def _count(game: TreeGame, maps) -> int:
    """Number of protocols the recursion would yield, without building them."""
    k = game.n_messages
    memo: dict = {}

    def sub(t: int, outcomes: tuple[int, ...]) -> int:
        key = (t, outcomes)
        if key in memo:
            return memo[key]
        values = sorted({game.info[t][n] for n in outcomes})
        pos = {v: i for i, v in enumerate(values)}
        index = [pos[game.info[t][n]] for n in outcomes]
        if t + 1 == game.horizon:
            total = _n_maps(len(values), k, maps is restricted_growth_maps)
            memo[key] = total
            return total
        total = 0
        for f in maps(len(values), k):
            groups: list[list[int]] = [[] for _ in range(k)]
            for n, i in zip(outcomes, index):
                groups[f[i]].append(n)
            total += math.prod(sub(t + 1, tuple(g)) for g in groups if g)
        memo[key] = total
        return total

    return sub(0, game.support())


def count_trimmed(game: TreeGame) -> int:
    """Number of deterministic trimmed protocols (what :func:`enumerate_trimmed` yields)."""
    return _count(game, all_maps)


def count_representatives(game: TreeGame) -> int:
    """Number of Ĝ-orbits of trimmed protocols (what :func:`enumerate_representatives` yields)."""
    return _count(game, restricted_growth_maps)


# ----------------------------------------------------------------------------------------------
# values, histories, relabelings
# ----------------------------------------------------------------------------------------------


def _infos_at(game: TreeGame, t: int, outcomes: Sequence[int]) -> list:
    return sorted({game.info[t][n] for n in outcomes})


def tree_value(game: TreeGame, node: Node) -> Fraction:
    """The exact value of a trimmed protocol against the best receiver (direct recomputation).

    Walks the tree of reachable histories, independently of the enumeration's bookkeeping;
    sums the exact integer weights of :meth:`TreeGame.integer_weights`.
    """
    den, weights = game.integer_weights()
    total = 0
    stack = [(0, game.support(), node)]
    while stack:
        t, outcomes, nd = stack.pop()
        f, children = nd
        values = _infos_at(game, t, outcomes)
        if len(f) != len(values):
            raise ValueError(
                f"node at step {t} maps {len(f)} private values, {len(values)} are reachable"
            )
        pos = {v: i for i, v in enumerate(values)}
        groups: dict[int, list[int]] = {}
        for n in outcomes:
            groups.setdefault(f[pos[game.info[t][n]]], []).append(n)
        w = weights[t]
        n_actions = len(w[0])
        for m, g in groups.items():
            total += max(sum(w[n][a] for n in g) for a in range(n_actions))
            if t + 1 < game.horizon:
                if not children or not children[m]:
                    raise ValueError(f"message {m} at step {t} is sent but has no child node")
                stack.append((t + 1, tuple(g), children[m]))
    return Fraction(total, den)


def full_information_value(game: TreeGame) -> Fraction:
    """The value when the receiver knows the outcome: ``Σ_t Σ_n p(n) max_a r_t(n, a)``.

    This is the envelope every protocol is measured against; at a fine enough alphabet the
    envelope is reached when the receiver's optimal action is a function of the messages.
    """
    return sum(
        (
            game.prob[n] * max(game.reward[t][n])
            for t in range(game.horizon)
            for n in game.support()
        ),
        Fraction(0),
    )


def reachable_histories(node: Node, horizon: int) -> list[tuple[int, ...]]:
    """The public histories (contexts) at which the trimmed protocol is specified."""
    out = []
    stack = [((), node)]
    while stack:
        h, (f, children) = stack.pop()
        out.append(h)
        if len(h) + 1 < horizon:
            for m in sorted(set(f)):
                stack.append((h + (m,), children[m]))
    return sorted(out, key=lambda h: (len(h), h))


def relabel_tree(node: Node, g: dict, k: int, history: tuple[int, ...] = ()) -> Node:
    """``g · µ`` for ``g`` a map public history -> permutation (missing = identity).

    The message ``m`` sent at history ``h`` becomes ``g_h(m)`` and the subtree below ``h·m``
    moves to ``h·g_h(m)``; ``g`` is indexed by the histories of the protocol being relabeled.
    """
    f, children = node
    perm = g.get(history, tuple(range(k)))
    new_f = tuple(perm[m] for m in f)
    if not children:
        return (new_f, ())
    new_children: list = [()] * k
    for m in range(k):
        if children[m]:
            new_children[perm[m]] = relabel_tree(children[m], g, k, history + (m,))
    return (new_f, tuple(new_children))


def relabel_tree_constant(node: Node, perm: Sequence[int]) -> Node:
    """The action of the element of G applying ``perm`` at every history."""
    f, children = node
    new_f = tuple(perm[m] for m in f)
    if not children:
        return (new_f, ())
    new_children: list = [()] * len(perm)
    for m, child in enumerate(children):
        if child:
            new_children[perm[m]] = relabel_tree_constant(child, perm)
    return (new_f, tuple(new_children))


def random_tree_relabeling(
    rng: np.random.Generator, node: Node, k: int, group: str = "Ghat"
) -> dict:
    """A random element of Ĝ (independent permutation per reachable history) or of G."""
    if group == "G":
        perm = tuple(int(v) for v in rng.permutation(k))
        return {h: perm for h in reachable_histories(node, 1 + _depth(node))}
    return {
        h: tuple(int(v) for v in rng.permutation(k))
        for h in reachable_histories(node, 1 + _depth(node))
    }


def _depth(node: Node) -> int:
    f, children = node
    if not children:
        return 0
    return 1 + max(_depth(c) for c in children if c)


def canonical_ghat(node: Node, k: int) -> Node:
    """The Ĝ-canonical form: restricted-growth labels at every history, recursively."""
    f, children = node
    relabel: dict[int, int] = {}
    for m in f:
        if m not in relabel:
            relabel[m] = len(relabel)
    new_f = tuple(relabel[m] for m in f)
    if not children:
        return (new_f, ())
    new_children: list = [()] * k
    for m, new in relabel.items():
        new_children[new] = canonical_ghat(children[m], k)
    return (new_f, tuple(new_children))


def canonical_g(node: Node, k: int) -> Node:
    """The G-canonical form: the least image under the ``K!`` constant relabelings."""
    return min(relabel_tree_constant(node, perm) for perm in itertools.permutations(range(k)))


def semantic_tree(game: TreeGame, node: Node) -> tuple:
    """σ(µ) on the tree: at every reachable history (named by its cell sequence), the
    partition of the reachable private values into message cells; relabeling-free."""
    out = []
    stack = [((), 0, game.support(), node)]
    while stack:
        name, t, outcomes, (f, children) = stack.pop()
        values = _infos_at(game, t, outcomes)
        cells: dict[int, list] = {}
        for v, m in zip(values, f):
            cells.setdefault(m, []).append(v)
        blocks = sorted(tuple(c) for c in cells.values())
        out.append((name, tuple(blocks)))
        if t + 1 < game.horizon:
            pos = {v: i for i, v in enumerate(values)}
            for b_index, block in enumerate(blocks):
                m = f[pos[block[0]]]
                sub = tuple(n for n in outcomes if f[pos[game.info[t][n]]] == m)
                stack.append((name + (b_index,), t + 1, sub, children[m]))
    return tuple(sorted(out))


def ghat_orbit(node: Node, k: int) -> list[Node]:
    """Every member of the Ĝ-orbit of a trimmed protocol (``Π_h K!/(K - j_h)!`` of them)."""
    f, children = node
    used = sorted(set(f))
    results: list[Node] = []
    for images in itertools.permutations(range(k), len(used)):
        mapping = dict(zip(used, images))
        new_f = tuple(mapping[m] for m in f)
        if not children:
            results.append((new_f, ()))
            continue
        child_orbits = [ghat_orbit(children[m], k) for m in used]
        for combo in itertools.product(*child_orbits):
            new_children: list = [()] * k
            for m, child in zip(used, combo):
                new_children[mapping[m]] = child
            results.append((new_f, tuple(new_children)))
    return results


def to_protocol(game: TreeGame, node: Node, exact: bool = True) -> Protocol:
    """A one-step trimmed protocol as a :class:`theory.protocol.Protocol` (one context)."""
    if game.horizon != 1:
        raise ValueError("to_protocol converts one-step (H = 1) protocols only")
    f, _ = node
    return Protocol.deterministic([list(f)], game.n_messages, exact=exact)


def tree_burnside_count(game: TreeGame) -> int:
    r"""Ĝ-orbits of trimmed protocols by Burnside's lemma over the full group.

    Ĝ assigns a permutation to every public history of the full ``K``-ary tree (``C`` of
    them, ``|Ĝ| = (K!)^C``). A trimmed protocol is fixed by ``g`` iff at each reachable
    history every used message is a fixed point of ``g_h`` and each child is fixed by ``g``
    below it, so the sum of fixed-point counts factorises over histories:

    .. math:: F(t, S) = \sum_{\pi \in S_K} \sum_{f : I(S) \to \mathrm{Fix}(\pi)}
              \prod_{m \in f(I)} F(t+1, S_m) \cdot (K!)^{c_{t+1}\,(K - |f(I)|)},

    with :math:`c_t` the number of histories in a subtree rooted at step ``t``. The orbit
    count is :math:`F(0, \text{all}) / |\hat G|`; it must equal the number of representatives.
    """
    k = game.n_messages
    horizon = game.horizon
    fact = math.factorial(k)
    perms = list(itertools.permutations(range(k)))

    def subtree_size(t: int) -> int:  # histories in a full subtree rooted at step t
        return sum(k**j for j in range(horizon - t))

    memo: dict = {}

    def fsum(t: int, outcomes: tuple[int, ...]) -> int:
        key = (t, outcomes)
        if key in memo:
            return memo[key]
        values = _infos_at(game, t, outcomes)
        pos = {v: i for i, v in enumerate(values)}
        total = 0
        for perm in perms:
            fixed = [m for m in range(k) if perm[m] == m]
            for f in itertools.product(fixed, repeat=len(values)):
                if t + 1 == horizon:
                    total += 1
                    continue
                term = 1
                used = set(f)
                for m in used:
                    sub = tuple(n for n in outcomes if f[pos[game.info[t][n]]] == m)
                    term *= fsum(t + 1, sub)
                term *= fact ** (subtree_size(t + 1) * (k - len(used)))
                total += term
        memo[key] = total
        return total

    order = fact ** subtree_size(0)
    q, r = divmod(fsum(0, game.support()), order)
    if r:
        raise AssertionError("Burnside's average is not an integer: the action is broken")
    return q


# ----------------------------------------------------------------------------------------------
# the optimal set
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OptimalSet:
    """The argmax set of a game: its value and one representative per optimal Ĝ-orbit."""

    value: Fraction
    representatives: tuple[Node, ...]
    runner_up: Fraction | None
    #: protocols (brute force) or representatives enumerated, and how many of them were optimal
    n_enumerated: int
    n_optimal_enumerated: int

    @property
    def n_orbits(self) -> int:
        return len(self.representatives)

    @property
    def margin(self) -> Fraction | None:
        """The identifiability margin η: V* minus the best value of any *other* semantic
        protocol. It is 0 when several orbits are optimal, and None when there is no other
        semantic protocol at all."""
        if self.n_orbits > 1:
            return Fraction(0)
        return None if self.runner_up is None else self.value - self.runner_up


def optimal_set(game: TreeGame, method: str = "representatives") -> OptimalSet:
    """V*, the optimal Ĝ-orbits (as canonical representatives) and the runner-up value.

    ``method="brute"`` enumerates every trimmed protocol and canonicalises the optimal ones;
    ``"representatives"`` enumerates one protocol per orbit. They must agree.
    """
    if method not in ("brute", "representatives"):
        raise ValueError(f"unknown method {method!r}: expected 'brute' or 'representatives'")
    it = (enumerate_trimmed if method == "brute" else enumerate_representatives)(game, exact=False)
    best: int | None = None
    second: int | None = None
    best_nodes: list[Node] = []
    count = 0
    for v, node in it:
        count += 1
        if best is None or v > best:
            if best is not None:
                second = best
            best, best_nodes = v, [node]
        elif v == best:
            best_nodes.append(node)
        elif second is None or v > second:
            second = v
    den, _ = game.integer_weights()
    k = game.n_messages
    reps = sorted({canonical_ghat(n, k) for n in best_nodes})
    return OptimalSet(
        value=Fraction(best, den),
        representatives=tuple(reps),
        runner_up=None if second is None else Fraction(second, den),
        n_enumerated=count,
        n_optimal_enumerated=len(best_nodes),
    )


def to_decpomdp(game: TreeGame, name: str | None = None):
    """The game as a :class:`theory.decpomdp.DecPOMDP` (exact), for ``theory.evaluate``.

    In ``theory.evaluate`` an agent's first observation arrives after the first transition,
    so the model has ``H + 1`` steps: step 0 at a ``start`` state draws the outcome (reward 0,
    nothing to say yet); at step ``t + 1`` the state is ``(t, n)``, the sender (agent 0, one
    action, ``K`` messages) observes the code of ``info[t][n]`` and the receiver (agent 1,
    silent, one dummy observation) earns ``reward[t][n][a]``. A Dec-POMDP sender recalls all
    its observations, so the model is the perfect-recall reading of ``info``; for a game whose
    ``info`` forgets (a memoryless sender) its optimum can only be larger or equal.
    """
    from theory.decpomdp import DecPOMDP

    h = game.horizon
    n_out = game.n_outcomes
    n_actions = len(game.reward[0][0])
    if any(len(step[0]) != n_actions for step in game.reward):
        raise ValueError("to_decpomdp needs the same number of receiver actions at every step")
    codes = sorted({v for step in game.info for v in step})
    code = {v: i for i, v in enumerate(codes)}
    states = ("start",) + tuple(f"t{t}_n{n}" for t in range(h) for n in range(n_out))
    n_s = len(states)

    def sid(t: int, n: int) -> int:
        return 1 + t * n_out + n

    zero, one = Fraction(0), Fraction(1)
    initial = np.array([one] + [zero] * (n_s - 1), dtype=object)
    transition = np.full((n_s, 1, n_actions, n_s), zero, dtype=object)
    for n in range(n_out):
        transition[0, 0, :, sid(0, n)] = game.prob[n]
        for t in range(h):
            nxt = sid(t + 1, n) if t + 1 < h else sid(t, n)
            transition[sid(t, n), 0, :, nxt] = one
    observation = np.full((1, n_actions, n_s, len(codes), 1), zero, dtype=object)
    observation[0, :, 0, 0, 0] = one
    for t in range(h):
        for n in range(n_out):
            observation[0, :, sid(t, n), code[game.info[t][n]], 0] = one
    reward = np.full((n_s, 1, n_actions), zero, dtype=object)
    for t in range(h):
        for n in range(n_out):
            reward[sid(t, n), 0, :] = game.reward[t][n]
    k = game.n_messages
    return DecPOMDP(
        states=states,
        actions=(("say",), tuple(f"a{a}" for a in range(n_actions))),
        observations=(tuple(f"o{c}" for c in range(len(codes))), ("none",)),
        initial=initial,
        transition=transition,
        observation=observation,
        reward=reward,
        horizon=h + 1,
        discount=Fraction(1),
        messages=(k, 1),
        rates=(math.log2(k) if k > 1 else 0.0, 0.0),
        name=name or game.name or "tree game",
    )
