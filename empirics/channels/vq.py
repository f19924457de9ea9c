"""DIAL with a vector-quantised codebook (``vq_k2``, ``vq_k4``, ``vq_k8``, ``vq_k16``).

The sender's head ``h`` (``float32[8]``) is snapped to its nearest codeword
``e_k = argmin_j ||h - e_j||^2`` of a learned codebook ``E`` (``K x 8``), and the receiver
sees ``e_k``. Gradients reach the sender straight through the quantiser (van den Oord et
al., 2017): the forward value is ``e_k`` and the backward map is the identity,
``m = e_k + (h - sg(h))``, so the receiver's loss trains the sender's head (DIAL; Foerster et
al., 2016). The codebook is trained by the VQ-VAE auxiliary loss
``||sg(h) - e_k||^2 + beta ||h - sg(e_k)||^2``. The alphabet is the ``K`` codewords, so the
fixed-length charge is ``log2 K`` bits whatever the realised usage; codebook perplexity
``exp H(k)`` is logged separately.

Dead-code restarts
------------------
Nearest-codeword assignment has a degenerate fixed point: when every head falls in one
Voronoi cell, only that codeword is ever trained, the commitment term pulls every head
towards it, and the receiver sees a constant (perplexity 1). After each rollout, a codeword
chosen by fewer than ``restart_below`` of the rollout's decisions is moved onto a head drawn
uniformly from that rollout (the random restarts of Dhariwal et al., 2020, "Jukebox"), so
the cells always split the heads the sender actually produces. The alphabet, and the
charge, are unchanged; ``restart_below = 0`` switches restarts off.

Codebook initialisation
-----------------------
``init_codebook = "normal"`` (the default, every ``vq_k*`` record) draws
``E ~ init_scale * N(0, I)``. ``"letters"`` starts ``e_k`` at the one-hot letter
``onehot(k)`` that the engineered sender writes into the same message slots, so a receiver
trained on the engineered code hears messages in the form it learned, with a meaning the
fresh sender has yet to choose; it needs ``K <= MESSAGE_SLOTS``. Nothing is inherited:
which letter a head lands on is decided by the sender's own head,
``argmin_k ||h - onehot(k)||^2 = argmax_k h_k``.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from empirics.arenas.base import MESSAGE_SLOTS
from empirics.channels.base import Channel, fixed_length_bits

#: codebook initialisations of :class:`VQ` (module docstring)
CODEBOOK_INITS: tuple[str, ...] = ("normal", "letters")


def nearest_code(head: jax.Array, codebook: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Index of and squared distances to every codeword: ``(k, d[K])`` for ``head[D]``."""
    d = jnp.sum((codebook - head[None, :]) ** 2, axis=-1)
    return jnp.argmin(d).astype(jnp.int32), d


@dataclasses.dataclass(frozen=True)
class VQ(Channel):
    """Vector quantisation with a ``codes``-word codebook and straight-through gradients.

    Parameters
    ----------
    codes : codebook size K (the alphabet); rate ``log2 K``.
    beta : commitment weight of the VQ-VAE loss.
    aux_coef : weight of the whole VQ loss in the training objective.
    init_scale : ``"normal"`` codewords start as ``init_scale * N(0, I)``.
    init_codebook : ``"normal"`` or ``"letters"`` (the engineered one-hot letters).
    restart_below : a codeword used by fewer than this many of a rollout's decisions is
        restarted on one of that rollout's heads (0: never restart).
    """

    name: str = "vq_k4"
    codes: int = 4
    beta: float = 0.25
    aux_coef: float = 1.0
    init_scale: float = 1.0
    restart_below: float = 1.0
    init_codebook: str = "normal"

    differentiable = True
    INIT_FIELDS = ("init_codebook", "init_scale")

    def __post_init__(self) -> None:
        if self.init_codebook not in CODEBOOK_INITS:
            raise ValueError(
                f"{self.name}: init_codebook must be one of {CODEBOOK_INITS}, "
                f"got {self.init_codebook!r}"
            )
        if self.init_codebook == "letters" and self.codes > MESSAGE_SLOTS:
            raise ValueError(
                f"{self.name}: init_codebook='letters' needs codes <= {MESSAGE_SLOTS} "
                f"(one one-hot letter per message slot), got codes={self.codes}"
            )

    @property
    def rate_bits(self) -> float:
        return fixed_length_bits(self.codes)

    @property
    def alphabet(self) -> int:
        return self.codes

    def init(self, key, sender_obs_size):
        del sender_obs_size
        if self.init_codebook == "letters":
            return {"codebook": jnp.eye(self.codes, MESSAGE_SLOTS, dtype=jnp.float32)}
        book = self.init_scale * jax.random.normal(key, (self.codes, MESSAGE_SLOTS))
        return {"codebook": book.astype(jnp.float32)}

    def quantise(self, params, head):
        """``(message, k, soft-assignment logits -d, vq loss)`` for one head."""
        book = params["codebook"]
        k, d = nearest_code(head, book)
        code = book[k]
        msg = code + (head - jax.lax.stop_gradient(head))
        loss = jnp.sum((jax.lax.stop_gradient(head) - code) ** 2) + self.beta * jnp.sum(
            (head - jax.lax.stop_gradient(code)) ** 2
        )
        return msg, k, -d, self.aux_coef * loss

    def encode(self, params, head, context, key, training, symbol=None):
        del context, key, training, symbol
        msg, k, _, aux = self.quantise(params, head)
        return self.output(msg, symbol=k, aux=aux)

    def refresh(self, params, heads, symbols, valid, key):
        """Restart every codeword used fewer than ``restart_below`` times in the rollout.

        ``count_k = sum_n valid_n [symbol_n = k]``; codeword ``k`` with
        ``count_k < restart_below`` becomes ``heads[n_k]`` for ``n_k`` drawn uniformly from
        the valid transitions, independently per codeword.
        """
        if self.restart_below <= 0:
            return params
        return {
            **params,
            "codebook": restart_dead_codes(
                params["codebook"], heads, symbols, valid, key, self.restart_below
            ),
        }


def restart_dead_codes(
    codebook: jax.Array,
    heads: jax.Array,
    symbols: jax.Array,
    valid: jax.Array,
    key: jax.Array,
    below: float,
) -> jax.Array:
    """``codebook`` (``K x D``) with its rarely used rows moved onto random valid ``heads``.

    >>> import jax, jax.numpy as jnp
    >>> book = jnp.zeros((3, 2))
    >>> heads = jnp.array([[1.0, 1.0], [1.0, 1.0]])
    >>> new = restart_dead_codes(book, heads, jnp.array([0, 0]), jnp.ones(2),
    ...                          jax.random.key(0), 1.0)
    >>> new.tolist()
    [[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]
    """
    k = codebook.shape[0]
    w = valid.reshape(-1).astype(jnp.float32)
    counts = (jax.nn.one_hot(symbols.reshape(-1), k) * w[:, None]).sum(0)
    dead = counts < below
    p = w / jnp.maximum(w.sum(), 1.0)
    picks = jax.random.choice(key, w.shape[0], (k,), p=p)
    fresh = heads.reshape(-1, codebook.shape[1])[picks].astype(codebook.dtype)
    return jnp.where(dead[:, None] & (w.sum() > 0), fresh, codebook)
