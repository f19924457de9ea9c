r"""Closed forms of Hamming rate–distortion functions, against which both solvers are checked.

A binary source with :math:`P(1) = p` has :math:`R(D) = h(p) - h(D)` below
:math:`\min(p, 1 - p)`; a uniform :math:`k`-ary source has
:math:`R(D) = \log_2 k - h(D) - D \log_2(k - 1)` below :math:`1 - 1/k` (Cover &
Thomas, ch. 10); both are 0 beyond. Rates in bits.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["binary_hamming_rate", "hamming_distortion", "uniform_hamming_rate"]


def _h2(t: float) -> float:
    if t <= 0 or t >= 1:
        return 0.0
    return -(t * math.log2(t) + (1 - t) * math.log2(1 - t))


def binary_hamming_rate(p: float, D: float) -> float:
    r""":math:`R(D) = h(p) - h(D)` for :math:`D < \min(p, 1-p)`, else 0 (bits).

    >>> binary_hamming_rate(0.5, 0.0)
    1.0
    """
    if not 0 <= p <= 1 or D < 0:
        raise ValueError(f"need 0 <= p <= 1 and D >= 0, got p={p}, D={D}")
    return max(_h2(p) - _h2(D), 0.0) if D < min(p, 1 - p) else 0.0


def uniform_hamming_rate(k: int, D: float) -> float:
    r""":math:`R(D) = \log_2 k - h(D) - D\log_2(k-1)` for :math:`D < 1 - 1/k`, else 0.

    >>> uniform_hamming_rate(4, 0.0)
    2.0
    """
    if k < 2 or D < 0:
        raise ValueError(f"need k >= 2 and D >= 0, got k={k}, D={D}")
    if D >= 1 - 1 / k:
        return 0.0
    return math.log2(k) - _h2(D) - D * math.log2(k - 1)


def hamming_distortion(n: int) -> np.ndarray:
    """The ``n x n`` Hamming distortion ``1 - I``.

    >>> hamming_distortion(2).tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """
    return 1.0 - np.eye(n)
