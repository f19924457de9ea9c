"""Positive-signalling and positive-listening biases (Eccles et al., 2019), on RIAL.

The message is a RIAL action (``rial.py``), and two inductive biases are added.

* Positive signalling (sender): maximise the mutual information between message and
  situation through its two entropy terms, ``L_ps = -lambda_s [H(pi_bar) -
  (H(pi(. | x)) - H_target)^2]``, where ``pi_bar`` is the batch average of the message
  policy (so using many symbols across situations is rewarded) and the per-situation
  entropy is pulled to ``H_target`` (so each situation commits to few symbols).
* Positive listening (receiver): reward the receiver's action distribution for depending on
  the message. Eccles et al. use the L1 distance between the policy with the message and a
  message-free policy; for our Gaussian receivers the bounded analogue used is the squared
  Hellinger distance between the receiver's policy on the real message and on an all-zero
  message slot (the latter held fixed), weighted by ``listening_coef``. The trainer's loss
  computes it (``empirics.ppo.losses``), since it needs the receiver's network.

The alphabet and charge are RIAL's: ``log2 K`` bits.
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp

from empirics.channels.rial import RIAL


@dataclasses.dataclass(frozen=True)
class Eccles(RIAL):
    """RIAL plus the positive-signalling loss and the positive-listening weight."""

    name: str = "eccles"
    symbols: int = 4
    signalling_coef: float = 1e-2
    target_entropy_frac: float = 0.5
    listening_coef: float = 1e-2

    @property
    def target_entropy(self) -> float:
        """``H_target = target_entropy_frac * log K`` (nats)."""
        return self.target_entropy_frac * math.log(self.symbols)

    def batch_aux(self, out):
        probs = out.probs[..., : self.symbols].reshape(-1, self.symbols)
        mean = probs.mean(0)
        h_mean = -jnp.sum(mean * jnp.log(mean + 1e-8))
        h_each = -jnp.sum(probs * jnp.log(probs + 1e-8), axis=-1)
        ps = h_mean - jnp.mean((h_each - self.target_entropy) ** 2)
        return -self.signalling_coef * ps
