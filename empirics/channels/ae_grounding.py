"""Autoencoder grounding (Lin et al., 2021): the speaker's message is an autoencoder code.

The first K head entries are the logits of a discrete code; a straight-through
Gumbel-softmax sample ``z`` (training) or the greedy code (evaluation) is decoded by a
linear decoder ``D(z) = z W + b`` owned by the channel into a reconstruction of the
sender's observation, and the reconstruction error ``aux_coef * ||D(z) - x||^2 / dim(x)``
trains the head and the decoder. The receiver sees the one-hot code with its gradient
stopped: the message is grounded by autoencoding the speaker's observation, never by the
listener's return, while the listener learns to use it by RL. K one-hot codes:
``log2 K`` bits.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from empirics.channels.base import Channel, fixed_length_bits


@dataclasses.dataclass(frozen=True)
class AEGrounding(Channel):
    """Discrete autoencoder of the sender's observation, ``symbols`` codes."""

    name: str = "ae_grounding"
    symbols: int = 4
    tau: float = 1.0
    aux_coef: float = 1.0

    @property
    def rate_bits(self) -> float:
        return fixed_length_bits(self.symbols)

    @property
    def alphabet(self) -> int:
        return self.symbols

    def init(self, key, sender_obs_size):
        w = 0.1 * jax.random.normal(key, (self.symbols, sender_obs_size))
        return {"decoder_w": w.astype(jnp.float32), "decoder_b": jnp.zeros(sender_obs_size)}

    def encode(self, params, head, context, key, training, symbol=None):
        del symbol
        logits = head[: self.symbols]
        probs = jax.nn.softmax(logits)
        if training:
            g = jax.random.gumbel(key, logits.shape)
            soft = jax.nn.softmax((logits + g) / self.tau)
            k = jnp.argmax(soft).astype(jnp.int32)
            z = jax.nn.one_hot(k, self.symbols) + (soft - jax.lax.stop_gradient(soft))
        else:
            k = jnp.argmax(logits).astype(jnp.int32)
            z = jax.nn.one_hot(k, self.symbols)
        target = jax.lax.stop_gradient(context.sender_obs)
        recon = z @ params["decoder_w"] + params["decoder_b"]
        aux = self.aux_coef * jnp.mean((recon - target) ** 2)
        msg = jax.lax.stop_gradient(jax.nn.one_hot(k, self.symbols))
        return self.output(msg, symbol=k, probs=probs, aux=aux)
