r"""Entropy, mutual information and conditional mutual information of discrete joint tables.

A *table* is an array :math:`p[x_0, x_1, \dots]` of a joint law (non-negative, summing to
one); variables are its axes, and each function takes the axes of the variables it is about.
Logarithms are base 2 (bits) and :math:`0 \log 0 = 0`.

.. math::

    H(X) = -\sum_x p(x) \log_2 p(x), \qquad I(X;Y) = H(X) + H(Y) - H(X,Y),

    I(X;Y \mid Z) = H(X,Z) + H(Y,Z) - H(X,Y,Z) - H(Z).

Float tables give floats. **Fraction tables give exact values**: :math:`\log_2` of a rational is
irrational in general, but it is a rational combination of logarithms of primes,
:math:`\log_2 (a/b) = \sum_p (e_p(a) - e_p(b)) \log_2 p`, and :math:`\log_2 2 = 1`. Every
quantity here is then of the form

.. math:: q_0 + \sum_{p \text{ odd prime}} q_p \log_2 p, \qquad q_0, q_p \in \mathbb Q,

represented by :class:`LogRational`. Since :math:`1, \log_2 3, \log_2 5, \dots` are linearly
independent over :math:`\mathbb Q` (unique factorisation), this representation is unique: a
value is zero exactly when every coefficient is, so ``value == 0`` and ``is_zero()`` are exact
decisions, not tolerances. :meth:`LogRational.to_decimal` evaluates to any precision.

>>> from fractions import Fraction as F
>>> entropy(np.array([F(1, 2), F(1, 4), F(1, 4)], dtype=object))
LogRational(3/2)
>>> H = entropy(np.array([F(1, 3), F(2, 3)], dtype=object)); H
LogRational(-2/3 + 1*log2(3))
>>> round(float(H), 6)
0.918296
>>> p = np.array([[F(1, 4), F(1, 4)], [F(1, 4), F(1, 4)]], dtype=object)
>>> mutual_information(p, 0, 1) == 0
True
>>> round(mutual_information(np.array([[0.5, 0.0], [0.0, 0.5]]), 0, 1), 12)
1.0
"""

from __future__ import annotations

import decimal
import math
import random
from collections.abc import Iterable
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = [
    "LogRational",
    "conditional_mutual_information",
    "entropy",
    "factorize",
    "log2_rational",
    "marginal",
    "mutual_information",
]

Axes = int | Iterable[int] | None


# ---------------------------------------------------------------------- factoring
def _is_probable_prime(n: int) -> bool:
    if n < 2:
        return False
    small = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37)
    for p in small:
        if n % p == 0:
            return n == p
    d, r = n - 1, 0
    while d % 2 == 0:
        d //= 2
        r += 1
    for a in small:  # deterministic for n < 3.3e24
        x = pow(a, d, n)
        if x in (1, n - 1):
            continue
        for _ in range(r - 1):
            x = x * x % n
            if x == n - 1:
                break
        else:
            return False
    return True


def _pollard_rho(n: int) -> int:
    if n % 2 == 0:
        return 2
    rng = random.Random(n)
    while True:
        c = rng.randrange(1, n)
        x = y = rng.randrange(2, n)
        d = 1
        while d == 1:
            x = (x * x + c) % n
            y = (y * y + c) % n
            y = (y * y + c) % n
            d = math.gcd(abs(x - y), n)
        if d != n:
            return d


