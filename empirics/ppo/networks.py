"""Actor and critic networks, identical across every channel condition.

Each agent has a Gaussian actor (an MLP trunk, a mean head over its action and a
state-independent log standard deviation) and a critic. The sender's actor also has a
``MESSAGE_SLOTS``-wide *message head*, present in every condition -- silence and the
engineered sender included, where the channel simply ignores it -- so that the parameter
trees of all conditions are identical and an engineered run's parameters load into a
learned run unchanged (the warm start).

Critics: IPPO gives each agent a critic of its own observation; MAPPO gives each agent a
centralised critic of the joint observation (the sender's and the receiver's, message
included).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp

from empirics.arenas.base import MESSAGE_SLOTS


def _dense(features: int, scale: float) -> nn.Dense:
    # Scaled fan-in normal initialisation. (Orthogonal initialisation needs a QR
    # decomposition, whose batched CPU kernel stalls when initialisation is vmapped over
    # seeds; the scaled normal has the same per-layer gain without it.)
    init = nn.initializers.variance_scaling(scale**2, "fan_in", "truncated_normal")
    return nn.Dense(features, kernel_init=init, bias_init=nn.initializers.zeros)


class MLP(nn.Module):
    """``tanh`` MLP trunk, gain-scaled initialisation."""

    hidden: Sequence[int]

    @nn.compact
    def __call__(self, x):
        for width in self.hidden:
            x = jnp.tanh(_dense(width, math.sqrt(2.0))(x))
        return x


class Actor(nn.Module):
    """Gaussian policy ``N(mean(obs), exp(log_std)^2)`` plus an optional message head.

    Returns ``(mean[A], log_std[A], head[MESSAGE_SLOTS] or None)``.
    """

    action_size: int
    hidden: Sequence[int]
    message_head: bool
    init_log_std: float = -0.5

    @nn.compact
    def __call__(self, obs):
        z = MLP(self.hidden)(obs)
        mean = _dense(self.action_size, 0.01)(z)
        log_std = self.param(
            "log_std", nn.initializers.constant(self.init_log_std), (self.action_size,)
        )
        head = _dense(MESSAGE_SLOTS, 1.0)(z) if self.message_head else None
        return mean, jnp.broadcast_to(log_std, mean.shape), head


class Critic(nn.Module):
    """State-value MLP ``V(x)``, scalar output."""

    hidden: Sequence[int]

    @nn.compact
    def __call__(self, x):
        return _dense(1, 1.0)(MLP(self.hidden)(x))[..., 0]


def gaussian_logp(x: jax.Array, mean: jax.Array, log_std: jax.Array) -> jax.Array:
    """Log-density of a diagonal Gaussian, summed over the last axis."""
    z = (x - mean) * jnp.exp(-log_std)
    return jnp.sum(-0.5 * z**2 - log_std - 0.5 * jnp.log(2 * jnp.pi), axis=-1)


def gaussian_entropy(log_std: jax.Array) -> jax.Array:
    """Entropy of a diagonal Gaussian, summed over the last axis."""
    return jnp.sum(log_std + 0.5 * jnp.log(2 * jnp.pi * jnp.e), axis=-1)


def hellinger_sq(mean_a: jax.Array, mean_b: jax.Array, log_std: jax.Array) -> jax.Array:
    """Squared Hellinger distance of two diagonal Gaussians sharing ``std``, in [0, 1].

    ``H^2 = 1 - exp(-sum_i (a_i - b_i)^2 / (8 std_i^2))``.
    """
    var = jnp.exp(2 * log_std)
    return 1.0 - jnp.exp(-jnp.sum((mean_a - mean_b) ** 2 / (8 * var), axis=-1))
