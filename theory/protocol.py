r"""Protocols, contexts and the two relabeling groups G and Ĝ.

This is the one place where orbits, canonical forms and semantic partitions are computed; the
exact theory (T3, ``enumerate/``) and the empirical cross-play alignment (``empirics/``) both use
it. It imports only numpy and scipy, so it runs on the accelerator machine as well.

Objects
-------
A *protocol* is a Markov kernel

.. math:: \mu(m \mid c, x), \qquad c \in [C],\ x \in [X],\ m \in [K],

stored as ``kernel[c, x, m]``. ``c`` indexes a *context*: a cell of the information common to
sender and receiver (in a tabular model, a public history; in an arena, a cell of a partition of
time or of the public record). ``x`` indexes the sender's private information and ``m`` the
message. A protocol is *deterministic* when every supported row is one-hot; it is then a table
``table[c, x] = m``. Rows with ``support[c, x] = False`` (unreachable private information, or
no data) carry no meaning; they are stored as the uniform distribution, which every relabeling
fixes, so they never distinguish two protocols.

A *relabeling* is an element :math:`g = (g_c)_{c \in [C]}` of :math:`S_K^C`, stored as
``perms[c, k] = g_c(k)``. The context-adapted group Ĝ is all of :math:`S_K^C`; the constant
group G is its diagonal (every row the same permutation). The action on protocols and on
receiver kernels ``receiver[c, m, ...]`` (anything indexed by context then message) is

.. math::

    (g\cdot\mu)(g_c(k) \mid c, x) = \mu(k \mid c, x), \qquad
    (g\cdot\pi)[c, g_c(k), \ldots] = \pi[c, k, \ldots],

so a receiver relabeled by the same element reads the relabeled protocol exactly as the old
receiver read the old one, and every expected payoff is unchanged.

The *semantic partition* :math:`\sigma(\mu)` is, per context, the partition of the supported
private information into classes with equal message distributions. For deterministic protocols
it is the partition into level sets of :math:`x \mapsto \mu(c, x)`, and two deterministic
protocols have the same semantic partition exactly when they lie in one Ĝ-orbit.

Here contexts are fixed labels: relabeling a message does not rename any context, which is the
situation of a partition of time or of a public record that excludes the messages themselves
(:func:`time_contexts`, :func:`record_contexts`). When the contexts are the message histories
themselves, relabeling at a history also renames the histories below it; that tree action, with
its trimmed protocols and orbit enumeration, is ``enumerate.protocols`` (it agrees with this
module at horizon 1, where there is one context).

Canonical forms sort the message columns: under Ĝ each context's columns
:math:`(\mu(k \mid c, x))_x` are sorted in decreasing lexicographic order, under G the columns
stacked over all contexts are. For a deterministic protocol under Ĝ this is the restricted-growth
labeling (messages numbered in order of first use along ``x``).

>>> p = Protocol.deterministic([[2, 2, 0], [1, 0, 1]], n_messages=3)
>>> canonical_form(p, "Ghat").table.tolist()
[[0, 0, 1], [0, 1, 0]]
>>> canonical_form(p, "G").table.tolist()
[[0, 0, 1], [2, 1, 2]]
>>> burnside_count([3, 3], 3, "Ghat"), burnside_count([3, 3], 3, "G")
(25, 122)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = [
    "GROUPS",
    "Protocol",
    "Relabeling",
    "agreement",
    "best_alignment",
    "burnside_count",
    "canonical_form",
    "canonical_relabeling",
    "count_orbits",
    "distinct_permutations",
    "enumerate_deterministic",
    "estimate_protocol",
    "group_elements",
    "group_order",
    "orbit",
    "orbit_representatives",
    "random_relabeling",
    "record_contexts",
    "relabel_protocol",
    "relabel_receiver",
    "same_semantics",
    "semantic_partition",
    "time_contexts",
]

#: the accepted group names: the constant group and the context-adapted group
GROUPS = ("G", "Ghat")
_ALIASES = {"G": "G", "g": "G", "Ghat": "Ghat", "ghat": "Ghat", "Ĝ": "Ghat", "G_hat": "Ghat"}

#: a semantic partition: per context, the blocks (sorted tuples of private-info indices),
#: blocks ordered by their smallest element
SemanticPartition = tuple[tuple[tuple[int, ...], ...], ...]


def _group(group: str) -> str:
    try:
        return _ALIASES[group]
    except (KeyError, TypeError):
        raise ValueError(f"unknown relabeling group {group!r}: expected 'G' or 'Ghat'") from None


def _is_fraction_array(a: np.ndarray) -> bool:
    return a.dtype == object


# ----------------------------------------------------------------------------------------------
# relabelings
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Relabeling:
    """An element of Ĝ = S_K^C: ``perms[c, k]`` is the new label of message ``k`` in context ``c``.

    It lies in the constant group G when all rows are equal (:attr:`is_constant`). Compose with
    ``g * h`` (apply ``h`` first, then ``g``), invert with :meth:`inverse`.

    >>> g = Relabeling([[1, 0, 2], [2, 0, 1]])
    >>> (g * g.inverse()) == Relabeling.identity(2, 3)
    True
    >>> g.is_constant, Relabeling.constant([1, 2, 0], 2).is_constant
    (False, True)
    """

    perms: np.ndarray

    def __post_init__(self) -> None:
        perms = np.asarray(self.perms)
        if perms.ndim != 2:
            raise ValueError(
                f"perms must be a 2-d array [context, message], got shape {perms.shape}"
            )
        if perms.size and not np.issubdtype(perms.dtype, np.integer):
            if not np.all(np.equal(np.mod(perms, 1), 0)):
                raise TypeError("perms must hold integer message labels")
        perms = perms.astype(np.int64)
        n_messages = perms.shape[1]
        expected = np.arange(n_messages)
        for c, row in enumerate(perms):
            if not np.array_equal(np.sort(row), expected):
                raise ValueError(
                    f"row {c} of perms is not a permutation of 0..{n_messages - 1}: {row.tolist()}"
                )
        perms.setflags(write=False)
        object.__setattr__(self, "perms", perms)

    # constructors ------------------------------------------------------------------------------
    @classmethod
    def identity(cls, n_contexts: int, n_messages: int) -> Relabeling:
        """The identity element with ``n_contexts`` rows over ``n_messages`` letters."""
        return cls(np.tile(np.arange(n_messages), (n_contexts, 1)))

    @classmethod
    def constant(cls, perm: Sequence[int], n_contexts: int) -> Relabeling:
        """The element of G applying ``perm`` in every one of ``n_contexts`` contexts."""
        return cls(np.tile(np.asarray(perm, dtype=np.int64), (n_contexts, 1)))

    # structure ---------------------------------------------------------------------------------
    @property
    def n_contexts(self) -> int:
        return int(self.perms.shape[0])

    @property
    def n_messages(self) -> int:
        return int(self.perms.shape[1])

    @property
    def is_constant(self) -> bool:
        """True when this element lies in the constant group G."""
        return bool(np.all(self.perms == self.perms[:1])) if self.n_contexts else True

    @property
    def is_identity(self) -> bool:
        return bool(np.all(self.perms == np.arange(self.n_messages)))

    def inverse(self) -> Relabeling:
        inv = np.empty_like(self.perms)
        rows = np.arange(self.n_contexts)[:, None]
        inv[rows, self.perms] = np.arange(self.n_messages)[None, :]
        return Relabeling(inv)

    def __mul__(self, other: Relabeling) -> Relabeling:
        """``(g * h)_c = g_c ∘ h_c``: apply ``other`` first, then ``self``."""
        if not isinstance(other, Relabeling):
            return NotImplemented
        if other.perms.shape != self.perms.shape:
            raise ValueError(
                f"cannot compose relabelings of shapes {self.perms.shape} and {other.perms.shape}"
            )
        return Relabeling(np.take_along_axis(self.perms, other.perms, axis=1))

    def __call__(self, context: int, message: int) -> int:
        return int(self.perms[context, message])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Relabeling):
            return NotImplemented
        return self.perms.shape == other.perms.shape and bool(np.all(self.perms == other.perms))

    def __hash__(self) -> int:
        return hash((self.perms.shape, self.perms.tobytes()))

    def __repr__(self) -> str:
        return f"Relabeling({self.perms.tolist()})"


def distinct_permutations(g: Relabeling) -> int:
    """Number of distinct per-context permutations in ``g`` (1 for an element of G).

    >>> distinct_permutations(Relabeling([[0, 1], [1, 0], [0, 1]]))
    2
    """
    return len({row.tobytes() for row in g.perms})


def group_order(n_contexts: int, n_messages: int, group: str) -> int:
    """|G| = K! and |Ĝ| = (K!)^C."""
    group = _group(group)
    k = math.factorial(n_messages)
    return k if group == "G" else k**n_contexts


def group_elements(n_contexts: int, n_messages: int, group: str) -> Iterator[Relabeling]:
    """Every element of G (K! of them) or Ĝ ((K!)^C of them), in lexicographic order."""
    group = _group(group)
    perms = list(itertools.permutations(range(n_messages)))
    if group == "G":
        for p in perms:
            yield Relabeling.constant(p, n_contexts)
    else:
        for rows in itertools.product(perms, repeat=n_contexts):
            yield Relabeling(np.array(rows, dtype=np.int64).reshape(n_contexts, n_messages))


def random_relabeling(
    rng: np.random.Generator, n_contexts: int, n_messages: int, group: str = "Ghat"
) -> Relabeling:
    """A uniformly random element of G or Ĝ (the shuffled control of cross-play)."""
    group = _group(group)
    if group == "G":
        return Relabeling.constant(rng.permutation(n_messages), n_contexts)
    return Relabeling(
        np.stack([rng.permutation(n_messages) for _ in range(n_contexts)])
        if n_contexts
        else np.zeros((0, n_messages), dtype=np.int64)
    )


# ----------------------------------------------------------------------------------------------
# protocols
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Protocol:
    """A sender protocol ``kernel[c, x, m] = P(m | context c, private information x)``.

    Parameters
    ----------
    kernel
        float64 array, or object array of ``Fraction``, of shape ``(C, X, K)``; every row is a
        probability distribution over the ``K`` messages.
    support
        bool ``(C, X)``: which (context, private information) pairs are reachable or observed.
        Unsupported rows are replaced by the uniform distribution (fixed by every relabeling).
        Default: all supported.
    counts
        optional ``(C, X, K)`` occurrence counts when the protocol was estimated from data
        (:func:`estimate_protocol`); :attr:`occupancy` sums them per context.

    >>> p = Protocol.deterministic([[0, 1], [1, 1]], n_messages=2)
    >>> p.kernel.shape, p.is_deterministic, p.table.tolist()
    ((2, 2, 2), True, [[0, 1], [1, 1]])
    """

    kernel: np.ndarray
    support: np.ndarray | None = None
    counts: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        kernel = np.asarray(self.kernel)
        if kernel.ndim != 3:
            raise ValueError(f"kernel must be 3-d [context, private, message], got {kernel.shape}")
        if kernel.shape[2] < 1:
            raise ValueError("a protocol needs at least one message")
        exact = _is_fraction_array(kernel)
        if exact:
            kernel = np.vectorize(Fraction, otypes=[object])(kernel) if kernel.size else kernel
        else:
            if not np.issubdtype(kernel.dtype, np.number):
                raise TypeError(f"kernel must be numeric or Fraction, got dtype {kernel.dtype}")
            kernel = kernel.astype(np.float64)
        c, x, k = kernel.shape
        if self.support is None:
            support = np.ones((c, x), dtype=bool)
        else:
            support = np.asarray(self.support, dtype=bool)
            if support.shape != (c, x):
                raise ValueError(f"support has shape {support.shape}, expected {(c, x)}")
        if exact:
            if any(v < 0 for v in kernel.flat):
                raise ValueError("kernel has a negative probability")
            sums = kernel.sum(axis=2)
            bad = [(i, j) for i in range(c) for j in range(x) if support[i, j] and sums[i, j] != 1]
            kernel = kernel.copy()
            kernel[~support] = Fraction(1, k)
        else:
            if np.any(kernel < -1e-12) or not np.all(np.isfinite(kernel)):
                raise ValueError("kernel has a negative or non-finite probability")
            sums = kernel.sum(axis=2)
            bad = [tuple(ij) for ij in np.argwhere(support & (np.abs(sums - 1.0) > 1e-9))]
            kernel = np.clip(kernel, 0.0, None)
            kernel[~support] = 1.0 / k
        if bad:
            i, j = bad[0]
            raise ValueError(
                f"row (context {i}, private {j}) of the kernel sums to {sums[i, j]}, not 1"
            )
        counts = self.counts
        if counts is not None:
            counts = np.asarray(counts, dtype=np.float64)
            if counts.shape != kernel.shape:
                raise ValueError(f"counts has shape {counts.shape}, expected {kernel.shape}")
            if np.any(counts < 0):
                raise ValueError("counts must be non-negative")
            counts.setflags(write=False)
        kernel.setflags(write=False)
        support.setflags(write=False)
        object.__setattr__(self, "kernel", kernel)
        object.__setattr__(self, "support", support)
        object.__setattr__(self, "counts", counts)

    # constructors ------------------------------------------------------------------------------
    @classmethod
    def deterministic(
        cls,
        table: Sequence[Sequence[int]] | np.ndarray,
        n_messages: int | None = None,
        support: np.ndarray | None = None,
        exact: bool = False,
    ) -> Protocol:
        """The protocol sending ``table[c, x]``; entries < 0 mark unsupported rows.

        ``n_messages`` defaults to one more than the largest message in the table. With
        ``exact=True`` the kernel holds ``Fraction`` 0/1 entries.

        >>> Protocol.deterministic([[0, 2]]).n_messages
        3
        """
        table = np.asarray(table)
        if table.ndim != 2:
            raise ValueError(f"table must be 2-d [context, private], got shape {table.shape}")
        table = table.astype(np.int64)
        if n_messages is None:
            n_messages = max(int(table.max(initial=0)) + 1, 1)
        if support is None:
            support = table >= 0
        else:
            support = np.asarray(support, dtype=bool)
            if support.shape != table.shape:
                raise ValueError(f"support has shape {support.shape}, expected {table.shape}")
        if np.any(table[support] < 0) or np.any(table[support] >= n_messages):
            raise ValueError(f"table has a message outside 0..{n_messages - 1} on a supported row")
        c, x = table.shape
        kernel = np.zeros((c, x, n_messages))
        idx = np.argwhere(support)
        kernel[idx[:, 0], idx[:, 1], table[support]] = 1.0
        if exact:
            kernel = np.vectorize(lambda v: Fraction(int(v)), otypes=[object])(kernel)
        return cls(kernel, support=support)

    # structure ---------------------------------------------------------------------------------
    @property
    def n_contexts(self) -> int:
        return int(self.kernel.shape[0])

    @property
    def n_private(self) -> int:
        return int(self.kernel.shape[1])

    @property
    def n_messages(self) -> int:
        return int(self.kernel.shape[2])

    @property
    def exact(self) -> bool:
        """True when the kernel holds ``Fraction`` entries."""
        return _is_fraction_array(self.kernel)

    @property
    def is_deterministic(self) -> bool:
        rows = self.kernel[self.support]
        if rows.size == 0:
            return True
        ones = rows == 1
        return bool(np.all(ones.sum(axis=1) == 1) and np.all((rows == 0) | ones))

    @property
    def table(self) -> np.ndarray:
        """``table[c, x]`` for a deterministic protocol, -1 on unsupported rows."""
        if not self.is_deterministic:
            raise ValueError("table is defined only for a deterministic protocol")
        table = np.argmax(self.kernel.astype(np.float64), axis=2).astype(np.int64)
        table[~self.support] = -1
        return table

    @property
    def occupancy(self) -> np.ndarray:
        """Per-context number of observations (estimated protocols only)."""
        if self.counts is None:
            raise ValueError("this protocol carries no counts (it was not estimated from data)")
        return self.counts.sum(axis=(1, 2))

    def key(self) -> tuple:
        """A hashable exact identity: shape, support and the supported rows."""
        rows = self.kernel[self.support]
        return (self.kernel.shape, self.support.tobytes(), tuple(rows.flat))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Protocol):
            return NotImplemented
        return self.key() == other.key()

    def __hash__(self) -> int:
        return hash(self.key())

    def __repr__(self) -> str:
        if self.is_deterministic:
            return f"Protocol.deterministic({self.table.tolist()}, n_messages={self.n_messages})"
        return f"Protocol(kernel shape {self.kernel.shape})"


def _check_shapes(protocol: Protocol, g: Relabeling) -> None:
    if g.perms.shape != (protocol.n_contexts, protocol.n_messages):
        raise ValueError(
            f"relabeling of shape {g.perms.shape} does not fit a protocol with "
            f"{protocol.n_contexts} contexts and {protocol.n_messages} messages"
        )


def relabel_protocol(protocol: Protocol, g: Relabeling) -> Protocol:
    """``g · µ``: the message ``k`` sent in context ``c`` becomes ``g_c(k)``.

    >>> p = Protocol.deterministic([[0, 1, 1]], n_messages=2)
    >>> relabel_protocol(p, Relabeling([[1, 0]])).table.tolist()
    [[1, 0, 0]]
    """
    _check_shapes(protocol, g)
    inv = g.inverse().perms  # new label j holds old label inv[c, j]
    kernel = np.take_along_axis(protocol.kernel, inv[:, None, :], axis=2)
    counts = None
    if protocol.counts is not None:
        counts = np.take_along_axis(protocol.counts, inv[:, None, :], axis=2)
    return Protocol(kernel, support=protocol.support, counts=counts)


def relabel_receiver(receiver: np.ndarray, g: Relabeling) -> np.ndarray:
    """``g · π`` for any array indexed ``[context, message, ...]``.

    ``out[c, g_c(k), ...] = receiver[c, k, ...]``, so the relabeled receiver decodes the
    relabeled protocol as the original receiver decoded the original one.

    >>> pi = np.array([[[1.0, 0.0], [0.0, 1.0]]])   # context 0: message k -> action k
    >>> relabel_receiver(pi, Relabeling([[1, 0]]))[0].tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """
    receiver = np.asarray(receiver)
    if receiver.ndim < 2 or receiver.shape[:2] != g.perms.shape:
        raise ValueError(
            f"receiver of shape {receiver.shape} is not indexed [context, message, ...] with "
            f"{g.n_contexts} contexts and {g.n_messages} messages"
        )
    inv = g.inverse().perms
    index = inv.reshape(inv.shape + (1,) * (receiver.ndim - 2))
    return np.take_along_axis(receiver, np.broadcast_to(index, receiver.shape), axis=1)


# ----------------------------------------------------------------------------------------------
# canonical forms, orbits, counting
# ----------------------------------------------------------------------------------------------


def _column_key(kernel: np.ndarray, k: int) -> tuple:
    return tuple(kernel[..., k].flat)


def canonical_relabeling(protocol: Protocol, group: str = "Ghat") -> Relabeling:
    """The relabeling ``g`` (in ``group``) with ``g · µ = canonical_form(µ, group)``.

    Columns are sorted in decreasing lexicographic order (per context for Ĝ, stacked over the
    contexts for G); ties are equal columns, so any order among them gives the same form.
    """
    group = _group(group)
    kernel = protocol.kernel
    n_c, n_m = protocol.n_contexts, protocol.n_messages
    perms = np.empty((n_c, n_m), dtype=np.int64)
    if group == "G":
        order = sorted(range(n_m), key=lambda k: _column_key(kernel, k), reverse=True)
        row = np.empty(n_m, dtype=np.int64)
        row[order] = np.arange(n_m)
        perms[:] = row
    else:
        for c in range(n_c):
            order = sorted(range(n_m), key=lambda k, c=c: _column_key(kernel[c], k), reverse=True)
            perms[c, order] = np.arange(n_m)
    return Relabeling(perms)


def canonical_form(protocol: Protocol, group: str = "Ghat") -> Protocol:
    """The representative of the orbit ``group · µ``: constant on orbits, distinct across them.

    >>> a = Protocol.deterministic([[1, 1, 0]], n_messages=3)
    >>> b = Protocol.deterministic([[2, 2, 1]], n_messages=3)
    >>> canonical_form(a) == canonical_form(b)
    True
    """
    return relabel_protocol(protocol, canonical_relabeling(protocol, group))


def orbit(protocol: Protocol, group: str = "Ghat") -> list[Protocol]:
    """The distinct elements of ``group · µ``, canonical form first.

    For Ĝ the orbit is the product over contexts of the per-context orbits, so it is built
    from per-context images rather than by running over all ``(K!)^C`` elements.
    """
    group = _group(group)
    n_c, n_m = protocol.n_contexts, protocol.n_messages
    if group == "G":
        seen: dict[tuple, Protocol] = {}
        for g in group_elements(n_c, n_m, "G"):
            q = relabel_protocol(protocol, g)
            seen.setdefault(q.key(), q)
        out = list(seen.values())
    else:
        per_context: list[list[tuple[int, ...]]] = []
        for c in range(n_c):
            images: dict[tuple, tuple[int, ...]] = {}
            for perm in itertools.permutations(range(n_m)):
                inv = np.argsort(perm)
                images.setdefault(tuple(protocol.kernel[c][:, inv].flat), perm)
            per_context.append(list(images.values()))
        out = (
            [
                relabel_protocol(protocol, Relabeling(np.array(rows, dtype=np.int64)))
                for rows in itertools.product(*per_context)
            ]
            if n_c
            else [protocol]
        )
    canon = canonical_form(protocol, group)
    out.sort(key=lambda q: q != canon)
    return out


def count_orbits(protocols: Iterable[Protocol], group: str = "Ghat") -> int:
    """Number of distinct orbits met by ``protocols`` (distinct canonical forms)."""
    return len({canonical_form(p, group).key() for p in protocols})


def _fixed_point_counts(n_messages: int) -> dict[int, int]:
    """f -> number of permutations of S_K with exactly f fixed points (C(K,f) · D_{K-f})."""
    derange = [1, 0]
    for n in range(2, n_messages + 1):
        derange.append((n - 1) * (derange[-1] + derange[-2]))
    return {f: math.comb(n_messages, f) * derange[n_messages - f] for f in range(n_messages + 1)}


def burnside_count(
    n_private: int | Sequence[int], n_messages: int, group: str = "Ghat", n_contexts: int = 1
) -> int:
    r"""Number of orbits of G or Ĝ on all deterministic protocols, by Burnside's lemma.

    A deterministic protocol is fixed by ``g`` iff every message it uses in context ``c`` is a
    fixed point of ``g_c``. With :math:`n_c` supported private values in context ``c`` and
    :math:`\mathrm{fix}(g)` the number of fixed letters,

    .. math::

        \#\text{orbits}_{\hat G} = \prod_c \frac{1}{K!} \sum_{g \in S_K}\mathrm{fix}(g)^{n_c},
        \qquad
        \#\text{orbits}_{G} = \frac{1}{K!} \sum_{g \in S_K}\mathrm{fix}(g)^{\sum_c n_c}.

    ``n_private`` is the number of supported private values per context (one int repeated
    ``n_contexts`` times, or a sequence with one entry per context).

    >>> burnside_count(4, 2, "Ghat"), burnside_count(4, 4, "Ghat")   # S(4,1)+S(4,2); Bell(4)
    (8, 15)
    """
    group = _group(group)
    if isinstance(n_private, int | np.integer):
        sizes = [int(n_private)] * n_contexts
    else:
        sizes = [int(n) for n in n_private]
    if n_messages < 1 or any(n < 0 for n in sizes):
        raise ValueError("need n_messages >= 1 and non-negative private-set sizes")
    counts = _fixed_point_counts(n_messages)
    fact = math.factorial(n_messages)

    def orbits_of(n: int) -> int:
        total = sum(num * f**n for f, num in counts.items())
        q, r = divmod(total, fact)
        assert r == 0, "Burnside's average is not an integer"
        return q

    if group == "G":
        return orbits_of(sum(sizes))
    return math.prod(orbits_of(n) for n in sizes)


def _restricted_growth(n: int, k: int) -> Iterator[tuple[int, ...]]:
    """Restricted-growth strings of length ``n`` with at most ``k`` distinct letters."""
    if n == 0:
        yield ()
        return
    seq = [0] * n

    def rec(i: int, used: int) -> Iterator[tuple[int, ...]]:
        if i == n:
            yield tuple(seq)
            return
        for v in range(min(used + 1, k)):
            seq[i] = v
            yield from rec(i + 1, max(used, v + 1))

    yield from rec(0, 0)


def orbit_representatives(
    n_contexts: int,
    n_private: int,
    n_messages: int,
    group: str = "Ghat",
    support: np.ndarray | None = None,
) -> Iterator[Protocol]:
    """The canonical form of every orbit of deterministic protocols, each generated once.

    Generated directly (orderly generation), not by deduplicating all protocols: under Ĝ a
    canonical protocol is a restricted-growth string in every context, chosen independently;
    under G it is one restricted-growth string read along the supported (context, private)
    pairs in order. The number generated equals :func:`burnside_count`.
    """
    group = _group(group)
    support = (
        np.ones((n_contexts, n_private), dtype=bool)
        if support is None
        else np.asarray(support, dtype=bool)
    )
    if support.shape != (n_contexts, n_private):
        raise ValueError(f"support has shape {support.shape}, expected {(n_contexts, n_private)}")
    cells = [tuple(int(i) for i in np.flatnonzero(support[c])) for c in range(n_contexts)]
    if group == "G":
        flat = [(c, x) for c in range(n_contexts) for x in cells[c]]
        for rgs in _restricted_growth(len(flat), n_messages):
            table = np.full((n_contexts, n_private), -1, dtype=np.int64)
            for (c, x), m in zip(flat, rgs):
                table[c, x] = m
            yield Protocol.deterministic(table, n_messages, support=support)
    else:
        per_context = [list(_restricted_growth(len(cell), n_messages)) for cell in cells]
        for rows in itertools.product(*per_context):
            table = np.full((n_contexts, n_private), -1, dtype=np.int64)
            for c, row in enumerate(rows):
                table[c, list(cells[c])] = row
            yield Protocol.deterministic(table, n_messages, support=support)


def enumerate_deterministic(
    n_contexts: int, n_private: int, n_messages: int, support: np.ndarray | None = None
) -> Iterator[Protocol]:
    """Every deterministic protocol (``K^(number of supported rows)`` of them): the brute force."""
    support = (
        np.ones((n_contexts, n_private), dtype=bool)
        if support is None
        else np.asarray(support, dtype=bool)
    )
    idx = np.argwhere(support)
    for msgs in itertools.product(range(n_messages), repeat=len(idx)):
        table = np.full((n_contexts, n_private), -1, dtype=np.int64)
        if len(idx):
            table[idx[:, 0], idx[:, 1]] = msgs
        yield Protocol.deterministic(table, n_messages, support=support)


# ----------------------------------------------------------------------------------------------
# semantics
# ----------------------------------------------------------------------------------------------


def semantic_partition(protocol: Protocol) -> SemanticPartition:
    """σ(µ): per context, the supported private values grouped by equal message distribution.

    Invariant under Ĝ; for deterministic protocols it determines the Ĝ-orbit (two deterministic
    protocols share σ iff one is a Ĝ-relabeling of the other).

    >>> semantic_partition(Protocol.deterministic([[1, 0, 1], [0, 0, 0]], n_messages=2))
    (((0, 2), (1,)), ((0, 1, 2),))
    """
    out = []
    for c in range(protocol.n_contexts):
        blocks: dict[tuple, list[int]] = {}
        for x in np.flatnonzero(protocol.support[c]):
            blocks.setdefault(tuple(protocol.kernel[c, x].tolist()), []).append(int(x))
        out.append(tuple(sorted(tuple(b) for b in blocks.values())))
    return tuple(out)


def same_semantics(a: Protocol, b: Protocol) -> bool:
    """True when ``a`` and ``b`` induce the same semantic partition in every context."""
    return (a.n_contexts, a.n_private) == (b.n_contexts, b.n_private) and (
        semantic_partition(a) == semantic_partition(b)
    )


# ----------------------------------------------------------------------------------------------
# estimation from data and alignment (cross-play)
# ----------------------------------------------------------------------------------------------


def estimate_protocol(
    contexts: np.ndarray,
    private: np.ndarray,
    messages: np.ndarray,
    n_contexts: int,
    n_private: int,
    n_messages: int,
    smoothing: float = 0.0,
) -> Protocol:
    """The empirical kernel of (context, private, message) samples, with its counts kept.

    ``kernel[c, x, m] = (N[c, x, m] + a) / (N[c, x] + K a)`` with ``a = smoothing``; a row
    with no samples (and ``a = 0``) is unsupported. The counts ``N`` stay on the protocol
    (``.counts``, ``.occupancy``) so an alignment can weigh contexts by how much data they hold.

    >>> p = estimate_protocol([0, 0, 0, 1], [0, 0, 1, 0], [1, 1, 0, 0], 2, 2, 2)
    >>> p.kernel[0].tolist(), p.support.tolist(), p.occupancy.tolist()
    ([[0.0, 1.0], [1.0, 0.0]], [[True, True], [True, False]], [3.0, 1.0])
    """
    arrays = []
    for name, arr, bound in (
        ("contexts", contexts, n_contexts),
        ("private", private, n_private),
        ("messages", messages, n_messages),
    ):
        a = np.asarray(arr)
        if a.ndim != 1:
            a = a.reshape(-1)
        if a.size and not np.issubdtype(a.dtype, np.integer):
            if not np.all(np.equal(np.mod(a, 1), 0)):
                raise TypeError(f"{name} must hold integer indices")
        a = a.astype(np.int64)
        if a.size and (a.min() < 0 or a.max() >= bound):
            raise ValueError(f"{name} has an index outside 0..{bound - 1}")
        arrays.append(a)
    c, x, m = arrays
    if not (len(c) == len(x) == len(m)):
        raise ValueError(
            f"contexts, private and messages have different lengths: {len(c)}, {len(x)}, {len(m)}"
        )
    if smoothing < 0:
        raise ValueError("smoothing must be non-negative")
    counts = np.zeros((n_contexts, n_private, n_messages))
    np.add.at(counts, (c, x, m), 1.0)
    totals = counts.sum(axis=2)
    support = totals > 0 if smoothing == 0 else np.ones_like(totals, dtype=bool)
    denom = np.where(support, totals + n_messages * smoothing, 1.0)
    kernel = (counts + smoothing) / denom[..., None]
    kernel[~support] = 1.0 / n_messages
    return Protocol(kernel, support=support, counts=counts)


def _weights(source: Protocol, target: Protocol, weights: np.ndarray | None) -> np.ndarray:
    n_c, n_x = source.n_contexts, source.n_private
    if weights is None:
        if source.counts is not None or target.counts is not None:
            w = np.zeros((n_c, n_x))
            for p in (source, target):
                if p.counts is not None:
                    w = w + p.counts.sum(axis=2)
        else:
            w = np.ones((n_c, n_x))
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape == (n_c,):
            w = np.repeat(w[:, None], n_x, axis=1)
        elif w.shape != (n_c, n_x):
            raise ValueError(f"weights must have shape {(n_c,)} or {(n_c, n_x)}, got {w.shape}")
        if np.any(w < 0) or not np.all(np.isfinite(w)):
            raise ValueError("weights must be finite and non-negative")
    return w * (source.support & target.support)


def _score_matrices(source: Protocol, target: Protocol, w: np.ndarray) -> np.ndarray:
    """S[c, k, j] = Σ_x w[c, x] µ_src(k | c, x) µ_tgt(j | c, x)."""
    a = source.kernel.astype(np.float64)
    b = target.kernel.astype(np.float64)
    return np.einsum("cx,cxk,cxj->ckj", w, a, b)


def agreement(source: Protocol, target: Protocol, weights: np.ndarray | None = None) -> float:
    """Weighted probability that the two protocols emit the same message, summed over rows.

    ``Σ_{c,x} w[c,x] Σ_m µ_src(m|c,x) µ_tgt(m|c,x)``; weights as in :func:`best_alignment`.
    """
    _check_pair(source, target)
    w = _weights(source, target, weights)
    s = _score_matrices(source, target, w)
    return float(np.trace(s, axis1=1, axis2=2).sum())


def _check_pair(source: Protocol, target: Protocol) -> None:
    if source.kernel.shape != target.kernel.shape:
        raise ValueError(
            f"protocols of shapes {source.kernel.shape} and {target.kernel.shape} cannot be aligned"
        )


def best_alignment(
    source: Protocol,
    target: Protocol,
    group: str = "G",
    weights: np.ndarray | None = None,
) -> Relabeling:
    """The relabeling ``g`` in ``group`` maximising ``agreement(g · source, target, weights)``.

    With ``S_c[k, j] = Σ_x w[c, x] µ_src(k|c,x) µ_tgt(j|c,x)`` the agreement of ``g`` is
    ``Σ_c Σ_k S_c[k, g_c(k)]``. For Ĝ each context is an independent assignment problem; for G
    one assignment is solved on ``Σ_c S_c``. Both are solved exactly by the Hungarian method
    (``scipy.optimize.linear_sum_assignment``).

    ``weights``: ``(C,)`` per context or ``(C, X)`` per row; by default the summed row counts
    of the protocols that carry counts (estimated ones), else 1 per supported row. Rows
    unsupported in either protocol get weight 0.

    >>> src = Protocol.deterministic([[0, 1], [0, 1]], n_messages=2)
    >>> tgt = Protocol.deterministic([[1, 0], [0, 1]], n_messages=2)
    >>> best_alignment(src, tgt, "Ghat").perms.tolist()
    [[1, 0], [0, 1]]
    """
    group = _group(group)
    _check_pair(source, target)
    w = _weights(source, target, weights)
    s = _score_matrices(source, target, w)
    n_c, n_m = source.n_contexts, source.n_messages
    perms = np.empty((n_c, n_m), dtype=np.int64)
    if group == "G":
        rows, cols = linear_sum_assignment(s.sum(axis=0), maximize=True)
        perms[:, rows] = cols
    else:
        for c in range(n_c):
            rows, cols = linear_sum_assignment(s[c], maximize=True)
            perms[c, rows] = cols
    return Relabeling(perms)


# ----------------------------------------------------------------------------------------------
# contexts: cells of common information
# ----------------------------------------------------------------------------------------------


def time_contexts(steps: np.ndarray, edges: Sequence[int]) -> np.ndarray:
    """The context of each time step under a partition of time into cells.

    ``edges = (e_1 < e_2 < ...)`` cut time into ``[0, e_1), [e_1, e_2), ..., [e_last, ∞)``;
    step ``t`` lies in cell ``#{i : e_i <= t}``. Time is common knowledge, so every such cell is
    a cell of common information.

    >>> time_contexts([0, 3, 4, 9, 12], edges=[4, 10]).tolist()
    [0, 0, 1, 1, 2]
    """
    edges = np.asarray(edges, dtype=np.int64)
    if edges.ndim != 1 or np.any(np.diff(edges) <= 0) or (edges.size and edges[0] <= 0):
        raise ValueError(f"edges must be strictly increasing positive steps, got {edges.tolist()}")
    steps = np.asarray(steps)
    if steps.size and (not np.issubdtype(steps.dtype, np.integer) or steps.min() < 0):
        raise ValueError("steps must be non-negative integers")
    return np.searchsorted(edges, steps, side="right").astype(np.int64)


def record_contexts(records: Iterable) -> tuple[np.ndarray, tuple]:
    """Index hashable public records (e.g. message histories) as contexts.

    Returns ``(index, cells)``: ``cells`` lists the distinct records in order of first
    appearance and ``index[i]`` is the cell of ``records[i]``.

    >>> idx, cells = record_contexts([(), (1,), (), (0,), (1,)])
    >>> idx.tolist(), cells
    ([0, 1, 0, 2, 1], ((), (1,), (0,)))
    """
    cells: dict = {}
    index = [cells.setdefault(r, len(cells)) for r in records]
    return np.asarray(index, dtype=np.int64), tuple(cells)
