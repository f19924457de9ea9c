"""The reference conditions: silence, the oracle and the engineered sender.

None of the three reads the sender's message head, so no gradient reaches the sender
through them.

* ``silence`` sends nothing (all-zero slots): 0 bits.
* ``oracle`` sends the hidden variable unquantized (``arena.oracle_features``); it is not a
  finite alphabet, so it has no fixed-length charge and is excluded from the rate axis
  (``rate_bits is None``).
* ``engineered`` sends the arena's scripted 2-bit symbol one-hot in the first four slots: a
  fixed-length code over 4 symbols, 2 bits.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from empirics.channels.base import Channel, fixed_length_bits


@dataclasses.dataclass(frozen=True)
class Silence(Channel):
    """No message: the receiver's slots stay zero."""

    name: str = "silence"

    @property
    def rate_bits(self) -> float:
        return 0.0

    @property
    def alphabet(self) -> int:
        return 1

    def encode(self, params, head, context, key, training, symbol=None):
        del params, context, key, training, symbol
        return self.output(jnp.zeros_like(head), symbol=jnp.zeros((), jnp.int32))


@dataclasses.dataclass(frozen=True)
class Oracle(Channel):
    """The hidden variable itself, unquantized; excluded from the rate axis."""

    name: str = "oracle"

    @property
    def rate_bits(self) -> None:
        return None

    def encode(self, params, head, context, key, training, symbol=None):
        del params, head, key, training, symbol
        return self.output(jax.lax.stop_gradient(context.oracle))


@dataclasses.dataclass(frozen=True)
class Engineered(Channel):
    """The arena's scripted symbol over ``symbols`` letters, sent one-hot."""

    name: str = "engineered"
    symbols: int = 4

    @property
    def rate_bits(self) -> float:
        return fixed_length_bits(self.symbols)

    @property
    def alphabet(self) -> int:
        return self.symbols

    def encode(self, params, head, context, key, training, symbol=None):
        del params, head, key, training, symbol
        sym = context.scripted_symbol.astype(jnp.int32)
        onehot = jax.nn.one_hot(sym, self.symbols)
        return self.output(onehot, symbol=sym, probs=onehot)
