"""The channel interface every communication condition implements.

A channel sits between the sender's *message head* (a ``float32[MESSAGE_SLOTS]`` output of
the sender's actor network) and the receiver's 8-slot message input. Per transition it
returns what the receiver sees, in training (``training=True``: noise, relaxations and
straight-through estimators switched on) and in evaluation (``training=False``: the hard,
deterministic message).

Rate accounting
---------------
``rate_bits`` is derived from the channel's configuration alone: a fixed-length charge
``log2 K`` over an alphabet of ``K`` symbols (``b`` bits for ``b`` binary units), 0 for
silence, and ``None`` for the oracle, which sends the hidden variable unquantized and is
excluded from the rate axis. It is never estimated from realised messages: an entropy charge
would give a collapsed codebook a lower apparent rate, rewarding the very failure under study.

Gradient paths
--------------
* DIAL-style channels (``vq_*``, ``cat_k4``, ``dru_b2``, ``stdru_b2``, ``ib_vq``) are
  differentiable from message to head, so the receiver's loss trains the sender.
* RIAL-style channels (``rial``, ``eccles``) treat the symbol as a discrete *action* of the
  sender: ``policy_message`` is true, the symbol's log-probability joins the sender's PPO
  ratio and nothing is differentiated through the message.
* ``engineered``, ``oracle`` and ``silence`` do not depend on the head at all;
  ``ae_grounding`` trains its head only through its autoencoding loss.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from empirics.arenas.base import MESSAGE_SLOTS

Params = Any


@struct.dataclass
class ChannelContext:
    """What a channel may read besides the head, for one transition.

    Attributes
    ----------
    scripted_symbol : int32 scalar, the arena's engineered 2-bit symbol.
    oracle : ``float32[MESSAGE_SLOTS]``, the hidden variable unquantized.
    sender_obs : ``float32[obs_size]``, the sender's observation (for autoencoding).
    """

    scripted_symbol: jax.Array
    oracle: jax.Array
    sender_obs: jax.Array


@struct.dataclass
class ChannelOutput:
    """What a channel produces for one transition.

    Attributes
    ----------
    message : ``float32[MESSAGE_SLOTS]``, written into the receiver's message slots.
    symbol : int32 scalar, the discrete symbol sent (``-1`` where the channel has none).
    probs : ``float32[MESSAGE_SLOTS]``, the channel's soft distribution over symbols
        (zero padded; zeros where the channel has none). Used for perplexity and biases.
    logp : float32 scalar, log-probability of ``symbol`` under the sender's message policy
        (RIAL-style channels; 0 otherwise). Part of the sender's PPO ratio.
    entropy : float32 scalar, entropy of the message policy (RIAL-style; 0 otherwise).
    aux : float32 scalar, this transition's auxiliary loss (VQ commitment, AE
        reconstruction, IB penalty; 0 otherwise).
    """

    message: jax.Array
    symbol: jax.Array
    probs: jax.Array
    logp: jax.Array
    entropy: jax.Array
    aux: jax.Array


def pad_slots(x: jax.Array) -> jax.Array:
    """Zero-pad the last axis of ``x`` to ``MESSAGE_SLOTS``."""
    width = x.shape[-1]
    if width > MESSAGE_SLOTS:
        raise ValueError(f"message of width {width} exceeds the {MESSAGE_SLOTS} message slots")
    pad = [(0, 0)] * (x.ndim - 1) + [(0, MESSAGE_SLOTS - width)]
    return jnp.pad(x, pad)


def fixed_length_bits(alphabet: int) -> float:
    """Fixed-length charge of an alphabet of ``alphabet`` symbols, ``log2 K`` bits.

    >>> fixed_length_bits(4), fixed_length_bits(1), fixed_length_bits(16)
    (2.0, 0.0, 4.0)
    """
    if int(alphabet) != alphabet or alphabet < 1:
        raise ValueError(f"alphabet size must be a positive integer, got {alphabet!r}")
    return float(math.log2(alphabet))


def _zero() -> jax.Array:
    return jnp.zeros((), jnp.float32)


@dataclasses.dataclass(frozen=True)
class Channel:
    """Base class. Subclasses are frozen dataclasses whose fields are their configuration.

    Subclasses override ``rate_bits``, ``encode`` and, where they own parameters, ``init``.
    """

    #: the condition name used by the registry, the ledger and the CLI
    name: str = "channel"

    #: the message is a discrete action trained by the RL objective (RIAL-style)
    policy_message = False
    #: coefficient of the receiver's positive-listening bias (Eccles et al.); 0 = none
    listening_coef = 0.0
    #: the sender's message head feeds the channel differentiably (DIAL-style)
    differentiable = False
    #: fields that choose only the channel's initial parameters (``init``), never what its
    #: traced ``encode`` computes: jobs that differ in them alone share one program
    #: (``empirics.ppo.packing``), each seed starting from its own job's ``init``
    INIT_FIELDS: tuple[str, ...] = ()

    @property
    def rate_bits(self) -> float | None:
        """Bits per decision from the configuration; ``None`` = excluded from the rate axis."""
        raise NotImplementedError

    @property
    def alphabet(self) -> int | None:
        """Number of distinct messages the channel can send (``None`` if unquantized)."""
        return None

    def init(self, key: jax.Array, sender_obs_size: int) -> Params:
        """The channel's own parameters (codebooks, decoders); ``{}`` when it has none."""
        del key, sender_obs_size
        return {}

    def reinit(self, params: Params, key: jax.Array, sender_obs_size: int) -> Params:
        """Fresh channel parameters replacing ``params`` (warm starts re-initialise these)."""
        del params
        return self.init(key, sender_obs_size)

    def encode(
        self,
        params: Params,
        head: jax.Array,
        context: ChannelContext,
        key: jax.Array,
        training: bool,
        symbol: jax.Array | None = None,
    ) -> ChannelOutput:
        """One transition's message from the head ``float32[MESSAGE_SLOTS]``.

        ``symbol`` is given when a stored rollout is re-evaluated in the loss: a RIAL-style
        channel then scores that symbol instead of sampling a new one; ``key`` is the same
        key the rollout used, so stochastic relaxations reproduce the rollout's noise.
        """
        raise NotImplementedError

    def refresh(
        self,
        params: Params,
        heads: jax.Array,
        symbols: jax.Array,
        valid: jax.Array,
        key: jax.Array,
    ) -> Params:
        """Channel parameters after one rollout, outside the gradient step (default: as is).

        ``heads`` (``[N, MESSAGE_SLOTS]``), ``symbols`` and ``valid`` (``[N]``) are the
        rollout's sender heads, the symbols they were sent as, and which transitions were
        real decisions. A codebook channel uses this to restart unused codewords.
        """
        del heads, symbols, valid, key
        return params

    def batch_aux(self, out: ChannelOutput) -> jax.Array:
        """Auxiliary loss of a batch of outputs (leading axes arbitrary); default the mean."""
        return jnp.mean(out.aux)

    # convenience for subclasses
    @staticmethod
    def output(
        message: jax.Array,
        symbol: jax.Array | None = None,
        probs: jax.Array | None = None,
        logp: jax.Array | None = None,
        entropy: jax.Array | None = None,
        aux: jax.Array | None = None,
    ) -> ChannelOutput:
        return ChannelOutput(
            message=pad_slots(message.astype(jnp.float32)),
            symbol=jnp.asarray(-1 if symbol is None else symbol, jnp.int32),
            probs=pad_slots(jnp.zeros((1,), jnp.float32) if probs is None else probs),
            logp=_zero() if logp is None else logp,
            entropy=_zero() if entropy is None else entropy,
            aux=_zero() if aux is None else aux,
        )


def perplexity(symbols: jax.Array, alphabet: int, mask: jax.Array | None = None) -> jax.Array:
    """Codebook perplexity ``exp H(p)`` of the empirical symbol distribution ``p``.

    Equals 1 for a collapsed code and ``K`` for uniform use of all ``K`` symbols.

    >>> import jax.numpy as jnp
    >>> float(perplexity(jnp.array([0, 1, 2, 3]), 4))
    4.0
    >>> float(perplexity(jnp.array([2, 2, 2]), 4))
    1.0
    """
    onehot = jax.nn.one_hot(symbols.reshape(-1), alphabet)
    w = jnp.ones(onehot.shape[0]) if mask is None else mask.reshape(-1).astype(jnp.float32)
    p = (onehot * w[:, None]).sum(0) / jnp.maximum(w.sum(), 1.0)
    h = -jnp.sum(jnp.where(p > 0, p * jnp.log(jnp.where(p > 0, p, 1.0)), 0.0))
    return jnp.exp(h)
