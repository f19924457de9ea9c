r"""Exact values of one-shot signalling games with common-information contexts.

A context ``c`` and the sender's private information ``x`` are drawn from a joint prior
``prior[c, x]``; the sender emits ``m`` with probability ``µ(m | c, x)``; the receiver sees
``(c, m)`` and takes action ``a`` with probability ``π(a | c, m)``; the team receives
``reward[c, x, a]``. The value of the pair is

.. math:: V(\mu, \pi) = \sum_{c,x} p(c,x) \sum_m \mu(m\mid c,x) \sum_a \pi(a\mid c,m)\, r(c,x,a),

and the value of a protocol is that of its best receiver, which picks in every ``(c, m)`` an
action maximising :math:`\sum_x p(c,x)\,\mu(m\mid c,x)\, r(c,x,a)` (a receiver-side best
response exists among deterministic receivers, since the objective is linear in ``π``):

.. math:: V(\mu) = \sum_{c,m} \max_a \sum_x p(c,x)\,\mu(m\mid c,x)\, r(c,x,a).

With ``Fraction`` inputs every value is exact. These are the small evaluators the T3 families
use; the general Dec-POMDP evaluator is ``theory.evaluate``.

>>> import numpy as np
>>> from fractions import Fraction as F
>>> from theory.protocol import Protocol
>>> prior = np.array([[F(1, 2), F(1, 2)]], dtype=object)        # one context, a fair bit
>>> reward = np.array([[[1, 0], [0, 1]]], dtype=object)          # guess the bit
>>> protocol_value(prior, reward, Protocol.deterministic([[0, 1]], 2, exact=True))
Fraction(1, 1)
>>> protocol_value(prior, reward, Protocol.deterministic([[0, 0]], 2, exact=True))
Fraction(1, 2)
"""

from __future__ import annotations

import numpy as np

from theory.protocol import Protocol

__all__ = ["best_receiver", "pair_value", "protocol_value", "validate_game"]


def validate_game(prior: np.ndarray, reward: np.ndarray, protocol: Protocol | None = None) -> None:
    """Raise ValueError when shapes disagree or the prior is not a distribution."""
    prior = np.asarray(prior)
    reward = np.asarray(reward)
    if prior.ndim != 2:
        raise ValueError(f"prior must be 2-d [context, private], got shape {prior.shape}")
    if reward.ndim != 3 or reward.shape[:2] != prior.shape:
        raise ValueError(
            f"reward must be [context, private, action] matching prior {prior.shape}, "
            f"got {reward.shape}"
        )
    if any(v < 0 for v in prior.flat):
        raise ValueError("prior has a negative probability")
    total = sum(prior.flat)
    if abs(total - 1) > 1e-12:
        raise ValueError(f"prior sums to {total}, not 1")
    if protocol is not None and protocol.kernel.shape[:2] != prior.shape:
        raise ValueError(
            f"protocol has {protocol.kernel.shape[:2]} (context, private) cells, the game "
            f"{prior.shape}"
        )


def _action_scores(prior: np.ndarray, reward: np.ndarray, protocol: Protocol) -> np.ndarray:
    """``Q[c, m, a] = Σ_x p(c,x) µ(m|c,x) r(c,x,a)`` (object dtype when inputs are exact)."""
    prior = np.asarray(prior)
    reward = np.asarray(reward)
    kernel = protocol.kernel
    exact = prior.dtype == object or reward.dtype == object or kernel.dtype == object
    if exact:
        prior, reward, kernel = (a.astype(object) for a in (prior, reward, kernel))
    weighted = prior[:, :, None] * kernel  # [c, x, m]
    return (
        np.einsum("cxm,cxa->cma", weighted, reward) if not exact else _einsum_obj(weighted, reward)
    )


def _einsum_obj(weighted: np.ndarray, reward: np.ndarray) -> np.ndarray:
    n_c, n_x, n_m = weighted.shape
    n_a = reward.shape[2]
    out = np.empty((n_c, n_m, n_a), dtype=object)
    for c in range(n_c):
        out[c] = weighted[c].T.dot(reward[c])
    return out


def best_receiver(prior: np.ndarray, reward: np.ndarray, protocol: Protocol) -> np.ndarray:
    """A deterministic best receiver ``table[c, m]`` (lowest action index among ties)."""
    validate_game(prior, reward, protocol)
    q = _action_scores(prior, reward, protocol)
    n_c, n_m, _ = q.shape
    table = np.empty((n_c, n_m), dtype=np.int64)
    for c in range(n_c):
        for m in range(n_m):
            row = list(q[c, m])
            table[c, m] = row.index(max(row))
    return table


def protocol_value(prior: np.ndarray, reward: np.ndarray, protocol: Protocol):
    """``V(µ)``: the value of ``protocol`` against its best receiver (exact for exact inputs)."""
    validate_game(prior, reward, protocol)
    q = _action_scores(prior, reward, protocol)
    return sum(max(q[c, m]) for c in range(q.shape[0]) for m in range(q.shape[1]))


def pair_value(prior: np.ndarray, reward: np.ndarray, protocol: Protocol, receiver: np.ndarray):
    """``V(µ, π)`` for a receiver kernel ``receiver[c, m, a]`` (rows sum to one)."""
    validate_game(prior, reward, protocol)
    receiver = np.asarray(receiver)
    q = _action_scores(prior, reward, protocol)
    if receiver.shape != q.shape:
        raise ValueError(f"receiver has shape {receiver.shape}, expected {q.shape}")
    if q.dtype == object or receiver.dtype == object:
        return sum(q[idx] * receiver[idx] for idx in np.ndindex(q.shape))
    return float(np.sum(q * receiver))
