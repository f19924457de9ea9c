"""RIAL: the message is a discrete action of the sender (Foerster et al., 2016).

The first K head entries are the logits of a categorical message policy. In training a
symbol is sampled from it; in evaluation the greedy symbol is sent. The receiver sees the
one-hot symbol, which carries no gradient: the message policy is trained only by the RL
objective, its log-probability entering the sender's PPO ratio (``policy_message``) and its
entropy the sender's entropy bonus. K symbols: ``log2 K`` bits.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from empirics.channels.base import Channel, fixed_length_bits


@dataclasses.dataclass(frozen=True)
class RIAL(Channel):
    """Message as an RL action over ``symbols`` letters."""

    name: str = "rial"
    symbols: int = 4

    policy_message = True

    @property
    def rate_bits(self) -> float:
        return fixed_length_bits(self.symbols)

    @property
    def alphabet(self) -> int:
        return self.symbols

    def message_policy(self, head):
        """``(log_probs[K], probs[K])`` of the categorical message policy."""
        logp = jax.nn.log_softmax(head[: self.symbols])
        return logp, jnp.exp(logp)

    def encode(self, params, head, context, key, training, symbol=None):
        del params, context
        logp_all, probs = self.message_policy(head)
        if symbol is None:
            if training:
                symbol = jax.random.categorical(key, logp_all).astype(jnp.int32)
            else:
                symbol = jnp.argmax(logp_all).astype(jnp.int32)
        symbol = jax.lax.stop_gradient(symbol).astype(jnp.int32)
        msg = jax.nn.one_hot(symbol, self.symbols)
        entropy = -jnp.sum(probs * logp_all)
        return self.output(msg, symbol=symbol, probs=probs, logp=logp_all[symbol], entropy=entropy)