@lru_cache(maxsize=65536)
def factorize(n: int) -> tuple[tuple[int, int], ...]:
    """Prime factorisation of a positive integer as ``((p, e), ...)``, increasing ``p``.

    >>> factorize(360)
    ((2, 3), (3, 2), (5, 1))
    >>> factorize(1)
    ()
    """
    if n < 1:
        raise ValueError(f"factorize needs a positive integer, got {n}")
    out: dict[int, int] = {}
    for p in (2, 3, 5, 7, 11, 13):
        while n % p == 0:
            out[p] = out.get(p, 0) + 1
            n //= p
    stack = [n] if n > 1 else []
    while stack:
        m = stack.pop()
        if m == 1:
            continue
        if _is_probable_prime(m):
            out[m] = out.get(m, 0) + 1
            continue
        d = _pollard_rho(m)
        stack.extend((d, m // d))
    return tuple(sorted(out.items()))


# ---------------------------------------------------------------------- exact values
@dataclass(frozen=True)
class LogRational:
    r"""An exact real :math:`q_0 + \sum_p q_p \log_2 p` (rational ``q``, odd primes ``p``).

    Unique representation (see the module docstring): equality and ``is_zero`` are exact.
    Supports ``+``, ``-``, negation, multiplication and division by rationals, ``float``,
    comparisons (exact for equality; order decided at 60 significant digits, exact whenever the
    difference is non-zero by more than that), and :meth:`to_decimal`.
    """

    rational: Fraction = Fraction(0)
    logs: tuple[tuple[int, Fraction], ...] = ()

    @staticmethod
    def of(q: Any) -> LogRational:
        """A rational (or a LogRational, returned as is)."""
        if isinstance(q, LogRational):
            return q
        if isinstance(q, bool) or not isinstance(q, (int, Fraction)):
            raise TypeError(f"LogRational needs an int or Fraction, got {type(q).__name__}")
        return LogRational(Fraction(q), ())

    @staticmethod
    def _make(rational: Fraction, logs: dict[int, Fraction]) -> LogRational:
        return LogRational(Fraction(rational), tuple(sorted((p, c) for p, c in logs.items() if c)))

    def __add__(self, other: Any) -> LogRational:
        if not isinstance(other, LogRational):
            if isinstance(other, (int, Fraction)) and not isinstance(other, bool):
                other = LogRational.of(other)
            else:
                return NotImplemented
        logs = dict(self.logs)
        for p, c in other.logs:
            logs[p] = logs.get(p, Fraction(0)) + c
        return LogRational._make(self.rational + other.rational, logs)

    __radd__ = __add__

    def __neg__(self) -> LogRational:
        return LogRational(-self.rational, tuple((p, -c) for p, c in self.logs))

    def __sub__(self, other: Any) -> LogRational:
        if isinstance(other, (LogRational, int, Fraction)) and not isinstance(other, bool):
            return self + (-LogRational.of(other))
        return NotImplemented

    def __rsub__(self, other: Any) -> LogRational:
        return (-self) + other

    def __mul__(self, k: Any) -> LogRational:
        if isinstance(k, bool) or not isinstance(k, (int, Fraction)):
            return NotImplemented
        k = Fraction(k)
        return LogRational._make(self.rational * k, {p: c * k for p, c in self.logs})

    __rmul__ = __mul__

    def __truediv__(self, k: Any) -> LogRational:
        if isinstance(k, bool) or not isinstance(k, (int, Fraction)):
            return NotImplemented
        return self * (1 / Fraction(k))

    def is_zero(self) -> bool:
        """Exactly zero."""
        return self.rational == 0 and not self.logs

    def is_rational(self) -> bool:
        """No logarithm terms."""
        return not self.logs

    def __eq__(self, other: object) -> bool:
        if isinstance(other, LogRational):
            return self.rational == other.rational and self.logs == other.logs
        if isinstance(other, (int, Fraction)) and not isinstance(other, bool):
            return not self.logs and self.rational == other
        if isinstance(other, float):
            return not self.logs and float(self.rational) == other
        return NotImplemented

    def __hash__(self) -> int:
        return hash((self.rational, self.logs)) if self.logs else hash(self.rational)

    def to_decimal(self, digits: int = 60) -> decimal.Decimal:
        """The value to ``digits`` significant digits."""
        with decimal.localcontext() as ctx:
            ctx.prec = digits + 10
            ln2 = decimal.Decimal(2).ln()
            total = decimal.Decimal(self.rational.numerator) / decimal.Decimal(
                self.rational.denominator
            )
            for p, c in self.logs:
                coef = decimal.Decimal(c.numerator) / decimal.Decimal(c.denominator)
                total += coef * decimal.Decimal(p).ln() / ln2
            ctx.prec = digits
            return +total

    def __float__(self) -> float:
        if not self.logs:
            return float(self.rational)
        return float(self.to_decimal(30))

    def sign(self) -> int:
        """-1, 0 or 1; 0 exactly when the value is zero."""
        if self.is_zero():
            return 0
        d = self.to_decimal(60)
        if d == 0:  # pragma: no cover - would need a cancellation beyond 60 digits
            d = self.to_decimal(400)
        return 1 if d > 0 else -1

    def _cmp(self, other: Any) -> int:
        if isinstance(other, float):
            return (float(self) > other) - (float(self) < other)
        return (self - LogRational.of(other)).sign()

    def __lt__(self, other: Any) -> bool:
        return self._cmp(other) < 0

    def __le__(self, other: Any) -> bool:
        return self._cmp(other) <= 0

    def __gt__(self, other: Any) -> bool:
        return self._cmp(other) > 0

    def __ge__(self, other: Any) -> bool:
        return self._cmp(other) >= 0

    def __repr__(self) -> str:
        parts = [str(self.rational)] if self.rational or not self.logs else []
        parts += [f"{c}*log2({p})" for p, c in self.logs]
        return "LogRational(" + " + ".join(parts) + ")"


def log2_rational(q: Fraction | int) -> LogRational:
    """Exact :math:`\\log_2 q` of a positive rational.

    >>> log2_rational(Fraction(8, 3))
    LogRational(3 + -1*log2(3))
    """
    q = Fraction(q)
    if q <= 0:
        raise ValueError(f"log2 of a non-positive number {q}")
    logs: dict[int, Fraction] = {}
    rational = Fraction(0)
    for n, sign in ((q.numerator, 1), (q.denominator, -1)):
        for p, e in factorize(n):
            if p == 2:
                rational += sign * e
            else:
                logs[p] = logs.get(p, Fraction(0)) + sign * e
    return LogRational._make(rational, logs)


# ---------------------------------------------------------------------- tables
def _axes(axes: Axes, ndim: int, what: str) -> tuple[int, ...]:
    if axes is None:
        return tuple(range(ndim))
    if isinstance(axes, (int, np.integer)):
        axes = (int(axes),)
    out = []
    for a in axes:
        if isinstance(a, bool) or not isinstance(a, (int, np.integer)):
            raise TypeError(f"{what}: axes must be ints, got {a!r}")
        a = int(a)
        if not -ndim <= a < ndim:
            raise ValueError(f"{what}: axis {a} out of range for a table with {ndim} axes")
        out.append(a % ndim)
    if len(set(out)) != len(out):
        raise ValueError(f"{what}: repeated axis in {tuple(out)}")
    return tuple(sorted(out))


def _table(p: Any) -> tuple[np.ndarray, bool]:
    """Validate a joint table; returns it (float64 or object of Fractions) and exactness."""
    if (
        isinstance(p, np.ndarray)
        and p.dtype == object
        or (
            not isinstance(p, np.ndarray)
            and any(isinstance(x, Fraction) for x in np.array(p, dtype=object).reshape(-1))
        )
    ):
        arr = np.array(p, dtype=object)
        flat = arr.reshape(-1)
        for x in flat:
            if isinstance(x, bool) or not isinstance(x, (int, Fraction)):
                raise TypeError(
                    f"exact table: entries must be Fractions or ints, got {type(x).__name__}"
                )
        arr = np.vectorize(Fraction, otypes=[object])(arr) if arr.size else arr
        if any(x < 0 for x in arr.reshape(-1)):
            raise ValueError("table has a negative probability")
        total = sum(arr.reshape(-1), Fraction(0))
        if total != 1:
            raise ValueError(f"table sums to {total}, not 1")
        return arr, True
    arr = np.asarray(p, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError("table has a non-finite entry")
    if np.any(arr < 0):
        raise ValueError("table has a negative probability")
    total = float(arr.sum())
    if abs(total - 1.0) > 1e-9:
        raise ValueError(f"table sums to {total}, not 1")
    return arr, False


def marginal(p: Any, axes: Axes) -> np.ndarray:
    """The marginal table on ``axes`` (kept in increasing order), exact for Fractions."""
    arr, exact = _table(p)
    keep = _axes(axes, arr.ndim, "marginal")
    drop = tuple(a for a in range(arr.ndim) if a not in keep)
    if not drop:
        return arr
    if exact:
        return np.asarray(np.sum(arr, axis=drop, dtype=object), dtype=object)
    return np.asarray(arr.sum(axis=drop))


def _entropy_of(arr: np.ndarray, exact: bool):
    if exact:
        total = LogRational()
        for x in arr.reshape(-1):
            if x != 0:
                total = total - log2_rational(x) * x
        return total
    q = arr.reshape(-1)
    q = q[q > 0]
    return float(-np.sum(q * np.log2(q)))


def entropy(p: Any, axes: Axes = None):
    """:math:`H` of the marginal on ``axes`` (all axes by default), in bits.

    Returns a float for a float table, an exact :class:`LogRational` for a Fraction table.
    """
    arr, exact = _table(p)
    return _entropy_of(marginal(arr, axes), exact)


def mutual_information(p: Any, x: Axes, y: Axes):
    """:math:`I(X;Y) = H(X) + H(Y) - H(X,Y)` for disjoint axis sets ``x`` and ``y``."""
    arr, _ = _table(p)
    xs, ys = _axes(x, arr.ndim, "x"), _axes(y, arr.ndim, "y")
    if set(xs) & set(ys):
        raise ValueError(f"x axes {xs} and y axes {ys} overlap")
    return entropy(arr, xs) + entropy(arr, ys) - entropy(arr, xs + ys)


def conditional_mutual_information(p: Any, x: Axes, y: Axes, z: Axes):
    """:math:`I(X;Y\\mid Z) = H(X,Z) + H(Y,Z) - H(X,Y,Z) - H(Z)` for disjoint axis sets.

    An empty ``z`` (``()``) gives :func:`mutual_information`.
    """
    arr, _ = _table(p)
    xs, ys = _axes(x, arr.ndim, "x"), _axes(y, arr.ndim, "y")
    zs = _axes(z, arr.ndim, "z") if z is not None else ()
    if set(xs) & set(ys) or set(xs) & set(zs) or set(ys) & set(zs):
        raise ValueError(f"axis sets x={xs}, y={ys}, z={zs} must be disjoint")
    hz = entropy(arr, zs) if zs else 0
    return entropy(arr, xs + zs) + entropy(arr, ys + zs) - entropy(arr, xs + ys + zs) - hz
