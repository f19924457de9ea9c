"""IB-VQ: the VQ channel with a variational information-bottleneck penalty (``ib_vq``).

On top of the DIAL + VQ channel (``vq.py``), each head gets a soft assignment over the
codebook, ``q(k | h) = softmax_k(-||h - e_k||^2 / tau)``, and the objective adds
``ib_coef * KL(q(. | h) || r)`` with ``r`` uniform over the K codewords -- the variational
upper bound ``E_h KL(q(k|h) || r) >= I(h; k)`` on the information the code carries about
the head. The hard message is still the nearest codeword with straight-through gradients,
so the alphabet, and the charge ``log2 K``, are those of ``vq_k4``.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from empirics.channels.vq import VQ


@dataclasses.dataclass(frozen=True)
class IBVQ(VQ):
    """VQ with the KL-to-uniform bottleneck on soft codebook assignments."""

    name: str = "ib_vq"
    codes: int = 4
    ib_coef: float = 1e-2
    tau: float = 1.0

    def encode(self, params, head, context, key, training, symbol=None):
        del context, key, training, symbol
        msg, k, neg_d, aux = self.quantise(params, head)
        logq = jax.nn.log_softmax(neg_d / self.tau)
        q = jnp.exp(logq)
        kl = jnp.sum(q * (logq + jnp.log(self.codes)))
        return self.output(msg, symbol=k, probs=q, aux=aux + self.ib_coef * kl)
