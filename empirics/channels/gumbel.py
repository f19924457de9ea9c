"""Gumbel-softmax straight-through categorical channel (``cat_k4``; Jang et al., 2017).

The first K head entries are logits. In training the receiver sees the hard one-hot of
``argmax(logits + g)``, ``g`` i.i.d. Gumbel(0, 1), with the gradient of the relaxed sample
``softmax((logits + g) / tau)`` (``m = y_hard + (y_soft - sg(y_soft))``, exactly ``y_hard``
in value); in evaluation the one-hot of ``argmax(logits)``. K one-hot messages: ``log2 K`` bits.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from empirics.channels.base import Channel, fixed_length_bits


@dataclasses.dataclass(frozen=True)
class GumbelST(Channel):
    """Straight-through Gumbel-softmax over ``symbols`` letters at temperature ``tau``."""

    name: str = "cat_k4"
    symbols: int = 4
    tau: float = 1.0

    differentiable = True

    @property
    def rate_bits(self) -> float:
        return fixed_length_bits(self.symbols)

    @property
    def alphabet(self) -> int:
        return self.symbols

    def encode(self, params, head, context, key, training, symbol=None):
        del params, context, symbol
        logits = head[: self.symbols]
        probs = jax.nn.softmax(logits)
        if training:
            g = jax.random.gumbel(key, logits.shape)
            soft = jax.nn.softmax((logits + g) / self.tau)
            k = jnp.argmax(soft).astype(jnp.int32)
            hard = jax.nn.one_hot(k, self.symbols)
            msg = hard + (soft - jax.lax.stop_gradient(soft))
        else:
            k = jnp.argmax(logits).astype(jnp.int32)
            msg = jax.nn.one_hot(k, self.symbols)
        return self.output(msg, symbol=k, probs=probs)
