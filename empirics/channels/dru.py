"""Discretise/regularise units: DRU (Foerster et al., 2016) and ST-DRU (Vanneste et al., 2022).

``units`` head entries ``m`` become ``units`` binary digits, so the alphabet has
``2**units`` messages and the charge is ``units`` bits.

* DRU: in training the receiver sees ``sigmoid(m + sigma * eps)``, ``eps ~ N(0, I)`` -- a
  noisy, differentiable relaxation that pushes ``m`` to saturate; in evaluation the hard
  bits ``1[m > 0]``.
* ST-DRU: in training the receiver sees the hard bits ``1[m + sigma * eps > 0]`` in the
  forward pass with the DRU's sigmoid gradient in the backward pass
  (``b = 1[.] + (s - sg(s))``), so training and evaluation see the same kind of message.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from empirics.channels.base import Channel


def bits_to_symbol(bits: jax.Array) -> jax.Array:
    """Integer of a vector of 0/1 bits, least significant first."""
    weights = 2 ** jnp.arange(bits.shape[-1])
    return jnp.sum(bits.astype(jnp.int32) * weights, axis=-1).astype(jnp.int32)


@dataclasses.dataclass(frozen=True)
class DRU(Channel):
    """Foerster et al.'s DRU with ``units`` binary units and noise ``sigma``."""

    name: str = "dru_b2"
    units: int = 2
    sigma: float = 2.0

    differentiable = True
    straight_through = False

    @property
    def rate_bits(self) -> float:
        return float(self.units)

    @property
    def alphabet(self) -> int:
        return 2**self.units

    def encode(self, params, head, context, key, training, symbol=None):
        del params, context, symbol
        m = head[: self.units]
        hard_eval = (m > 0).astype(jnp.float32)
        if training:
            z = m + self.sigma * jax.random.normal(key, m.shape)
            soft = jax.nn.sigmoid(z)
            hard = (z > 0).astype(jnp.float32)
            msg = hard + (soft - jax.lax.stop_gradient(soft)) if self.straight_through else soft
        else:
            msg = hard_eval
        probs = jax.nn.one_hot(bits_to_symbol(hard_eval), self.alphabet)
        return self.output(msg, symbol=bits_to_symbol(hard_eval), probs=probs)


@dataclasses.dataclass(frozen=True)
class STDRU(DRU):
    """Vanneste et al.'s straight-through DRU: hard bits forward, sigmoid gradient back."""

    name: str = "stdru_b2"
    straight_through = True
